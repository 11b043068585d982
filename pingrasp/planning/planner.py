"""Grasp synthesis: sample approach poses, close the hand, score in batches, refine by annealing.

:func:`plan_grasps` works on a scene whose object is free (so a candidate is a configuration: the
hand's preshape and the object's placement in the hand's root frame, never a new model):

1. **Sample** approach poses. A candidate is an approach direction a (a unit vector in the object
   frame: the hand's approach axis is turned onto it), a roll about a, a standoff offset along a
   (about the hand's default grasp centre) and, where the hand has joints that do not close (a
   spread, the Allegro's thumb rotation), their preshape values. Directions are uniform on the sphere;
   the approach passes through the centre of the object's bounding box, or, every other random pose,
   through the centroid of a mesh's volume (which lies in an L's or a mug's material where the
   box's centre may not).
2. **Close** the hand at each candidate (:meth:`~pingrasp.Scene.close_hand`: whole-hand closing);
   where the open hand touches the object, the object is first backed off along the approach axis
   until it clears it by :data:`~pingrasp.scene.closing.PLACEMENT_CLEARANCE` (bisection on coal
   distances), so no candidate is wasted; those that still cannot be closed are counted by reason.
3. **Score** every closed grasp: closure verdict, margin and epsilon in one batch per contact count
   (:func:`~pingrasp.score_grasps`), epsilon with the torque scale of the object
   (1 / the radius of its bounding sphere about its frame origin, :attr:`Scene.object_radius`:
   the rule of :mod:`pingrasp.core.scaling` with the object known).
4. **Refine** the best ones by simulated annealing (as GraspIt!'s planner) over the same parameters:
   Gaussian steps whose size shrinks with the temperature, Metropolis acceptance on epsilon.

Grasps that touch with fewer contacts than closure needs, or that penetrate the object by more than
:data:`MAX_PENETRATION`, are never ranked as good; the plan is reproducible from its seed, and
``time_budget`` stops it cleanly with what it has.
"""

from __future__ import annotations

import inspect
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import coal
import numpy as np
import pinocchio as pin

from .._validation import check_choice, check_friction, check_int, check_positive, check_seed
from ..analysis.batch import score_grasps
from ..analysis.closure import CONES
from ..analysis.forces import ForceResult, optimal_contact_forces
from ..core.contact import Contact
from ..core.grasp_batch import GraspBatch
from ..core.scaling import object_torque_scale
from ..errors import InvalidInputError, InvalidTypeError, PingraspError
from ..scene.scene import Scene, load_scene
from ..scene.state import HandGrasp

if TYPE_CHECKING:
    from ..dynamics.hold import HoldResult

__all__ = [
    "MAX_PENETRATION",
    "METHODS",
    "METRICS",
    "GraspPlan",
    "PlannedGrasp",
    "plan_grasps",
    "random_grasps",
]

#: Deepest accepted penetration of a planned grasp [m].
MAX_PENETRATION = 1e-3

#: plan_grasps' object-loading keywords and their defaults: load_scene's own, read from it.
_LOADING_DEFAULTS = {
    name: inspect.signature(load_scene).parameters[name].default
    for name in ("scale", "convex", "inertia", "mass", "density")
}

#: Ranking metrics.
METRICS = ("epsilon", "margin", "hold")

#: Search methods after the random samples: simulated annealing (GraspIt!'s) or the cross-entropy
#: method (generations sampled from a Gaussian fitted to the best so far).
METHODS = ("anneal", "cem")

#: Two planned grasps are the same when their palm poses differ by less than this [m, rad].
DISTINCT_TRANSLATION = 0.005
DISTINCT_ROTATION = 0.1

#: A mesh whose volume is below this share of its bounding box's is aimed at by the box's centre.
AIM_MIN_VOLUME = 0.01


@dataclass(frozen=True, eq=False)
class PlannedGrasp:
    """One planned grasp.

    Attributes:
        palm_pose: the hand's root frame in the object frame, ``oMw``.
        q: the hand's joint configuration [rad, m].
        pregrasp_q: the hand's joints at the pregrasp, squeeze_q: at the squeeze (the rule of
            :meth:`~pingrasp.Scene.grasp_stages`) [rad, m].
        pregrasp_palm_pose, squeeze_palm_pose: the palm at the pregrasp and the squeeze (``oMw``),
            when it is not ``palm_pose`` (a grasp read from a file where the palm moves, as
            BODex's do), else None; :func:`~pingrasp.simulate_hold` moves the palm along them.
        contacts: the contacts (object frame).
        fingers: the finger of each contact.
        is_force_closure: the closure verdict (for the plan's ``cone``: the exact cones by
            default).
        status: the closure status (as :class:`~pingrasp.GraspScores.status`).
        margin: the closure margin [-].
        epsilon: Ferrari-Canny epsilon (L1) with ``torque_scale`` [N].
        torque_scale: the object's torque scale [1/m].
        holding: the smallest forces that hold the object against gravity along the hand's -z
            (:func:`~pingrasp.optimal_contact_forces`), or None when not force closure.
        penetration: the deepest link penetration at q [m] (0 when none).
        finger_status: per finger, touched / missed / blocked.
        parameters: the approach parameters (direction, roll, offset, preshape).
        hold: the hold test's result when the plan validated this grasp (``validate=``), else
            None (:func:`~pingrasp.simulate_hold`).
        hold_margin: with ``metric="hold"``, :func:`~pingrasp.hold_margin`'s margin (the multiple
            of DexGraspBench's pushes the contact forces and the squeeze's joint torques resist)
            [-], else None.
    """

    palm_pose: pin.SE3
    q: np.ndarray
    contacts: list[Contact]
    fingers: tuple[str, ...]
    is_force_closure: bool
    status: str
    margin: float
    epsilon: float
    torque_scale: float
    holding: ForceResult | None
    penetration: float
    finger_status: dict[str, str]
    parameters: dict = field(repr=False)
    pregrasp_q: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    squeeze_q: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    hold: HoldResult | None = field(default=None, repr=False)
    hold_margin: float | None = None
    pregrasp_palm_pose: pin.SE3 | None = field(default=None, repr=False)
    squeeze_palm_pose: pin.SE3 | None = field(default=None, repr=False)

    @property
    def held(self) -> bool | None:
        """The hold test's verdict, or None when it was not run."""
        return None if self.hold is None else bool(self.hold.held)

    @property
    def displacement(self) -> float | None:
        """The object's largest displacement in the hold test [m], or None when it was not run."""
        return None if self.hold is None else float(self.hold.max_translation)

    @property
    def scene_q(self) -> np.ndarray:
        """The configuration of the planning scene (free object) at this grasp: the hand's joints,
        then the object's pose in the hand's root frame as its free-flyer's 7 entries (``wMo``,
        the inverse of :attr:`palm_pose`), for :func:`~pingrasp.simulate_hold` or the viewer."""
        return np.concatenate([self.q, pin.SE3ToXYZQUAT(self.palm_pose.inverse())])


@dataclass(frozen=True, eq=False)
class GraspPlan:
    """The result of :func:`plan_grasps`.

    Attributes:
        grasps: distinct good grasps (force closure, no penetration beyond the limit), best first.
        closed: how many candidates were closed.
        force_closure: how many closed candidates were force closure (before removing duplicates).
        skipped: candidates that could not be closed: the open hand still touched the object
            after backing off (or closing failed), with the reasons counted in ``skip_reasons``.
        elapsed: wall time [s].
        stopped_by_budget: whether ``time_budget`` ended the search.
        timings: where the time went [s]: ``close``, ``score``, ``other``.
        reason: when ``grasps`` is empty, why.
        scene: the scene planned in.
        backed_off: candidates whose object was moved back along the approach axis until the
            open hand cleared it (:meth:`~pingrasp.Scene.backed_off`), then closed.
        skip_reasons: why candidates were skipped (first line of the error -> count).
        validation_errors: grasps of ``validate=`` on which the simulator failed (untested).
    """

    grasps: list[PlannedGrasp]
    closed: int
    force_closure: int
    skipped: int
    elapsed: float
    stopped_by_budget: bool
    timings: dict[str, float]
    reason: str | None = None
    scene: Scene | None = field(default=None, repr=False)
    backed_off: int = 0
    skip_reasons: dict[str, int] = field(default_factory=dict)
    validation_errors: int = 0

    def save(self, path: str | os.PathLike, *, format: str = "dexgraspbench") -> list[Path]:
        """Write the grasps in the field's format (:func:`pingrasp.save_grasps`): one ``.npy``
        per grasp as DexGraspBench reads it, the object's folder and the hand's MJCF.

        Raises:
            InvalidInputError: the plan has no scene or no grasps, the folder is not empty.
        """
        if self.scene is None:
            raise InvalidInputError("this GraspPlan has no scene: use pingrasp.save_grasps")
        from ..exchange import save_grasps

        return save_grasps(path, self.scene, self, format=format)


@dataclass
class _Candidate:
    direction: np.ndarray
    roll: float
    offset: float
    preshape: np.ndarray
    grasp: HandGrasp | None = None
    score: float = -np.inf
    status: str = ""
    margin: float = 0.0
    epsilon: float = 0.0
    penetration: float = np.inf  # [m], measured once, for force-closure candidates
    hold_margin: float | None = None  # with metric="hold", for force-closure candidates
    aim: int = 0  # the object point on the approach axis: 0 its box's centre, 1 its centroid

    @property
    def value(self) -> float:
        """The search's objective: the score of a good grasp (>= 0), else a grade in [-3, -2)
        that counts contacts made (up to 10) and the closure margin (<= 0: nearer closure is
        higher), so that a search with no good grasp yet still climbs towards one."""
        if np.isfinite(self.score):
            return self.score
        contacts = 0 if self.grasp is None else min(len(self.grasp.contacts), 10)
        return -3.0 + 0.05 * contacts + 0.45 * (1.0 + float(np.clip(self.margin, -1.0, 0.0)))


def _grasp_of(c: _Candidate) -> HandGrasp:
    """The closed grasp of a candidate that was closed (scored and planned ones all were)."""
    if c.grasp is None:  # pragma: no cover - only closed candidates get here
        raise RuntimeError("internal error: a candidate that was not closed was scored")
    return c.grasp


def _aim_points(scene: Scene) -> np.ndarray:
    """The object points approaches pass through (object frame) (2, 3) [m]: the centre of its
    bounding box and the centroid of a mesh's volume (coal's ``computeCOM``), which lies in the
    material of an L or a mug where the box's centre may not (a grasp across an L's empty
    corner can still be the best one: both are tried). A primitive's, or a mesh with no volume
    to speak of (an open or inside-out surface), is its box's centre twice."""
    shape = scene.object_shape
    shape.computeLocalAABB()
    low, high = np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_)
    centre = centroid = 0.5 * (low + high)
    if isinstance(shape, coal.BVHModelBase):
        found = np.asarray(shape.computeCOM(), dtype=float)
        volume = float(shape.computeVolume())
        box = float(np.prod(high - low))
        if volume > AIM_MIN_VOLUME * box and np.all((found >= low) & (found <= high)):
            centroid = found
    return np.array([scene.oMg.act(centre), scene.oMg.act(centroid)])


def _rotation_onto(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return pin.Quaternion.FromTwoVectors(a, b).matrix()


class _Planner:
    def __init__(
        self,
        scene: Scene,
        mu: float,
        metric: str,
        rng: np.random.Generator,
        deadline: float,
        cone: str = "exact",
    ):
        self.scene, self.mu, self.metric, self.rng, self.deadline = scene, mu, metric, rng, deadline
        self.cone = cone
        hand = scene.hand
        self.axis = hand.approach  # the hand's approach axis, in the root frame
        self.centre = hand.object_pose.translation
        self.radius = scene.object_radius
        self.torque_scale = object_torque_scale(self.radius)
        self.aim_points = _aim_points(scene)
        self.drawn_random = 0
        # Preshape joints: finger joints that do not close (synergy 0), sampled within +-30 % of
        # their range about the open value.
        low, high = scene.model.lowerPositionLimit, scene.model.upperPositionLimit
        self.preshape = [
            i for f in hand.fingers for k, i in enumerate(f.q_indices) if f.synergy[k] == 0
        ]
        self.preshape_low = np.array([low[i] for i in self.preshape])
        self.preshape_high = np.array([high[i] for i in self.preshape])
        self.closed = self.skipped = self.backed = 0
        self.skip_reasons: dict[str, int] = {}
        self.timings = {"close": 0.0, "score": 0.0}

    def out_of_time(self) -> bool:
        return time.monotonic() > self.deadline

    def random(self) -> _Candidate:
        d = self.rng.normal(size=3)
        q_open = self.scene.hand.q_open
        span = self.preshape_high - self.preshape_low
        pre = np.array([q_open[i] for i in self.preshape]) + 0.3 * span * self.rng.uniform(
            -1, 1, len(self.preshape)
        )
        self.drawn_random += 1  # every other random pose aims at the centroid
        return _Candidate(
            d / np.linalg.norm(d),
            float(self.rng.uniform(-np.pi, np.pi)),
            float(self.rng.uniform(-0.3, 0.3) * self.radius),
            np.clip(pre, self.preshape_low, self.preshape_high),
            aim=self.drawn_random % 2,
        )

    def neighbour(self, c: _Candidate, temperature: float) -> _Candidate:
        step = 0.5 * temperature
        d = c.direction + step * self.rng.normal(size=3)
        span = self.preshape_high - self.preshape_low
        pre = c.preshape + step * 0.2 * span * self.rng.normal(size=len(self.preshape))
        return _Candidate(
            d / np.linalg.norm(d),
            float(c.roll + step * self.rng.normal()),
            float(
                np.clip(
                    c.offset + step * 0.2 * self.radius * self.rng.normal(),
                    -0.5 * self.radius,
                    0.5 * self.radius,
                )
            ),
            np.clip(pre, self.preshape_low, self.preshape_high),
            aim=c.aim,
        )

    def drawn(self, pool: list[_Candidate], elite: int) -> _Candidate:
        """A candidate from the Gaussian fitted to the ``elite`` best of ``pool`` (the
        cross-entropy method): each parameter's mean and spread, the roll about the best's."""
        best = sorted(pool, key=lambda c: -c.value)[:elite]
        directions = np.array([c.direction for c in best])
        rolls = np.array([c.roll for c in best])
        rolls = best[0].roll + np.angle(np.exp(1j * (rolls - best[0].roll)))  # unwrapped
        offsets = np.array([c.offset for c in best])
        pre = np.array([c.preshape for c in best]).reshape(len(best), -1)
        span = self.preshape_high - self.preshape_low
        d = directions.mean(axis=0) + np.maximum(directions.std(axis=0), 0.05) * self.rng.normal(
            size=3
        )
        norm = float(np.linalg.norm(d))
        d = d / norm if norm > 0 else best[0].direction
        return _Candidate(
            d,
            float(rolls.mean() + max(rolls.std(), 0.05) * self.rng.normal()),
            float(
                np.clip(
                    offsets.mean() + max(offsets.std(), 0.01 * self.radius) * self.rng.normal(),
                    -0.5 * self.radius,
                    0.5 * self.radius,
                )
            ),
            np.clip(
                pre.mean(axis=0)
                + np.maximum(pre.std(axis=0), 0.02 * span) * self.rng.normal(size=pre.shape[1]),
                self.preshape_low,
                self.preshape_high,
            ),
            aim=best[0].aim,
        )

    def wMo(self, c: _Candidate) -> pin.SE3:
        """The object in the hand's root frame: its direction c.direction turned onto the axis."""
        R = pin.AngleAxis(c.roll, self.axis).matrix() @ _rotation_onto(c.direction, self.axis)
        target = self.centre + c.offset * self.axis
        return pin.SE3(R, target - R @ self.aim_points[c.aim])

    def close(self, c: _Candidate) -> None:
        scene = self.scene
        q = scene.neutral()
        q[self.preshape] = c.preshape
        q[-7:] = pin.SE3ToXYZQUAT(self.wMo(c))
        start = time.perf_counter()
        try:
            # Back off along the approach axis until the open hand clears the object: the offset
            # then says where the candidate really is, for its neighbours and for duplicates.
            cleared = scene.backed_off(q, axis=self.axis)
            moved = float(np.dot(cleared[-7:-4] - q[-7:-4], self.axis))
            if moved > 0.0:
                self.backed += 1
                c.offset += moved
            c.grasp = scene.close_hand(cleared, mu=self.mu)
            self.closed += 1
        except PingraspError as exc:
            self.skipped += 1
            why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            self.skip_reasons[why] = self.skip_reasons.get(why, 0) + 1
            c.grasp = None
        self.timings["close"] += time.perf_counter() - start

    def score(self, candidates: list[_Candidate]) -> None:
        start = time.perf_counter()
        members = []
        for c in candidates:
            if c.grasp is not None and len(c.grasp.contacts) >= 2:
                members.append(c)
            else:
                c.score, c.status = -np.inf, "too few contacts"
        if members:
            grasps = [_grasp_of(c) for c in members]
            batch = GraspBatch.from_arrays(
                [[k.point for k in g.contacts] for g in grasps],
                [[k.normal for k in g.contacts] for g in grasps],
                mu=self.mu,
            )
            scores = score_grasps(batch, cone=self.cone, object_radius=self.radius)
            for k, c in enumerate(members):
                c.status = str(scores.status[k])
                c.margin, c.epsilon = float(scores.margin[k]), float(scores.epsilon[k])
                value = c.epsilon if self.metric == "epsilon" else c.margin
                if scores.is_force_closure[k]:  # only force-closure grasps can be ranked
                    c.penetration = self.penetration(c)
                    if self.metric == "hold" and c.penetration <= MAX_PENETRATION:
                        value = c.hold_margin = self.hold_margin(c)
                c.score = value if c.penetration <= MAX_PENETRATION else -np.inf
        self.timings["score"] += time.perf_counter() - start

    def hold_margin(self, c: _Candidate) -> float:
        """The holding margin of a force-closure candidate (:func:`~pingrasp.hold_margin`), 0 when
        its LP cannot be set up or solved (no contacts at the hold test's tolerance)."""
        from ..dynamics.margin import hold_margin

        try:
            return hold_margin(self.scene, _grasp_of(c)).margin
        except PingraspError:
            return 0.0

    def penetration(self, c: _Candidate) -> float:
        """The deepest penetration of a finger link or of the palm into the object [m]."""
        return max(0.0, -self.scene.open_gap(_grasp_of(c).q))

    def planned(self, c: _Candidate) -> PlannedGrasp:
        scene, grasp = self.scene, _grasp_of(c)
        state = scene.at(grasp.q)
        holding = None
        if c.status == "force_closure":
            holding = optimal_contact_forces(grasp.contacts, state.gravity_wrench())
        nh = scene.model.nq - 7
        hand_q = np.array(grasp.q[:nh])
        return PlannedGrasp(
            palm_pose=state.wMo.inverse(),
            q=hand_q,
            contacts=grasp.contacts,
            fingers=grasp.fingers,
            is_force_closure=c.status == "force_closure",
            status=c.status,
            margin=c.margin,
            epsilon=c.epsilon,
            torque_scale=self.torque_scale,
            holding=holding,
            penetration=c.penetration,
            finger_status=grasp.finger_status,
            parameters={
                "direction": c.direction,
                "roll": c.roll,
                "offset": c.offset,
                "aim": self.aim_points[c.aim],
                "preshape": c.preshape,
            },
            pregrasp_q=np.array(grasp.pregrasp_q[:nh]),
            squeeze_q=np.array(grasp.squeeze_q[:nh]),
            hold_margin=c.hold_margin,
        )


def _distinct(grasps: list[_Candidate], planner: _Planner) -> list[_Candidate]:
    kept: list[tuple[_Candidate, pin.SE3]] = []
    for c in grasps:
        pose = planner.wMo(c)
        same = any(
            np.linalg.norm(pose.translation - other.translation) < DISTINCT_TRANSLATION
            and np.linalg.norm(pin.log3(pose.rotation.T @ other.rotation)) < DISTINCT_ROTATION
            for _, other in kept
        )
        if not same:
            kept.append((c, pose))
    return [c for c, _ in kept]


def plan_grasps(
    scene_or_object: Scene | str,
    *,
    hand: str | None = None,
    n_samples: int = 200,
    metric: str = "epsilon",
    seed: int = 0,
    time_budget: float | None = None,
    mu: float = 0.5,
    refine: int | None = None,
    starts: int = 3,
    random_only: bool = False,
    progress: Callable[[int, int], None] | None = None,
    scale: float = 1.0,
    convex: bool = False,
    inertia: str = "file",
    mass: float | None = None,
    density: float | None = None,
    validate: int = 0,
    validate_engine: str = "pinocchio",
    method: str = "anneal",
    cone: str = "exact",
) -> GraspPlan:
    """Find good grasps of an object with a hand, and rank them (see the module docstring).

    Args:
        scene_or_object: a :class:`~pingrasp.Scene` with a free object, or an object (a shipped
            name or a path; loaded with ``hand`` and ``free_object=True``).
        hand: the hand, when an object is given (default ``"three_finger"``); with a scene, at
            most its own hand's name (a scene carries its hand: another one is an error).
        n_samples: random approach poses closed in the sampling phase.
        metric: ``"epsilon"`` (Ferrari-Canny L1 at the object's torque scale), ``"margin"`` (the
            closure margin) or ``"hold"`` (:func:`~pingrasp.hold_margin`: how many times
            DexGraspBench's pushes the contact forces and the squeeze's joint torques resist, an
            LP per push, about 50 ms per force-closure candidate; its AUC for the hold test is
            0.78 on DexGraspBench's own verdicts, against 0.76 for epsilon).
        seed: the random seed; the same seed gives the same plan (without a time budget).
        time_budget: stop after this long [s], with what has been found.
        mu: Coulomb friction coefficient [-].
        refine: annealing steps after sampling (default ``n_samples``; 0 for none).
        starts: how many of the best sampled grasps the annealing starts from (one chain each).
        random_only: skip the annealing and spend its budget on more random samples (the baseline).
        progress: called as ``progress(done, total)`` after each closed candidate.
        scale, convex, inertia, mass, density: how an object given by name or path is loaded
            (as :func:`~pingrasp.load_scene`'s); a :class:`~pingrasp.Scene` is already loaded.
        validate: run the hold test (:func:`~pingrasp.simulate_hold`, DexGraspBench's protocol)
            on the ``validate`` best grasps and rank them: held first, then those not tested,
            then those that fell; each carries its :attr:`PlannedGrasp.hold`. A grasp the
            simulator fails on stays untested (``validation_errors`` counts it).
        validate_engine: ``"pinocchio"`` or ``"mujoco"``.
        method: the search after the random samples, ``"anneal"`` (simulated annealing from the
            ``starts`` best) or ``"cem"`` (the cross-entropy method: generations of up to 30 drawn
            from a Gaussian fitted to the 8 best so far, by the graded objective).
        cone: the friction cones of closure and epsilon (:func:`~pingrasp.score_grasps`):
            ``"exact"`` (the Coulomb cones) or ``"pyramid"`` (the inscribed 8-edge pyramids,
            faster to score).

    Returns:
        A :class:`GraspPlan`; an empty one says why (``reason``).

    Raises:
        InvalidInputError: n_samples <= 0, a time budget <= 0, an unknown metric, a fixed object.
    """
    n_samples = check_int(n_samples, "n_samples", 1, 10_000_000)
    validate = check_int(validate, "validate", 0, 10_000)
    check_choice(validate_engine, "validate_engine", ("pinocchio", "mujoco"))
    refine = n_samples if refine is None else check_int(refine, "refine", 0, 10_000_000)
    starts = check_int(starts, "starts", 1, 10_000)
    mu = check_friction(mu, "mu")
    seed = check_seed(seed)
    if metric not in METRICS:
        raise InvalidInputError(f"metric must be one of {', '.join(METRICS)}, got {metric!r}")
    method = check_choice(method, "method", METHODS)
    cone = check_choice(cone, "cone", CONES)
    if time_budget is not None:
        time_budget = check_positive(time_budget, "time_budget", "[s]")
    loading: dict[str, Any] = {"scale": scale, "convex": convex, "inertia": inertia}
    loading.update(mass=mass, density=density)
    if isinstance(scene_or_object, Scene):
        scene = scene_or_object
        if not scene.free_object:
            raise InvalidInputError(
                "plan_grasps needs a free object: load_scene(..., free_object=True)"
            )
        if hand is not None and hand != scene.hand.name:
            raise InvalidInputError(
                f"hand={hand!r}, but the scene given holds the {scene.hand.name!r} hand: pass the "
                "hand to load_scene, or give plan_grasps the object's name or path"
            )
        given = [k for k, v in loading.items() if v != _LOADING_DEFAULTS[k]]
        if given:
            raise InvalidInputError(
                f"{', '.join(given)} load an object; the scene given is already loaded: pass them "
                "to load_scene, or give plan_grasps the object's name or path"
            )
    else:
        hand = "three_finger" if hand is None else hand
        scene = load_scene(scene_or_object, hand=hand, free_object=True, **loading)
    start = time.monotonic()
    deadline = start + (time_budget if time_budget is not None else math.inf)
    planner = _Planner(scene, mu, metric, np.random.default_rng(seed), deadline, cone)
    total = n_samples + refine
    done = 0
    samples: list[_Candidate] = []
    budget = total if random_only else n_samples
    for _ in range(budget):
        if planner.out_of_time():
            break
        candidate = planner.random()
        planner.close(candidate)
        samples.append(candidate)
        done += 1
        if progress is not None:
            progress(done, total)
    planner.score(samples)
    found = [c for c in samples if np.isfinite(c.score)]
    closed = [c for c in samples if c.grasp is not None]
    if not random_only and refine and closed and method == "cem":
        used = 0
        pool = list(closed)
        while used < refine and not planner.out_of_time():
            size = min(30, refine - used)
            generation = [planner.drawn(pool, 8) for _ in range(size)]
            for candidate in generation:
                planner.close(candidate)
                done += 1
                if progress is not None:
                    progress(done, total)
            planner.score(generation)
            used += size
            found += [c for c in generation if np.isfinite(c.score)]
            pool += [c for c in generation if c.grasp is not None]
    elif not random_only and refine and closed:
        # From the best good grasps; with none yet, from the best graded ones (contacts, margin).
        ranked = sorted(found or closed, key=lambda c: -c.value)[:starts]
        per_chain = max(1, refine // len(ranked))
        for chain_start in ranked:
            current = chain_start
            for step in range(per_chain):
                if planner.out_of_time():
                    break
                temperature = 1.0 - step / per_chain
                candidate = planner.neighbour(current, max(temperature, 0.05))
                planner.close(candidate)
                planner.score([candidate])
                done += 1
                if progress is not None:
                    progress(done, total)
                if np.isfinite(candidate.score):
                    found.append(candidate)
                elif candidate.grasp is None:
                    continue
                gain = candidate.value - current.value
                scale = max(current.value, 1e-9) * 0.05 * max(temperature, 1e-3)
                if gain > 0 or planner.rng.uniform() < math.exp(gain / scale):
                    current = candidate
    ranked = _distinct(sorted(found, key=lambda c: -c.score), planner)
    elapsed = time.monotonic() - start
    timings = {**planner.timings, "other": max(0.0, elapsed - sum(planner.timings.values()))}
    reason = None
    if not ranked:
        reason = (
            f"no force-closure grasp among {planner.closed} closed candidates"
            + (
                f" ({planner.skipped} could not be closed: {sorted(planner.skip_reasons)[:1]})"
                if planner.skipped
                else ""
            )
            + ("; the time budget ran out" if planner.out_of_time() else "")
        )
    planned = [planner.planned(c) for c in ranked]
    errors = 0
    if validate and planned:
        planned, errors = _validated(scene, planned, validate, validate_engine)
    return GraspPlan(
        grasps=planned,
        closed=planner.closed,
        force_closure=len(found),
        skipped=planner.skipped,
        elapsed=elapsed,
        stopped_by_budget=planner.out_of_time(),
        timings=timings,
        reason=reason,
        scene=scene,
        backed_off=planner.backed,
        skip_reasons=dict(planner.skip_reasons),
        validation_errors=errors,
    )


def _validated(
    scene: Scene, grasps: list[PlannedGrasp], k: int, engine: str
) -> tuple[list[PlannedGrasp], int]:
    """The grasps with the k best hold-tested, ranked held, untested, fell (stable within each),
    and how many the simulator failed on."""
    import dataclasses

    from ..dynamics.hold import simulate_hold  # the hold test is downstream of planning
    from ..errors import SimulationError

    tested, errors = [], 0
    for grasp in grasps[:k]:
        try:
            tested.append(
                dataclasses.replace(grasp, hold=simulate_hold(scene, grasp, engine=engine))
            )
        except SimulationError:
            errors += 1
            tested.append(grasp)
    ordered = tested + grasps[k:]
    return sorted(ordered, key=lambda g: {True: 0, None: 1, False: 2}[g.held]), errors


def random_grasps(scene: Scene, n: int, *, seed: int = 0, mu: float = 0.5) -> list[HandGrasp]:
    """The hand closed at ``n`` random approach poses, as the planner samples them: the baseline
    a planner is measured against, and a mixed set (good, poor, missed) for testing metrics.

    Each pose turns a random direction of the object onto the hand's approach axis, with a random
    roll about it, a random offset along it (within 0.3 object radii) and a random preshape;
    where the open hand touches the object, the object is backed off along the axis until it
    clears it (:meth:`~pingrasp.Scene.backed_off`); a pose that still cannot be closed is skipped
    (so fewer than ``n`` may come back).

    Args:
        scene: a scene with a free object.
        n: approach poses to try.
        seed: the random seed.
        mu: friction coefficient of the contacts made [-].

    Returns:
        The :class:`~pingrasp.scene.state.HandGrasp` of each pose that could be closed, object pose in q.
    """
    if not isinstance(scene, Scene):
        raise InvalidTypeError("scene", "a Scene", scene)
    if not scene.free_object:
        raise InvalidInputError("random_grasps needs a Scene with a free object (free_object=True)")
    n = check_int(n, "n", 1, 10_000_000)
    mu = check_friction(mu, "mu")
    seed = check_seed(seed)
    planner = _Planner(scene, mu, "epsilon", np.random.default_rng(seed), math.inf)
    grasps = []
    for _ in range(n):
        candidate = planner.random()
        planner.close(candidate)
        if candidate.grasp is not None:
            grasps.append(candidate.grasp)
    return grasps
