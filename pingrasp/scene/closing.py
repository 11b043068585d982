"""Closing the hand (GraspIt!'s autoGrasp), the configurations around a grasp, and clearing the
open hand off the object.

:func:`close_hand` moves every finger along its synergy until its links touch (each contact by
bisection of the step, so that nothing penetrates); :func:`grasp_stages` gives the pregrasp and
the squeeze of a grasp (DexGraspBench's three configurations); :func:`backed_off` moves a free
object back along the approach axis until the open hand clears it, and :func:`load_scene
<pingrasp.load_scene>` places the object so by default. They are the methods
:meth:`Scene.close_hand <pingrasp.Scene.close_hand>`, :meth:`Scene.grasp_stages
<pingrasp.Scene.grasp_stages>` and :meth:`Scene.backed_off <pingrasp.Scene.backed_off>`.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import coal
import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .._validation import as_array, check_int, check_nonnegative, check_positive
from ..core.contact import ContactModel
from ..errors import InvalidInputError, ModelError
from ..tolerances import (
    BISECTION_TOL,
    CLOSING_RATE_TOL,
    CLOSING_SQUEEZE_RCOND,
    MAX_CONTACT_TOL,
    MIN_CONTACT_TOL,
    ROUNDING,
)
from .hands import Hand, finger_sequence
from .state import CONTACT_TOL, HandGrasp, SceneContacts, SceneState

if TYPE_CHECKING:
    from .scene import Scene

__all__ = [
    "MAX_CONTACT_TOL",
    "MIN_CONTACT_TOL",
    "PLACEMENT_CLEARANCE",
    "PREGRASP_DISTANCE",
    "SQUEEZE_DEPTH",
    "backed_off",
    "clearing_offset",
    "close_hand",
    "grasp_stages",
]


#: pingrasp's rule for the configurations before and after a grasp (DexGraspBench's pregrasp and
#: squeeze): at the pregrasp each touching finger is opened back along its synergy until every
#: contact point of its links has retracted at least this far from the object, to first order [m].
PREGRASP_DISTANCE = 0.01
#: ... and at the squeeze each touching link is driven this far into the object, to first order,
#: by the least-norm motion of its finger's closing joints: the controller then presses [m].
SQUEEZE_DEPTH = 0.005


#: The most steps the closing takes without probing at once (the bounds allow more only when
#: nothing moves towards anything).
QUIET_STEPS_CAP = 1_000_000

#: The default placement leaves at least this gap between the open hand and the object [m].
PLACEMENT_CLEARANCE = 2e-3


#: Where a hand holds a shipped object (in the hand's root frame), when it differs from the hand's
#: default: the three-finger hand holds the bottle 2 cm along x, so that the fingers meet its body;
#: the Allegro holds the sphere a little farther out and higher.
_OBJECT_OFFSETS = {
    ("three_finger", "bottle"): np.array([0.02, 0.0, 0.0]),
    ("allegro", "sphere"): np.array([0.015, 0.0, 0.015]),
    ("allegro", "box"): np.array([-0.005, 0.0, -0.005]),
}


@dataclass(frozen=True, eq=False)
class _Reach:
    """How far the links of a scene can move per unit of each coordinate (fixed by the model,
    computed once per scene): see :class:`_Probe`."""

    levers: np.ndarray  # (links, nq): rho_li, 0 where q_i does not carry link l
    unbounded: np.ndarray  # (links,): carried by a joint that gives no bound (never skipped)
    drives: np.ndarray  # (links, nq): the coordinates that close the link (bool)
    pair_ends: np.ndarray  # (pairs, 2): the links of each finger pair (rows of the above)
    link_pairs: np.ndarray  # (links,): each link's collision pair with the object
    finger_pairs: np.ndarray  # (pairs,): each finger pair's collision pair


_REACH: weakref.WeakKeyDictionary[Scene, _Reach] = weakref.WeakKeyDictionary()


def _reach(scene: Scene) -> _Reach:
    """The scene's :class:`_Reach`, computed on first use: for link l and coordinate i,
    :math:`\\rho_{li}` bounds how far a point of l moves per unit of q_i. A revolute joint's is
    the distance from its origin to the link's bounding sphere along the chain (the joint
    placements' lengths, a prismatic joint's largest travel, the sphere's centre and radius), a
    prismatic joint's is 1. A link carried by another kind of joint (a free flyer, a mimic
    joint) is never bounded: it is always asked."""
    if scene in _REACH:
        return _REACH[scene]
    model, cm = scene.model, scene.collision_model
    low, high = model.lowerPositionLimit, model.upperPositionLimit
    links = scene._links
    levers = np.zeros((len(links), model.nq))
    unbounded = np.zeros(len(links), dtype=bool)
    drives = np.zeros((len(links), model.nq), dtype=bool)
    for k, link in enumerate(links):
        drives[k, list(scene._drives[link.name])] = True
        g = cm.geometryObjects[link.geometry]
        g.geometry.computeLocalAABB()
        reach = float(np.linalg.norm(g.placement.act(np.asarray(g.geometry.aabb_center))))
        reach += float(g.geometry.aabb_radius)
        # From the link back to the root: the reach from each joint's origin to the link's points.
        for j in reversed([j for j in model.supports[g.parentJoint] if j != 0]):
            joint = model.joints[j]
            name, i = joint.shortname(), joint.idx_q
            if name.startswith("JointModelP") and joint.nq == 1:
                levers[k, i] = 1.0
                reach += max(abs(low[i]), abs(high[i]))
            elif name.startswith("JointModelR") and joint.nq == 1:
                levers[k, i] = reach
            else:
                unbounded[k] = True
                break
            reach += float(np.linalg.norm(model.jointPlacements[j].translation))
    row = {link.name: k for k, link in enumerate(links)}
    ends = [(row[a.name], row[b.name]) for a, b in scene._finger_pairs]
    found = _Reach(
        levers,
        unbounded,
        drives,
        np.array(ends, dtype=int).reshape(-1, 2),
        np.array([scene._object_pair[link.geometry] for link in links], dtype=int),
        np.array(scene._finger_pair_index, dtype=int),
    )
    _REACH[scene] = found
    return found


class _Probe:
    """Distances for :meth:`Scene.close_hand` without a full :class:`SceneState`, by conservative
    advancement: a link's or finger pair's last known distance (or lower bound) d at q', less
    how far its points can have moved since, bounds its distance at q below,
    :math:`d - \\sum_i \\rho_{li} |q_i - q'_i|` (a distance is 1-Lipschitz in rigid motions; a
    pair moves by both links' :math:`\\rho`), and coal is asked only where that bound is at or
    below ``threshold``. Where coal is asked for a link, the object's convex hull comes first (a
    point outside the hull is at least as far from the object) and the exact mesh query runs
    only within ``threshold`` of the hull. Every comparison the closing makes with a value at
    most ``threshold`` sees coal's distance: the closing is the same, only faster, up to coal's
    own tolerance (GJK answers a distance to about 1e-6 m, from where its last query of the
    pair left off, and the probe asks less often: a touch within that of ``tol / 2`` may fall
    on the other side).

    Links and finger pairs are the rows of one table (links first): ``rows`` select them."""

    def __init__(self, scene: Scene, threshold: float, q: np.ndarray) -> None:
        self.scene, self.threshold = scene, threshold
        self.reach = reach = _reach(scene)
        self.data = scene.model.createData()
        self.geometry_data = pin.GeometryData(scene.collision_model)
        self.request = coal.DistanceRequest()
        self.hull = scene._object_hull
        self.links = len(reach.link_pairs)
        # Per row: the lever of each coordinate (a pair moves by both links'), whether it is
        # never bounded, its collision pair, and its last known distance and where.
        self.lever = np.vstack([reach.levers, reach.levers[reach.pair_ends].sum(axis=1)])
        self.unbounded = np.concatenate(
            [reach.unbounded, reach.unbounded[reach.pair_ends].any(axis=1)]
        )
        self.collision_pair = np.concatenate([reach.link_pairs, reach.finger_pairs]).tolist()
        self.known = np.full(len(self.lever), -np.inf)  # nothing known: the first query asks
        self.known_at = np.tile(q, (len(self.lever), 1))

    def _place(self, q: np.ndarray) -> None:
        scene = self.scene
        pin.forwardKinematics(scene.model, self.data, q)
        pin.updateGeometryPlacements(
            scene.model, self.data, scene.collision_model, self.geometry_data
        )

    def sphere_bounds(self, q: np.ndarray) -> None:
        """Every finger pair's known distance at q from the links' bounding spheres: the
        centres' distance less both radii, a lower bound."""
        self._place(q)
        cm, placements = self.scene.collision_model, self.geometry_data.oMg
        centres, radii = [], []
        for link in self.scene._links:
            shape = cm.geometryObjects[link.geometry].geometry
            centres.append(placements[link.geometry].act(np.asarray(shape.aabb_center)))
            radii.append(shape.aabb_radius)
        c, r = np.array(centres).reshape(-1, 3), np.array(radii)
        a, b = self.reach.pair_ends[:, 0], self.reach.pair_ends[:, 1]
        self.known[self.links :] = np.linalg.norm(c[a] - c[b], axis=1) - r[a] - r[b]
        self.known_at[self.links :] = q

    def bounds(self, q: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Lower bounds on the distances of the rows at q [m]."""
        moved = (np.abs(q - self.known_at[rows]) * self.lever[rows]).sum(axis=1)
        return np.where(self.unbounded[rows], -np.inf, self.known[rows] - moved)

    def quiet_steps(self, q: np.ndarray, step: np.ndarray, rows: np.ndarray) -> int:
        """How many steps q + step, q + 2 step, ... certainly keep every row farther than
        ``threshold``, so that no probe there would ask coal and the closing would see no event
        and no touch: the least (bound - threshold) / rate, the rate being how fast one step may
        close the bound, less one for rounding."""
        if not rows.size:
            return QUIET_STEPS_CAP
        margin = self.bounds(q, rows) - self.threshold
        if margin.min() <= 0.0:
            return 0
        rate = self.lever[rows] @ np.abs(step)
        closing = rate > 0.0
        if not closing.any():
            return QUIET_STEPS_CAP
        steps = float(np.floor((margin[closing] / rate[closing]).min())) - 1.0
        return int(min(QUIET_STEPS_CAP, max(steps, 0.0)))

    def __call__(self, q: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, bool]:
        """The distances at q of the rows [m] (coal's where at or below ``threshold``, else a
        lower bound above it), and whether coal was asked."""
        values = self.bounds(q, rows)
        asked = np.flatnonzero(values <= self.threshold)
        if not asked.size:
            return values, False
        scene, gdata, threshold = self.scene, self.geometry_data, self.threshold
        cm = scene.collision_model
        self._place(q)
        for k in asked.tolist():
            row = int(rows[k])
            self.known_at[row] = q
            index = self.collision_pair[row]
            if row < self.links and self.hull is not None:
                geometry = scene._links[row].geometry
                wMl, wMo = gdata.oMg[geometry], gdata.oMg[scene._object_geom]
                bound = coal.distance(
                    cm.geometryObjects[geometry].geometry,
                    coal.Transform3s(wMl.rotation, wMl.translation),
                    self.hull,
                    coal.Transform3s(wMo.rotation, wMo.translation),
                    self.request,
                    coal.DistanceResult(),
                )
                if bound > threshold:
                    values[k] = self.known[row] = bound
                    continue
            pin.computeDistance(cm, gdata, index)
            values[k] = self.known[row] = gdata.distanceResults[index].min_distance
        return values, True


def close_hand(
    scene: Scene,
    q_open: npt.ArrayLike | None = None,
    *,
    fingers: Sequence[str] | None = None,
    contact_model: ContactModel | str = ContactModel.POINT_FRICTION,
    mu: float = 0.5,
    torsion_mu: float = 0.0,
    tol: float = CONTACT_TOL,
    steps: int = 64,
) -> HandGrasp:
    """Close the fingers along their synergies until they touch (GraspIt!'s autoGrasp).

    All fingers move together, each joint as :math:`q_j \\leftarrow q_j + h\\,\\sigma_j`, with
    h = 1/``steps`` of the finger's range. When a link comes within ``tol / 2`` of the object
    (found by bisection of the step, so that nothing penetrates), the joints that move that link
    (its own and those before it on the finger) stop; the joints beyond it keep closing, so the
    proximal phalanx and the fingertip can both hold (a power grasp). A joint at its limit
    stops; two fingers that meet stop the joints that move the meeting links. A finger ends
    ``touched``, ``missed`` (its joints at their limits, nothing touched) or ``blocked`` (by
    another finger), never in mid-air unreported.

    Args:
        q_open: the starting configuration (default :meth:`neutral`).
        fingers: the fingers to close (default all); the others stay at ``q_open``.
        contact_model, mu, torsion_mu: the contact model of the contacts made.
        tol: contact tolerance [m].
        steps: steps over each finger's range (the bisection refines within a step).

    Raises:
        InvalidInputError: a finger already touches the object in ``q_open``.
    """
    q = scene.check_q(scene.neutral() if q_open is None else q_open).copy()
    tol = check_positive(tol, "tol", "[m]")
    if not MIN_CONTACT_TOL <= tol <= MAX_CONTACT_TOL:
        raise InvalidInputError(
            f"tol must be from {MIN_CONTACT_TOL:g} to {MAX_CONTACT_TOL:g} m, got {tol!r}: "
            "below, coal's distances (about 1e-9 m on meshes) never come that close and no "
            "finger would touch; above, fingers count as touching a centimetre away"
        )
    steps = check_int(steps, "steps", 2, 100_000)
    chosen = finger_sequence(scene.hand, fingers)
    q_start = q.copy()
    probe = _Probe(scene, tol, q_start)
    drives, ends, links = probe.reach.drives, probe.reach.pair_ends, len(scene._links)
    first, _ = probe(q_start, np.arange(links))
    closed = {f.name for f in chosen}
    for k, link in enumerate(scene._links):
        d = float(first[k])  # exact at or below tol
        if link.finger in closed and d <= tol:
            raise InvalidInputError(
                f"finger {link.finger} ({link.link}) already touches the object in q_open "
                f"(distance {d:.3g} m); open the hand further or move the object"
            )
    low, high = scene.model.lowerPositionLimit, scene.model.upperPositionLimit
    velocity = np.zeros(scene.model.nq)
    for finger in chosen:
        velocity[list(finger.q_indices)] = finger.synergy
        # A common step for the finger: its slowest joint crosses its range in `steps` steps.
        ranges = [
            ((high[i] - low[i]) / abs(finger.synergy[k]))
            for k, i in enumerate(finger.q_indices)
            if finger.synergy[k] != 0 and np.isfinite(high[i] - low[i])
        ]
        span = min(ranges) if ranges else 1.0
        velocity[list(finger.q_indices)] *= span / steps
    active = velocity != 0.0
    # Fingers already touching each other in q_open (adjacent phalanges) do not stop each other.
    probe.sphere_bounds(q_start)
    apart = probe(q_start, links + np.arange(len(ends)))[0] > tol / 2
    touched: set[str] = set()
    blocked_by: dict[str, str] = {}

    def limits(q: np.ndarray) -> np.ndarray:
        return ((velocity > 0) & (q >= high - ROUNDING)) | ((velocity < 0) & (q <= low + ROUNDING))

    rows = np.zeros(0, dtype=int)
    stopped = None
    asked = True
    iteration = 0
    while iteration < 20 * steps and active.any():
        step = np.where(active, velocity, 0.0)
        if stopped is None or (stopped != active).any():
            # Only links that still move can start a new touch: the rows watched are those
            # links and the finger pairs apart at the start with a moving link.
            moving = (drives & active).any(axis=1)
            watched = apart & (moving[ends[:, 0]] | moving[ends[:, 1]])
            rows = np.concatenate([np.flatnonzero(moving), links + np.flatnonzero(watched)])
            stopped = active.copy()
        if not asked:
            # Steps that the distance bounds show touch nothing: taken as the probed ones would
            # be, without probing, each stopping the joints it brings to their limits.
            limited = False
            for _ in range(min(probe.quiet_steps(q, step, rows), 20 * steps - iteration)):
                q = np.clip(q + step, low, high)
                iteration += 1
                at_limit = limits(q)
                if (active & at_limit).any():
                    active &= ~at_limit
                    limited = True
                    break
            if limited or iteration >= 20 * steps:
                continue
        iteration += 1
        reached = np.clip(q + step, low, high)
        values, asked = probe(reached, rows)
        if values.min() <= tol / 2:  # a moving link or two fingers within tol/2: bisect
            t_low, t_high = 0.0, 1.0
            for _ in range(50):
                mid = 0.5 * (t_low + t_high)
                trial = np.clip(q + mid * step, low, high)
                trial_values, _ = probe(trial, rows)
                if trial_values.min() <= 0.0:  # something penetrates: back off
                    t_high = mid
                elif trial_values.min() <= tol / 2:  # within tol/2, not penetrating
                    reached, values = trial, trial_values
                    break
                else:
                    t_low = mid
            else:
                reached = np.clip(q + t_low * step, low, high)
                values, _ = probe(reached, rows)
            asked = True
        q = reached
        # Joints at their limits stop.
        active &= ~limits(q)
        # A link that touches the object stops the joints that move it (a link that does not
        # move is where it was, already stopped or clear); two fingers that meet stop both.
        for row in rows[values <= tol / 2 + ROUNDING].tolist():
            if row < links:
                touched.add(scene._links[row].finger)
                active &= ~drives[row]
                continue
            a, b = scene._finger_pairs[row - links]
            for (x, y), end in zip(((a, b), (b, a)), ends[row - links], strict=True):
                active &= ~drives[end]
                if x.finger not in touched:
                    blocked_by.setdefault(x.finger, f"finger {y.finger}")
    q = np.array(q)
    q.setflags(write=False)
    final = scene._state(q, finger_pairs=False)  # what contacts and stages read
    scene_contacts = final.contacts(
        contact_model=contact_model, mu=mu, torsion_mu=torsion_mu, tol=tol
    )
    pregrasp_q, squeeze_q = _stages(scene, q_start, q, scene_contacts, state=final)
    status: dict[str, str] = {}
    for finger in scene.hand.fingers:
        if finger.name in set(scene_contacts.fingers):
            status[finger.name] = "touched"
        elif finger.name in blocked_by:
            status[finger.name] = "blocked"
        elif finger in chosen:
            status[finger.name] = "missed"
        else:
            status[finger.name] = "not closed"
    return HandGrasp(
        np.array(q),
        scene_contacts.contacts,
        scene_contacts.fingers,
        status,
        {f: why for f, why in blocked_by.items() if status[f] == "blocked"},
        tuple(f for f, s in status.items() if s == "missed"),
        tuple(f for f, s in status.items() if s == "blocked"),
        scene_contacts,
        scene,
        pregrasp_q,
        squeeze_q,
    )


def grasp_stages(
    scene: Scene,
    q: npt.ArrayLike,
    q_open: npt.ArrayLike | None = None,
    *,
    pregrasp_distance: float = PREGRASP_DISTANCE,
    squeeze_depth: float = SQUEEZE_DEPTH,
) -> tuple[np.ndarray, np.ndarray]:
    """The pregrasp and the squeeze around a grasp q (DexGraspBench's three configurations).

    For each finger f with contacts c at q (inward normals :math:`n_c`, link Jacobians
    :math:`J_c` at q, columns of f's joints), :math:`a_c = n_c^T J_c` is how fast contact c
    moves into the object per unit joint motion:

    - **pregrasp**: f's joints go back along its synergy :math:`\\sigma_f`,
      :math:`q_f - s\\,\\sigma_f` with :math:`s = d_{pre} / \\min_c a_c \\sigma_f` (over the
      contacts that closing moves inwards), so that every such contact retracts at least
      ``pregrasp_distance`` (to first order); each joint stays between its value at
      ``q_open`` and at q;
    - **squeeze**: f's closing joints (:math:`\\sigma \\ne 0`) move by the least-norm
      :math:`\\Delta q` with :math:`a_c \\Delta q = d_{sq}` for every contact of f (least
      squares when they conflict), clipped to the joint limits: each touching link is driven
      ``squeeze_depth`` into the object, which the fingers' position controller turns into a
      grip (about stiffness times depth over the lever squared).

    Fingers without contact, the joints that do not close and the object stay as at q.

    Args:
        q: the grasp (nq,) [rad, m].
        q_open: the open hand (default :meth:`neutral`), the bound of the pregrasp's opening.
        pregrasp_distance: [m]; squeeze_depth: [m] (defaults :data:`PREGRASP_DISTANCE`,
            :data:`SQUEEZE_DEPTH`).

    Returns:
        ``(pregrasp_q, squeeze_q)``, each (nq,).
    """
    q = scene.check_q(q)
    q_open = scene.check_q(scene.neutral() if q_open is None else q_open)
    pregrasp_distance = check_nonnegative(pregrasp_distance, "pregrasp_distance", "[m]")
    squeeze_depth = check_nonnegative(squeeze_depth, "squeeze_depth", "[m]")
    contacts = scene.contacts(q, on_penetration="report")
    return _stages(scene, q_open, q, contacts, pregrasp_distance, squeeze_depth)


def _stages(
    scene: Scene,
    q_open: np.ndarray,
    q: np.ndarray,
    contacts: SceneContacts,
    pregrasp_distance: float = PREGRASP_DISTANCE,
    squeeze_depth: float = SQUEEZE_DEPTH,
    state: SceneState | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`grasp_stages` on checked input, from the contacts at q (and the state at q, when
    the caller has it)."""
    pregrasp, squeeze = np.array(q, dtype=float), np.array(q, dtype=float)
    if not contacts.contacts:
        return pregrasp, squeeze
    if state is None:
        state = scene._state(np.asarray(q, dtype=float))
    low, high = scene.model.lowerPositionLimit, scene.model.upperPositionLimit
    rows: dict[str, list[np.ndarray]] = {}
    for name, joint, contact in zip(
        contacts.fingers, contacts.joints, contacts.contacts, strict=True
    ):
        wMc = state.wMo * contact.oMc
        J_c = wMc.toActionMatrixInverse() @ state.joint_jacobian(joint)
        rows.setdefault(name, []).append(J_c[2])  # the link point's velocity along z = n
    for finger in scene.hand.fingers:
        if finger.name not in rows:
            continue
        qi = np.array(finger.q_indices)
        vi = [scene.model.joints[j].idx_v for j in finger.joint_ids]
        A = np.array(rows[finger.name])[:, vi]
        rates = A @ finger.synergy
        if (rates > CLOSING_RATE_TOL).any():
            rate = float(rates[rates > CLOSING_RATE_TOL].min())
            opened = q[qi] - (pregrasp_distance / rate) * finger.synergy
            lo, hi = np.minimum(q_open[qi], q[qi]), np.maximum(q_open[qi], q[qi])
            pregrasp[qi] = np.clip(opened, lo, hi)
        closing = finger.synergy != 0.0
        if closing.any():
            dq = np.linalg.lstsq(
                A[:, closing], np.full(len(A), squeeze_depth), rcond=CLOSING_SQUEEZE_RCOND
            )[0]
            moved = qi[closing]
            squeeze[moved] = np.clip(q[moved] + dq, low[moved], high[moved])
    return pregrasp, squeeze


def backed_off(
    scene: Scene,
    q: npt.ArrayLike,
    *,
    clearance: float = PLACEMENT_CLEARANCE,
    axis: npt.ArrayLike | None = None,
) -> np.ndarray:
    """q with the free object moved back along ``axis`` (in the hand's root frame; default the
    hand's approach axis, :attr:`~pingrasp.scene.hands.Hand.approach`) until the hand at q clears
    it by ``clearance``, the least such move to 0.1 mm (:func:`clearing_offset`: bisection on coal
    distances); q itself when it already does.

    Raises:
        InvalidInputError: a fixed object, or a zero or non-finite axis.
        ModelError: still touching 2 object diameters + 1 m away.
    """
    if not scene.free_object:
        raise InvalidInputError("backed_off moves a free object: load_scene(free_object=True)")
    clearance = check_nonnegative(clearance, "clearance", "[m]")
    if axis is None:
        axis = scene.hand.approach
    direction = as_array(axis, (3,), "axis")
    norm = float(np.linalg.norm(direction))
    if norm == 0.0:
        raise InvalidInputError(f"axis must be a non-zero 3-vector, got {direction.tolist()}")
    direction = direction / norm
    state = scene.at(q)
    placements = state.geometry_data.oMg
    hand = [link.geometry for link in scene._links] + list(scene._palm)
    wMs = pin.SE3(placements[scene._object_geom])
    geometries = [scene.collision_model.geometryObjects[i].geometry for i in hand]
    hand_shapes = _placed(geometries, [placements[i] for i in hand])

    def gap(t: float) -> float:
        moved = pin.SE3(wMs.rotation, wMs.translation + t * direction)
        return _least_distance(hand_shapes, scene.object_shape, moved)

    t = clearing_offset(gap, clearance, reach=4.0 * scene.object_radius + 1.0)
    result = np.array(state.q)
    result[-7:-4] += t * direction
    return result


def _default_pose(hand: Hand, name: str) -> pin.SE3:
    offset = _OBJECT_OFFSETS.get((hand.name, name))
    pose = pin.SE3(hand.object_pose)
    if offset is not None:
        pose.translation = pose.translation + offset
    return pose


def _placed(geometries: list[coal.CollisionGeometry], placements: list[pin.SE3]) -> list:
    """Shapes with their coal transforms, for :func:`_least_distance`."""
    return [
        (g, coal.Transform3s(M.rotation, M.translation))
        for g, M in zip(geometries, placements, strict=True)
    ]


def _least_distance(hand_shapes: list, shape: coal.CollisionGeometry, wMs: pin.SE3) -> float:
    """The least signed distance from placed shapes (:func:`_placed`) to a shape at ``wMs``, by
    coal [m]."""
    target, request = coal.Transform3s(wMs.rotation, wMs.translation), coal.DistanceRequest()
    return min(
        float(coal.distance(g, T, shape, target, request, coal.DistanceResult()))
        for g, T in hand_shapes
    )


def clearing_offset(
    gap: Callable[[float], float], clearance: float, reach: float, tol: float = BISECTION_TOL
) -> float:
    """The least backing-off t >= 0 [m] (to ``tol``) at which ``gap(t) >= clearance``: 0 if it
    already is, else doubling steps from 1 mm to a clear t, then bisection between the last
    blocked and the first clear one (so ``gap`` is always clear at the t returned).

    Raises:
        ModelError: still blocked at ``reach`` [m].
    """
    if gap(0.0) >= clearance:
        return 0.0
    low, high = 0.0, 1e-3
    while gap(high) < clearance:
        low, high = high, 2.0 * high
        if low > reach:
            raise ModelError(
                f"the object still touches the open hand {reach:.3g} m back along its approach "
                "axis: is it larger than the hand, or the hand's open configuration closed?"
            )
    while high - low > tol:
        middle = 0.5 * (low + high)
        if gap(middle) >= clearance:
            high = middle
        else:
            low = middle
    return high


def _default_placement(
    hand: Hand, obj: str, shape: coal.CollisionGeometry, oMg: pin.SE3
) -> pin.SE3:
    """The hand's default object placement, backed off along its approach axis until the open
    hand clears the object by :data:`PLACEMENT_CLEARANCE` (unchanged when it already does)."""
    pose = _default_pose(hand, obj)
    axis = hand.approach
    data = hand.model.createData()
    geometry_data = pin.GeometryData(hand.collision_model)
    pin.framesForwardKinematics(hand.model, data, hand.q_open)
    pin.updateGeometryPlacements(hand.model, data, hand.collision_model, geometry_data)
    geometries = [g.geometry for g in hand.collision_model.geometryObjects]
    hand_shapes = _placed(geometries, list(geometry_data.oMg))  # the open hand, placed once

    def gap(t: float) -> float:
        moved = pin.SE3(pose.rotation, pose.translation + t * axis)
        return _least_distance(hand_shapes, shape, moved * oMg)

    shape.computeLocalAABB()
    size = float(np.linalg.norm(np.asarray(shape.aabb_local.max_) - shape.aabb_local.min_))
    t = clearing_offset(gap, PLACEMENT_CLEARANCE, reach=2.0 * size + 1.0)
    return pin.SE3(pose.rotation, pose.translation + t * axis)
