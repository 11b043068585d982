"""The scene at one configuration and what it reads (compute once, then read).

:meth:`Scene.at <pingrasp.Scene.at>` returns a frozen :class:`SceneState`: one forward-kinematics
pass and one distance pass at q, read by every query (contacts, hand Jacobian, gravity wrench,
dynamics). Contacts come from coal distance queries between every collision geometry of every
finger (phalanges and fingertips) and the object's collision geometry: the witness point on the
object is the contact point, and coal's normal (from the finger to the object) is the inward
surface normal, the z axis of the contact frame; contact frames are expressed in the object frame
(``oMc``), ready for :func:`~pingrasp.grasp_map`. :class:`HandGrasp` is what closing the hand
(:mod:`pingrasp.scene.closing`) gives.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

import coal
import numpy as np
import pinocchio as pin

from .._validation import check_friction, check_nonnegative, check_positive
from ..core.contact import Contact, ContactModel, basis_rows
from ..errors import InvalidInputError, InvalidTypeError, ModelError, PenetrationError
from ..tolerances import CONTACT_TOL

if TYPE_CHECKING:
    from .scene import Scene

__all__ = [
    "CONTACTS_PER_LINK",
    "CONTACT_SPACING",
    "CONTACT_TOL",
    "HandGrasp",
    "SceneContacts",
    "SceneState",
]


#: Contacts of one link closer than this are merged [m]; at most this many per link.
CONTACT_SPACING = 0.004
CONTACTS_PER_LINK = 4


@dataclass(frozen=True, eq=False)
class SceneContacts:
    """Contacts of the hand with the object at one configuration.

    Attributes:
        contacts: one :class:`~pingrasp.Contact` per contact point, frames in the object frame.
        fingers: the finger of each contact (a finger may give several: phalanges and fingertip).
        links: the link (body frame name) of each contact.
        joints: the Pinocchio joint that moves each contact's link.
        distances: signed fingertip-object distance per finger [m] (negative: penetration).
        separated: fingers none of whose links is within the tolerance of the object.
        penetrating: fingers with a link deeper in the object than the tolerance (no contact made).
        link_collisions: fingers whose links other than the fingertip touch or penetrate the object.
    """

    contacts: list[Contact]
    fingers: tuple[str, ...]
    links: tuple[str, ...]
    joints: tuple[int, ...]
    distances: dict[str, float]
    separated: tuple[str, ...]
    penetrating: tuple[str, ...]
    link_collisions: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class HandGrasp:
    """The result of :meth:`Scene.close_hand`.

    Attributes:
        q: the configuration reached [rad, m].
        pregrasp_q: the pregrasp, before the fingers touch (see :meth:`Scene.grasp_stages`).
        squeeze_q: the squeeze, past the touch, that the fingers' controller presses towards.
        contacts: contacts of the links that touch the object (object frame).
        fingers: the finger of each contact, in the order of ``contacts``.
        finger_status: per finger, ``"touched"`` (a link touches the object), ``"missed"`` (its
            joints reached their limits untouched) or ``"blocked"`` (stopped by another finger before
            touching the object).
        blocked_by: per blocked finger, what stopped it (``"finger f2"``).
        missed: the fingers that missed.
        blocked: the fingers that were blocked.
        scene_contacts: the full :class:`SceneContacts` at ``q``.
    """

    q: np.ndarray
    contacts: list[Contact]
    fingers: tuple[str, ...]
    finger_status: dict[str, str]
    blocked_by: dict[str, str]
    missed: tuple[str, ...]
    blocked: tuple[str, ...]
    scene_contacts: SceneContacts = field(repr=False)
    scene: Scene | None = field(default=None, repr=False)
    pregrasp_q: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    squeeze_q: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)

    def _repr_html_(self) -> str:
        """In Jupyter: the grasp drawn (contacts, cones, the forces that hold the object against
        gravity), the viewer's static page in an iframe."""
        if self.scene is None:
            return f"<pre>{self!r}</pre>"
        from ..viz.viewer import notebook_html

        return notebook_html(self.scene, self.q, self.contacts, hold=True)


@dataclass(frozen=True, eq=False)
class _Link:
    """A collision geometry of a finger: which finger, which link, which joint moves it."""

    geometry: int
    name: str  # the geometry's name (the key of SceneState.link_distances)
    finger: str
    link: str
    joint: int
    chain_position: int  # index of its joint in the finger's joints
    is_tip: bool


@dataclass(frozen=True, eq=False)
class SceneState:
    """The scene at one configuration, computed once by :meth:`Scene.at`; every query reads it.

    Attributes:
        scene: the scene.
        q: the configuration [rad, m] (a read-only copy).
        data: Pinocchio's data after forward kinematics (frames placed; treat as read-only).
        geometry_data: coal placements and distance results of every pair (treat as read-only).
        wMo: the object frame in the world (the hand's root frame).
        link_distances: signed distance of each finger geometry to the object [m], by geometry name.
    """

    scene: Scene
    q: np.ndarray
    data: pin.Data = field(repr=False)
    geometry_data: pin.GeometryData = field(repr=False)
    wMo: pin.SE3
    link_distances: dict[str, float]

    def wMf(self, name: str) -> pin.SE3:
        """A frame's placement in the world at q."""
        return pin.SE3(self.data.oMf[self.scene.frame_id(name)])

    def oMf(self, name: str) -> pin.SE3:
        """A frame's placement in the object frame at q."""
        return self.wMo.actInv(self.wMf(name))

    @cached_property
    def _jacobians(self) -> pin.Data:
        data = self.scene.model.createData()
        pin.computeJointJacobians(self.scene.model, data, self.q)
        return data

    def joint_jacobian(self, joint: int) -> np.ndarray:
        """The spatial Jacobian of a joint's body in the world frame (Pinocchio's WORLD), (6, nv)."""
        return pin.getJointJacobian(self.scene.model, self._jacobians, joint, pin.WORLD)

    def gravity_wrench(self, gravity: float = 9.81) -> np.ndarray:
        """The weight of the object as a wrench in the object frame (torque about its origin).

        .. math::

            F = \\begin{bmatrix} f \\\\ c \\times f \\end{bmatrix}, \\quad
            f = R_{wo}^T (0, 0, -m g), \\quad c: \\text{centre of mass in o}

        Args:
            gravity: acceleration of gravity, along the world frame's -z [m/s^2].

        Returns:
            Shape (6,) [N, N m].
        """
        gravity = check_nonnegative(gravity, "gravity", "[m/s^2]")
        inertia = self.scene.object_inertia
        force = self.wMo.rotation.T @ np.array([0.0, 0.0, -inertia.mass * gravity])
        return np.concatenate([force, np.cross(inertia.lever, force)])

    def contacts(
        self,
        *,
        contact_model: ContactModel | str = ContactModel.POINT_FRICTION,
        mu: float = 0.5,
        torsion_mu: float = 0.0,
        tol: float = CONTACT_TOL,
        on_penetration: str = "raise",
    ) -> SceneContacts:
        """The contacts at this configuration, from coal distance queries.

        Every finger geometry whose signed distance d to the object has :math:`|d| \\le` ``tol``
        makes a contact at the witness point on the object's surface, with z along coal's normal
        (the inward normal: the face normal, or at an edge or vertex the direction from the finger
        to the nearest point). A box-shaped phalanx lying along a face gives up to
        :data:`CONTACTS_PER_LINK` contacts: the witness point and the points of its surface (corners,
        edge and face centres) that are also within ``tol``, at least :data:`CONTACT_SPACING` apart.

        Args:
            contact_model: contact model of every contact.
            mu: Coulomb friction coefficient [-].
            torsion_mu: torsional friction coefficient [m].
            tol: contact tolerance [m].
            on_penetration: ``"raise"`` (a :class:`~pingrasp.errors.PenetrationError`) or
                ``"report"`` (listed in ``penetrating``) for a link deeper than ``tol``.
        """
        contact_model = ContactModel.parse(contact_model)
        mu = check_friction(mu, "mu")
        torsion_mu = check_friction(torsion_mu, "torsion_mu")
        tol = check_positive(tol, "tol", "[m]")
        if on_penetration not in ("raise", "report"):
            raise InvalidInputError(
                f"on_penetration must be 'raise' or 'report', got {on_penetration!r}"
            )
        scene, state = self.scene, self
        contacts, fingers, links, joints = [], [], [], []
        penetrating, colliding, touching = set(), set(), set()
        tip_distance: dict[str, float] = {}
        for link in scene._links:
            d = state.link_distances[link.name]
            if link.is_tip:
                tip_distance[link.finger] = min(d, tip_distance.get(link.finger, np.inf))
            if d > tol:
                continue
            if not link.is_tip:
                colliding.add(link.finger)
            if d < -tol:
                if on_penetration == "raise":
                    raise PenetrationError(link.finger, -d, tol, link.link)
                penetrating.add(link.finger)
                continue
            touching.add(link.finger)
            for point, normal in _link_contacts(state, link, tol):
                contacts.append(
                    Contact.from_point_normal(point, normal, contact_model, mu, torsion_mu)
                )
                fingers.append(link.finger)
                links.append(link.link)
                joints.append(link.joint)
        order = list(scene.hand.finger_names)
        return SceneContacts(
            contacts,
            tuple(fingers),
            tuple(links),
            tuple(joints),
            {f: tip_distance.get(f, np.inf) for f in order},
            tuple(f for f in order if f not in touching and f not in penetrating),
            tuple(f for f in order if f in penetrating),
            tuple(f for f in order if f in colliding),
        )

    def open_gap(self) -> float:
        """The least signed distance from the hand's collision geometries (fingers and palm) to the
        object, by coal [m]: negative when they overlap."""
        results = self.geometry_data.distanceResults
        palm = [results[i].min_distance for i in self.scene._palm_pairs]
        return float(min([*self.link_distances.values(), *palm]))

    def hand_jacobian(self, contacts: SceneContacts | HandGrasp) -> np.ndarray:
        """The hand Jacobian :math:`J_h` (MLS eq. 5.14): contact-frame velocities of the links.

        .. math::

            J_h = \\begin{bmatrix} B_{c_1}^T \\mathrm{Ad}^{-1}_{g_{w c_1}} J^s_{l_1} \\\\ \\vdots
            \\end{bmatrix}, \\qquad J^s_{l_i}: \\text{Pinocchio's joint Jacobian in WORLD},

        so that :math:`J_h \\dot q` stacks, for each contact, the components (selected by its wrench
        basis) of the twist of the link-fixed frame that coincides with the contact frame, in
        contact coordinates. The grasp constraint of a rigid grasp is :math:`J_h \\dot q = G^T V_o`.

        Args:
            contacts: the :class:`SceneContacts` or :class:`HandGrasp` of this scene.

        Returns:
            Array of shape (sum of m_i, nv); the columns of the object's free-flyer, if any, are zero.
        """
        if isinstance(contacts, HandGrasp):
            contacts = contacts.scene_contacts
        if not isinstance(contacts, SceneContacts):
            raise InvalidTypeError(
                "contacts",
                "the SceneContacts or HandGrasp of this scene (it says which link each contact "
                "belongs to; a list of Contact does not)",
                contacts,
            )
        state, scene = self, self.scene
        rows = []
        for joint, contact in zip(contacts.joints, contacts.contacts, strict=True):
            wMc = state.wMo * contact.oMc
            J_c = wMc.toActionMatrixInverse() @ state.joint_jacobian(joint)
            if scene.free_object:
                J_c[:, -6:] = 0.0
            rows.append(J_c[list(basis_rows(contact.contact_model))])
        if not rows:
            return np.zeros((0, scene.model.nv))
        return np.vstack(rows)

    def distance_result(self, geometry: int) -> coal.DistanceResult:
        return self.geometry_data.distanceResults[self.scene._object_pair[geometry]]


def _link_contacts(
    state: SceneState, link: _Link, tol: float
) -> list[tuple[np.ndarray, np.ndarray]]:
    """(point, inward normal) in the object frame of one touching link's contacts."""
    result = state.distance_result(link.geometry)
    found = [_witness(state, result)]
    scene = state.scene
    gobj = scene.collision_model.geometryObjects[link.geometry]
    if isinstance(gobj.geometry, coal.Box):
        wMg = pin.SE3(state.geometry_data.oMg[link.geometry])
        wMs = pin.SE3(state.geometry_data.oMg[scene._object_geom])
        half = np.asarray(gobj.geometry.halfSide)
        grid = np.array(np.meshgrid(*[(-1.0, 0.0, 1.0)] * 3)).reshape(3, -1).T
        surface = grid[np.abs(grid).max(axis=1) == 1.0] * half  # 26 points on the box
        probe = coal.Sphere(1e-7)
        request, shape = coal.DistanceRequest(), scene.object_shape
        # A convex object apart from the link lies beyond the plane through its witness point
        # normal to n (the nearest point of a convex set): a point more than 2 tol behind that
        # plane is farther than tol from the object (tol of slack for coal's own tolerance).
        behind = None
        if not isinstance(shape, coal.BVHModelBase) and result.min_distance > 0.0:
            witness, n = np.asarray(result.getNearestPoint2()), np.asarray(result.normal)
            behind = (witness - np.array([wMg.act(local) for local in surface])) @ n > 2.0 * tol
        for k, local in enumerate(surface):
            if behind is not None and behind[k]:
                continue
            answer = coal.DistanceResult()
            point = wMg.act(local)
            d = coal.distance(
                probe,
                coal.Transform3s(np.eye(3), point),
                shape,
                coal.Transform3s(wMs.rotation, wMs.translation),
                request,
                answer,
            )
            if 0.0 <= d <= tol:
                found.append(_witness(state, answer))
    chosen: list[tuple[np.ndarray, np.ndarray]] = []
    for point, normal in found:  # the witness first, then farthest-apart points
        if len(chosen) >= CONTACTS_PER_LINK:
            break
        if all(np.linalg.norm(point - p) >= CONTACT_SPACING for p, _ in chosen):
            chosen.append((point, normal))
    return chosen


def _witness(state: SceneState, result: coal.DistanceResult) -> tuple[np.ndarray, np.ndarray]:
    point = state.wMo.actInv(np.array(result.getNearestPoint2()))
    normal = state.wMo.rotation.T @ np.array(result.normal)
    norm = float(np.linalg.norm(normal))
    if norm == 0.0:  # coal gives none for some mesh-against-mesh pairs (a BVH against a BVH)
        raise ModelError(
            "coal gave no contact normal for a link touching the object (a mesh against a mesh): "
            "load the object with convex=True or give the link a convex collision geometry"
        )
    return point, normal / norm
