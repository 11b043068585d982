"""A hand and an object in Pinocchio, with contacts from coal (MLS §5.4).

The world frame w is the hand's root frame (the hand is fixed there). The object is appended to the
hand's model, fixed at a placement ``wMo`` or on a free-flyer joint, and its frame is ``"object"`` for
the shipped models. Contacts come from coal distance queries between every collision geometry of
every finger (phalanges and fingertips) and the object's collision geometry: the witness point on
the object is the contact point, and coal's normal (from the finger to the object) is the inward
surface normal, the z axis of the contact frame; contact frames are expressed in the object frame
(``oMc``), ready for :func:`~pingrasp.grasp_map`.

**Objects as they are.** A mesh is used as a mesh (a coal BVH): contact points lie on the real
surface, also of non-convex objects. ``convex=True`` uses its true convex hull instead (coal's
``buildConvexHull``), and the scene says so (``Scene.object_geometry``). Physically impossible
objects are refused (:func:`~pingrasp.scene._objects.check_object`); an open mesh gets a warning and the mass
of its convex hull; a mesh whose extent is above 2 m or below 5 mm gets a warning that names
``scale``.

**Compute once, then read.** :meth:`Scene.at` returns a frozen :class:`SceneState`: one
forward-kinematics pass and one distance pass at q, read by every query (contacts, hand Jacobian,
gravity wrench, dynamics). The :class:`Scene` itself is not changed by queries.
"""

from __future__ import annotations

import dataclasses
import os
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

import coal
import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .._validation import (
    as_array,
    check_bool,
    check_choice,
    check_friction,
    check_int,
    check_nonnegative,
    check_positive,
    check_se3,
)
from ..core.contact import Contact, ContactModel, basis_rows
from ..errors import (
    FrameNotFoundError,
    InvalidInputError,
    InvalidTypeError,
    ModelError,
    PenetrationError,
)
from ._objects import (
    INERTIA_SOURCES,
    MESH_EXTENT_WARNING,
    SHIPPED_OBJECTS,
    _convex_hull,
    _geometry_inertia,
    _load_mesh,
    _mesh_object,
    _object_files,
    _open_edges,
    check_object,
)
from ._shapes import merged_mesh, with_mass
from ._urdf import load_urdf
from .hands import Hand, finger_sequence, load_hand, models_dir

if TYPE_CHECKING:
    from ..analysis.conventions import ObjectExtent

__all__ = [
    "CONTACT_TOL",
    "INERTIA_SOURCES",
    "PLACEMENT_CLEARANCE",
    "PREGRASP_DISTANCE",
    "SHIPPED_OBJECTS",
    "SQUEEZE_DEPTH",
    "HandGrasp",
    "Scene",
    "SceneContacts",
    "SceneState",
    "backed_off",
    "check_object",
    "load_scene",
    "models_dir",
]


#: Where a hand holds a shipped object (in the hand's root frame), when it differs from the hand's
#: default: the three-finger hand holds the bottle 2 cm along x, so that the fingers meet its body;
#: the Allegro holds the sphere a little farther out and higher.
_OBJECT_OFFSETS = {
    ("three_finger", "bottle"): np.array([0.02, 0.0, 0.0]),
    ("allegro", "sphere"): np.array([0.015, 0.0, 0.015]),
    ("allegro", "box"): np.array([-0.005, 0.0, -0.005]),
}

#: Default contact tolerance: a link within this distance of the surface touches it [m].
CONTACT_TOL = 1e-3

#: pingrasp's rule for the configurations before and after a grasp (DexGraspBench's pregrasp and
#: squeeze): at the pregrasp each touching finger is opened back along its synergy until every
#: contact point of its links has retracted at least this far from the object, to first order [m].
PREGRASP_DISTANCE = 0.01
#: ... and at the squeeze each touching link is driven this far into the object, to first order,
#: by the least-norm motion of its finger's closing joints: the controller then presses [m].
SQUEEZE_DEPTH = 0.005

#: The range of ``close_hand``'s contact tolerance [m].
MIN_CONTACT_TOL, MAX_CONTACT_TOL = 1e-7, 1e-2


#: The default placement leaves at least this gap between the open hand and the object [m].
PLACEMENT_CLEARANCE = 2e-3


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
        model: ContactModel | str = ContactModel.POINT_FRICTION,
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
            model: contact model of every contact.
            mu: Coulomb friction coefficient [-].
            torsion_mu: torsional friction coefficient [m].
            tol: contact tolerance [m].
            on_penetration: ``"raise"`` (a :class:`~pingrasp.errors.PenetrationError`) or
                ``"report"`` (listed in ``penetrating``) for a link deeper than ``tol``.
        """
        model = ContactModel.parse(model)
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
            for point, normal in scene._link_contacts(state, link, tol):
                contacts.append(Contact.from_point_normal(point, normal, model, mu, torsion_mu))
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
            rows.append(J_c[list(basis_rows(contact.model))])
        if not rows:
            return np.zeros((0, scene.model.nv))
        return np.vstack(rows)

    def distance_result(self, geometry: int) -> coal.DistanceResult:
        return self.geometry_data.distanceResults[self.scene._object_pair[geometry]]


@dataclass(frozen=True)
class _Probed:
    """What closing the hand reads at one configuration: the moving links' and watched finger
    pairs' distances, each exact at or below the probe's threshold (else a lower bound above it)."""

    q: np.ndarray
    links: dict[str, float]
    pairs: dict[int, float]


class _Probe:
    """Distances for :meth:`Scene.close_hand` without a full :class:`SceneState`: one Pinocchio
    data reused, only the pairs asked for, and the object's convex hull as a cheap lower bound
    (a point outside the hull is at least as far from the object), so that the exact mesh query
    runs only for links within ``threshold`` of the hull. Every comparison the closing makes with
    a value at most ``threshold`` sees the exact distance: the closing is the same, only faster."""

    def __init__(self, scene: Scene, threshold: float) -> None:
        self.scene, self.threshold = scene, threshold
        self.data = scene.model.createData()
        self.geometry_data = pin.GeometryData(scene.collision_model)
        self.request = coal.DistanceRequest()
        self.hull = scene._object_hull

    def __call__(self, q: np.ndarray, links: list[_Link], pairs: list[int]) -> _Probed:
        scene, data, gdata = self.scene, self.data, self.geometry_data
        cm = scene.collision_model
        pin.framesForwardKinematics(scene.model, data, q)
        pin.updateGeometryPlacements(scene.model, data, cm, gdata)
        found: dict[str, float] = {}
        if self.hull is not None:
            wMo = gdata.oMg[scene._object_geom]
            target = coal.Transform3s(wMo.rotation, wMo.translation)
        for link in links:
            if self.hull is not None:
                wMl = gdata.oMg[link.geometry]
                bound = coal.distance(
                    cm.geometryObjects[link.geometry].geometry,
                    coal.Transform3s(wMl.rotation, wMl.translation),
                    self.hull,
                    target,
                    self.request,
                    coal.DistanceResult(),
                )
                if bound > self.threshold:
                    found[link.name] = float(bound)
                    continue
            index = scene._object_pair[link.geometry]
            pin.computeDistance(cm, gdata, index)
            found[link.name] = float(gdata.distanceResults[index].min_distance)
        between = {}
        for index in pairs:
            pin.computeDistance(cm, gdata, index)
            between[index] = float(gdata.distanceResults[index].min_distance)
        return _Probed(q, found, between)


class Scene:
    """A hand and an object, loaded into Pinocchio and coal. Build it with :func:`load_scene`.

    Attributes:
        hand: the :class:`~pingrasp.scene.hands.Hand`.
        model: the Pinocchio model (hand joints first, then the object's free-flyer if any).
        collision_model: coal collision geometry of hand and object.
        visual_model: visual geometry of hand and object.
        object_name: the object's name.
        object_frame: name of the object's frame.
        object_shape: the object's coal collision shape, in its geometry frame (:attr:`oMg` in the
            object frame: the URDF's collision origin).
        oMg: the collision geometry's frame in the object frame.
        object_geometry: ``"primitive"``, ``"mesh"`` (used as it is) or ``"convex hull"``.
        object_inertia: the object's ``pin.Inertia`` in the object frame [kg, m, kg m^2].
        object_pieces: the object's collision pieces as ``(shape, oMs)`` in the object frame: one
            (``object_shape`` at ``oMg``), or the several of a URDF whose ``<collision>`` is a
            convex decomposition, which ``object_shape`` joins into one mesh for the contacts.
        inertia_source: ``"file"`` (the URDF's ``<inertial>``) or ``"geometry"`` (computed from
            the collision geometry; always so for a bare mesh).
        free_object: whether the object is on a free-flyer joint.
    """

    def __init__(
        self,
        hand: Hand,
        model: pin.Model,
        collision_model: pin.GeometryModel,
        visual_model: pin.GeometryModel,
        object_name: str,
        object_frame: str,
        free_object: bool,
        object_pose: pin.SE3,
        object_inertia: pin.Inertia,
        convex: bool,
        object_pieces: Sequence[tuple[coal.CollisionGeometry, pin.SE3]] = (),
        inertia_source: str = "file",
    ) -> None:
        self.hand = hand
        self.model = model
        self.collision_model = collision_model
        self.visual_model = visual_model
        self.object_name = object_name
        self.object_frame = object_frame
        self.free_object = free_object
        self._object_pose = object_pose
        self._object_frame_id = self.frame_id(object_frame)
        object_geoms = [
            i
            for i, g in enumerate(collision_model.geometryObjects)
            if g.parentFrame == self._object_frame_id or g.name.startswith(object_frame + "_")
        ]
        if len(object_geoms) != 1:
            raise ModelError(
                f"the object must have exactly one collision geometry, found {len(object_geoms)}"
            )
        self._object_geom = object_geoms[0]
        gobj = collision_model.geometryObjects[self._object_geom]
        self.object_geometry = "primitive"
        if isinstance(gobj.geometry, coal.BVHModelBase):
            mesh = gobj.geometry
            open_edges = _open_edges(mesh)
            if open_edges:
                warnings.warn(
                    f"the mesh of {object_name!r} is open ({open_edges} edges on one triangle "
                    "only): a bare mesh gets the mass and inertia of its convex hull, and contacts "
                    "may be found on either side of its surface",
                    stacklevel=3,
                )
            if convex:
                gobj.geometry = _convex_hull(mesh, object_name)
                self.object_geometry = "convex hull"
            else:
                self.object_geometry = "mesh"
            self._warn_extent(gobj.geometry)
        self.object_inertia = object_inertia
        self.object_shape = gobj.geometry
        # gobj.placement is relative to the parent joint; the object frame may sit anywhere on it.
        self.oMg = self.model.frames[self._object_frame_id].placement.actInv(gobj.placement)
        whole = ((self.object_shape, self.oMg),)  # convex=True: the hull of every piece
        self.object_pieces = whole if convex or not object_pieces else tuple(object_pieces)
        self.inertia_source = inertia_source
        check_object(object_name, object_inertia, self.object_shape)
        self._object_hull: coal.ConvexBase | None = None  # a mesh's hull, for closing the hand
        if isinstance(self.object_shape, coal.BVHModelBase):
            try:
                self._object_hull = _convex_hull(self.object_shape, object_name)
            except ModelError:  # qhull or coal refused it: every query is then exact
                self._object_hull = None
        self._setup_pairs()
        self._check_clear_of_palm()

    def _warn_extent(self, shape: coal.CollisionGeometry) -> None:
        shape.computeLocalAABB()
        extent = float(
            np.max(np.asarray(shape.aabb_local.max_) - np.asarray(shape.aabb_local.min_))
        )
        low, high = MESH_EXTENT_WARNING
        if not low <= extent <= high:
            warnings.warn(
                f"the mesh of {self.object_name!r} is {extent:.4g} m across: is it in another unit? "
                "Pass scale= to load_scene (e.g. scale=0.001 for millimetres)",
                stacklevel=4,
            )

    def _setup_pairs(self) -> None:
        """Collision pairs: every finger geometry against the object and against other fingers."""
        cm = self.collision_model
        finger_of = self.hand.finger_of_joint()
        self._links: list[_Link] = []
        tips = {f.name: self.model.getFrameId(f.tip_frame) for f in self.hand.fingers}
        for i, g in enumerate(cm.geometryObjects):
            finger = finger_of.get(g.parentJoint)
            if finger is None:
                continue
            spec = self.hand.finger(finger)
            frame = self.model.frames[g.parentFrame]
            self._links.append(
                _Link(
                    i,
                    g.name,
                    finger,
                    frame.name,
                    g.parentJoint,
                    spec.joint_ids.index(g.parentJoint),
                    g.parentFrame == tips[finger],
                )
            )
        for f in self.hand.fingers:  # a tip frame without its own geometry: the last link's
            mine = [link for link in self._links if link.finger == f.name]
            if not mine:
                raise ModelError(f"finger {f.name!r} has no collision geometry")
            if not any(link.is_tip for link in mine):
                last = max(link.chain_position for link in mine)
                self._links = [
                    dataclasses.replace(link, is_tip=True)
                    if link.finger == f.name and link.chain_position == last
                    else link
                    for link in self._links
                ]
        # The q indices of the joints that move each link: its finger's, up to its own.
        self._drives = {
            link.name: tuple(self.hand.finger(link.finger).q_indices[: link.chain_position + 1])
            for link in self._links
        }
        self._palm = [
            i
            for i, g in enumerate(cm.geometryObjects)
            if i != self._object_geom and g.parentJoint not in finger_of and g.parentJoint == 0
        ]
        pairs = [pin.CollisionPair(link.geometry, self._object_geom) for link in self._links]
        pairs += [pin.CollisionPair(p, self._object_geom) for p in self._palm]
        self._finger_pairs = [
            (a, b) for a in self._links for b in self._links if a.finger < b.finger
        ]
        pairs += [pin.CollisionPair(a.geometry, b.geometry) for a, b in self._finger_pairs]
        for pair in pairs:
            cm.addCollisionPair(pair)
        find = cm.findCollisionPair
        self._object_pair = {
            link.geometry: find(pin.CollisionPair(link.geometry, self._object_geom))
            for link in self._links
        }
        self._palm_pairs = [find(pin.CollisionPair(p, self._object_geom)) for p in self._palm]
        self._finger_pair_index = [
            find(pin.CollisionPair(a.geometry, b.geometry)) for a, b in self._finger_pairs
        ]

    def _check_clear_of_palm(self) -> None:
        """Refuse an object placed through the palm (coal's signed distance at the open hand)."""
        state = self.at(self.neutral())
        for index in self._palm_pairs:
            distance = float(state.geometry_data.distanceResults[index].min_distance)
            if distance < 0.0:
                raise ModelError(
                    f"the object {self.object_name!r} penetrates the palm by {-distance * 1e3:.3g} mm "
                    f"at its pose {np.round(self._object_pose.translation, 4).tolist()} m; place it "
                    "clear of the palm (object_pose, in the hand's root frame)"
                )

    # --- names and configurations ------------------------------------------------------------

    @property
    def fingers(self) -> tuple[str, ...]:
        """The hand's finger names."""
        return tuple(self.hand.finger_names)

    def frame_id(self, name: str) -> int:
        """The index of a frame, by name.

        Raises:
            FrameNotFoundError: no frame has that name; the error lists the valid ones.
        """
        if not isinstance(name, str) or not self.model.existFrame(name):
            raise FrameNotFoundError(name, [f.name for f in self.model.frames])
        return self.model.getFrameId(name)

    def neutral(self) -> np.ndarray:
        """The open hand with the object at its initial placement."""
        q = np.concatenate([self.hand.q_open, np.zeros(7 if self.free_object else 0)])
        if self.free_object:
            q[-7:] = pin.SE3ToXYZQUAT(self._object_pose)
        return q

    def check_q(self, q: npt.ArrayLike) -> np.ndarray:
        """q as an array, checked: shape (nq,), finite, the object's quaternion of unit norm (a
        free object), the hand's joints within their limits.

        Raises:
            InvalidInputError: what is wrong with q, and how to fix it.
        """
        q = as_array(q, (self.model.nq,), "q")
        if self.free_object:
            norm = float(np.linalg.norm(q[-4:]))
            if abs(norm - 1.0) > 1e-6:
                raise InvalidInputError(
                    f"q[-4:], the object's orientation quaternion (x, y, z, w), has norm {norm:.6g}, "
                    "not 1; normalise it (pin.Quaternion(...).normalized())"
                )
        hand = slice(0, self.model.nq - (7 if self.free_object else 0))
        low, high = self.model.lowerPositionLimit[hand], self.model.upperPositionLimit[hand]
        outside = (q[hand] < low - 1e-12) | (q[hand] > high + 1e-12)
        if outside.any():
            index = int(np.flatnonzero(outside)[0])
            raise InvalidInputError(
                f"q[{index}] = {q[index]:.4g} is outside its joint limits "
                f"[{low[index]:.4g}, {high[index]:.4g}]"
            )
        return q

    def at(self, q: npt.ArrayLike) -> SceneState:
        """The scene at q: one forward-kinematics and one distance pass, frozen.

        Raises:
            InvalidInputError: q has the wrong size, is outside the joint limits, or its object
                quaternion is not a unit one.
        """
        if isinstance(q, SceneState):
            raise InvalidTypeError(
                "q",
                "a configuration (a SceneState answers its own queries: state.contacts(), "
                "state.gravity_wrench(), state.hand_jacobian(...), state.wMo)",
                q,
            )
        q = self.check_q(q).copy()
        q.setflags(write=False)
        return self._state(q)

    def _state(self, q: np.ndarray) -> SceneState:
        data = self.model.createData()
        geometry_data = pin.GeometryData(self.collision_model)
        pin.framesForwardKinematics(self.model, data, q)
        pin.updateGeometryPlacements(self.model, data, self.collision_model, geometry_data)
        pin.computeDistances(self.collision_model, geometry_data)
        link_distances = {
            link.name: float(
                geometry_data.distanceResults[self._object_pair[link.geometry]].min_distance
            )
            for link in self._links
        }
        wMo = pin.SE3(data.oMf[self._object_frame_id])
        return SceneState(self, q, data, geometry_data, wMo, link_distances)

    @property
    def object_frame_id(self) -> int:
        """The index of the object's body frame in :attr:`model` (its geometries hang from it)."""
        return self._object_frame_id

    @property
    def object_geometry_id(self) -> int:
        """The index of the object's collision geometry in :attr:`collision_model`."""
        return self._object_geom

    def _object_corners(self) -> np.ndarray:
        """The corners of the object geometry's bounding box, in the object frame (8, 3) [m]."""
        shape = self.object_shape
        shape.computeLocalAABB()
        low, high = np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_)
        corners = np.array(np.meshgrid(*zip(low, high, strict=True))).reshape(3, -1).T
        return corners @ self.oMg.rotation.T + self.oMg.translation

    @property
    def object_extent(self) -> ObjectExtent:
        """The object's :class:`~pingrasp.analysis.conventions.ObjectExtent` (centre of mass, bounding box
        maximum corner, max radius about the centre of mass), for the peers' torque rules. The
        box and the radius come from the geometry's bounding box (for a mesh the radius is then an
        upper bound of GraspIt!'s, which takes the farthest vertex)."""
        from ..analysis.conventions import ObjectExtent

        corners = self._object_corners()
        com = np.array(self.object_inertia.lever)
        return ObjectExtent(
            com, corners.max(axis=0), float(np.linalg.norm(corners - com, axis=1).max())
        )

    @property
    def object_radius(self) -> float:
        """The radius of the object's bounding sphere about its frame origin [m]. It is the largest
        distance from the origin of a corner of its collision geometry's bounding box (in the
        geometry frame, mapped to the object frame). ``1 / object_radius`` is the torque scale of
        :mod:`pingrasp.core.scaling` for grasps of this object."""
        return float(np.linalg.norm(self._object_corners(), axis=1).max())

    def _repr_html_(self) -> str:
        """In Jupyter: the hand and the object at :meth:`neutral`, the viewer's static page in an
        iframe."""
        from ..viz.viewer import notebook_html

        return notebook_html(self, self.neutral())

    # --- contacts ------------------------------------------------------------------------------

    def contacts(
        self,
        q: npt.ArrayLike,
        *,
        model: ContactModel | str = ContactModel.POINT_FRICTION,
        mu: float = 0.5,
        torsion_mu: float = 0.0,
        tol: float = CONTACT_TOL,
        on_penetration: str = "raise",
    ) -> SceneContacts:
        """The contacts at q: ``self.at(q).contacts(...)`` (:meth:`SceneState.contacts`)."""
        return self.at(q).contacts(
            model=model, mu=mu, torsion_mu=torsion_mu, tol=tol, on_penetration=on_penetration
        )

    def gravity_wrench(self, q: npt.ArrayLike, gravity: float = 9.81) -> np.ndarray:
        """The object's weight at q: ``self.at(q).gravity_wrench(gravity)``
        (:meth:`SceneState.gravity_wrench`) [N, N m]."""
        return self.at(q).gravity_wrench(gravity)

    def object_placement(self, q: npt.ArrayLike) -> pin.SE3:
        """``wMo``, the object frame in the world at q: ``self.at(q).wMo``."""
        return self.at(q).wMo

    def hand_jacobian(self, q: npt.ArrayLike, contacts: SceneContacts | HandGrasp) -> np.ndarray:
        """:math:`J_h` at q: ``self.at(q).hand_jacobian(contacts)`` (:meth:`SceneState.hand_jacobian`)."""
        return self.at(q).hand_jacobian(contacts)

    def open_gap(self, q: npt.ArrayLike) -> float:
        """The open hand's least distance to the object at q: ``self.at(q).open_gap()`` [m]."""
        return self.at(q).open_gap()

    def _link_contacts(
        self, state: SceneState, link: _Link, tol: float
    ) -> list[tuple[np.ndarray, np.ndarray]]:
        """(point, inward normal) in the object frame of one touching link's contacts."""
        result = state.distance_result(link.geometry)
        found = [self._witness(state, result)]
        gobj = self.collision_model.geometryObjects[link.geometry]
        if isinstance(gobj.geometry, coal.Box):
            wMg = pin.SE3(state.geometry_data.oMg[link.geometry])
            wMs = pin.SE3(state.geometry_data.oMg[self._object_geom])
            half = np.asarray(gobj.geometry.halfSide)
            grid = np.array(np.meshgrid(*[(-1.0, 0.0, 1.0)] * 3)).reshape(3, -1).T
            surface = grid[np.abs(grid).max(axis=1) == 1.0] * half  # 26 points on the box
            probe = coal.Sphere(1e-7)
            request, shape = coal.DistanceRequest(), self.object_shape
            for local in surface:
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
                    found.append(self._witness(state, answer))
        chosen: list[tuple[np.ndarray, np.ndarray]] = []
        for point, normal in found:  # the witness first, then farthest-apart points
            if len(chosen) >= CONTACTS_PER_LINK:
                break
            if all(np.linalg.norm(point - p) >= CONTACT_SPACING for p, _ in chosen):
                chosen.append((point, normal))
        return chosen

    @staticmethod
    def _witness(state: SceneState, result: coal.DistanceResult) -> tuple[np.ndarray, np.ndarray]:
        point = state.wMo.actInv(np.array(result.getNearestPoint2()))
        normal = state.wMo.rotation.T @ np.array(result.normal)
        norm = float(np.linalg.norm(normal))
        if norm == 0.0:  # pragma: no cover - coal always gives a normal for a touching pair
            raise ModelError("coal gave no normal for a touching pair")
        return point, normal / norm

    # --- clearing the open hand ----------------------------------------------------------------

    def backed_off(
        self,
        q: npt.ArrayLike,
        *,
        clearance: float = PLACEMENT_CLEARANCE,
        axis: npt.ArrayLike | None = None,
    ) -> np.ndarray:
        """q with the free object moved back along ``axis`` (in the hand's root frame; default the
        hand's approach axis, from the palm to its default object centre) until the hand at q clears
        it by ``clearance``, the least such move to 0.1 mm (:func:`backed_off`: bisection on coal
        distances); q itself when it already does.

        Raises:
            InvalidInputError: a fixed object, or a zero or non-finite axis.
            ModelError: still touching 2 object diameters + 1 m away.
        """
        if not self.free_object:
            raise InvalidInputError("backed_off moves a free object: load_scene(free_object=True)")
        clearance = check_nonnegative(clearance, "clearance", "[m]")
        if axis is None:
            axis = self.hand.object_pose.translation
        direction = as_array(axis, (3,), "axis")
        norm = float(np.linalg.norm(direction))
        if norm == 0.0:
            raise InvalidInputError(f"axis must be a non-zero 3-vector, got {direction.tolist()}")
        direction = direction / norm
        state = self.at(q)
        placements = state.geometry_data.oMg
        hand = [link.geometry for link in self._links] + list(self._palm)
        wMs = pin.SE3(placements[self._object_geom])
        geometries = [self.collision_model.geometryObjects[i].geometry for i in hand]
        hand_shapes = _placed(geometries, [placements[i] for i in hand])

        def gap(t: float) -> float:
            moved = pin.SE3(wMs.rotation, wMs.translation + t * direction)
            return _least_distance(hand_shapes, self.object_shape, moved)

        t = backed_off(gap, clearance, reach=4.0 * self.object_radius + 1.0)
        result = np.array(state.q)
        result[-7:-4] += t * direction
        return result

    # --- closing the hand ----------------------------------------------------------------------

    def close_hand(
        self,
        q_open: npt.ArrayLike | None = None,
        *,
        fingers: Sequence[str] | None = None,
        model: ContactModel | str = ContactModel.POINT_FRICTION,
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
            model, mu, torsion_mu: the contact model of the contacts made.
            tol: contact tolerance [m].
            steps: steps over each finger's range (the bisection refines within a step).

        Raises:
            InvalidInputError: a finger already touches the object in ``q_open``.
        """
        q = self.check_q(self.neutral() if q_open is None else q_open).copy()
        tol = check_positive(tol, "tol", "[m]")
        if not MIN_CONTACT_TOL <= tol <= MAX_CONTACT_TOL:
            raise InvalidInputError(
                f"tol must be from {MIN_CONTACT_TOL:g} to {MAX_CONTACT_TOL:g} m, got {tol!r}: "
                "below, coal's distances (about 1e-9 m on meshes) never come that close and no "
                "finger would touch; above, fingers count as touching a centimetre away"
            )
        steps = check_int(steps, "steps", 2, 100_000)
        chosen = finger_sequence(self.hand, fingers)
        start = self._state(q)
        for link in self._links:
            d = start.link_distances[link.name]
            if link.finger in {f.name for f in chosen} and d <= tol:
                raise InvalidInputError(
                    f"finger {link.finger} ({link.link}) already touches the object in q_open "
                    f"(distance {d:.3g} m); open the hand further or move the object"
                )
        low, high = self.model.lowerPositionLimit, self.model.upperPositionLimit
        velocity = np.zeros(self.model.nq)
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
        results = start.geometry_data.distanceResults
        pairs = [
            (pair, index)
            for pair, index in zip(self._finger_pairs, self._finger_pair_index, strict=True)
            if results[index].min_distance > tol / 2
        ]
        touched: set[str] = set()
        blocked_by: dict[str, str] = {}
        probe = _Probe(self, tol)

        def event(probed: _Probed, tol: float) -> bool:
            """Whether a moving link is within tol/2 of the object, or two fingers of each other."""
            return any(d <= tol / 2 for d in probed.links.values()) or any(
                d <= tol / 2 for d in probed.pairs.values()
            )

        for _ in range(20 * steps):
            if not active.any():
                break
            step = np.where(active, velocity, 0.0)
            # Only links that still move can start a new touch.
            closing = active.tolist()
            moving = [
                link for link in self._links if any(closing[i] for i in self._drives[link.name])
            ]
            names = {link.name for link in moving}
            watched = [(p, i) for p, i in pairs if p[0].name in names or p[1].name in names]
            indices = [i for _, i in watched]
            state = probe(np.clip(q + step, low, high), moving, indices)
            if event(state, tol):
                t_low, t_high = 0.0, 1.0
                for _ in range(50):
                    mid = 0.5 * (t_low + t_high)
                    trial = probe(np.clip(q + mid * step, low, high), moving, indices)
                    if event(trial, 0.0):  # something penetrates: back off
                        t_high = mid
                    elif event(trial, tol):  # within tol/2, not penetrating
                        state = trial
                        break
                    else:
                        t_low = mid
                else:
                    state = probe(np.clip(q + t_low * step, low, high), moving, indices)
            q = np.array(state.q)
            # Joints at their limits stop.
            at_limit = ((velocity > 0) & (q >= high - 1e-12)) | (
                (velocity < 0) & (q <= low + 1e-12)
            )
            active &= ~at_limit
            # A link that touches the object stops the joints that move it (a link that does not
            # move is where it was, already stopped or clear).
            for link in moving:
                if state.links[link.name] <= tol / 2 + 1e-12:
                    touched.add(link.finger)
                    self._stop(active, link)
            for (a, b), index in watched:
                if state.pairs[index] <= tol / 2 + 1e-12:
                    for x, y in ((a, b), (b, a)):
                        self._stop(active, x)
                        if x.finger not in touched:
                            blocked_by.setdefault(x.finger, f"finger {y.finger}")
        scene_contacts = self.contacts(q, model=model, mu=mu, torsion_mu=torsion_mu, tol=tol)
        pregrasp_q, squeeze_q = self._stages(start.q, q, scene_contacts)
        status: dict[str, str] = {}
        for finger in self.hand.fingers:
            if finger.name in set(scene_contacts.fingers):
                status[finger.name] = "touched"
            elif finger.name in blocked_by:
                status[finger.name] = "blocked"
            elif finger in chosen:
                status[finger.name] = "missed"
            else:
                status[finger.name] = "not closed"
        return HandGrasp(
            q.copy(),
            scene_contacts.contacts,
            scene_contacts.fingers,
            status,
            {f: why for f, why in blocked_by.items() if status[f] == "blocked"},
            tuple(f for f, s in status.items() if s == "missed"),
            tuple(f for f, s in status.items() if s == "blocked"),
            scene_contacts,
            self,
            pregrasp_q,
            squeeze_q,
        )

    def grasp_stages(
        self,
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
        q = self.check_q(q)
        q_open = self.check_q(self.neutral() if q_open is None else q_open)
        pregrasp_distance = check_nonnegative(pregrasp_distance, "pregrasp_distance", "[m]")
        squeeze_depth = check_nonnegative(squeeze_depth, "squeeze_depth", "[m]")
        contacts = self.contacts(q, on_penetration="report")
        return self._stages(q_open, q, contacts, pregrasp_distance, squeeze_depth)

    def _stages(
        self,
        q_open: np.ndarray,
        q: np.ndarray,
        contacts: SceneContacts,
        pregrasp_distance: float = PREGRASP_DISTANCE,
        squeeze_depth: float = SQUEEZE_DEPTH,
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`grasp_stages` on checked input, from the contacts at q."""
        pregrasp, squeeze = np.array(q, dtype=float), np.array(q, dtype=float)
        if not contacts.contacts:
            return pregrasp, squeeze
        state = self._state(np.asarray(q, dtype=float))
        low, high = self.model.lowerPositionLimit, self.model.upperPositionLimit
        rows: dict[str, list[np.ndarray]] = {}
        for name, joint, contact in zip(
            contacts.fingers, contacts.joints, contacts.contacts, strict=True
        ):
            wMc = state.wMo * contact.oMc
            J_c = wMc.toActionMatrixInverse() @ state.joint_jacobian(joint)
            rows.setdefault(name, []).append(J_c[2])  # the link point's velocity along z = n
        for finger in self.hand.fingers:
            if finger.name not in rows:
                continue
            qi = np.array(finger.q_indices)
            vi = [self.model.joints[j].idx_v for j in finger.joint_ids]
            A = np.array(rows[finger.name])[:, vi]
            rates = A @ finger.synergy
            if (rates > 1e-9).any():
                rate = float(rates[rates > 1e-9].min())
                opened = q[qi] - (pregrasp_distance / rate) * finger.synergy
                lo, hi = np.minimum(q_open[qi], q[qi]), np.maximum(q_open[qi], q[qi])
                pregrasp[qi] = np.clip(opened, lo, hi)
            closing = finger.synergy != 0.0
            if closing.any():
                dq = np.linalg.lstsq(A[:, closing], np.full(len(A), squeeze_depth), rcond=1e-6)[0]
                moved = qi[closing]
                squeeze[moved] = np.clip(q[moved] + dq, low[moved], high[moved])
        return pregrasp, squeeze

    def _stop(self, active: np.ndarray, link: _Link) -> None:
        """Stop the joints of the link's finger up to and including the link's own joint."""
        for index in self._drives[link.name]:
            active[index] = False

    # --- the hand Jacobian ---------------------------------------------------------------------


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


def backed_off(
    gap: Callable[[float], float], clearance: float, reach: float, tol: float = 1e-4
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
    axis = hand.object_pose.translation / np.linalg.norm(hand.object_pose.translation)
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
    t = backed_off(gap, PLACEMENT_CLEARANCE, reach=2.0 * size + 1.0)
    return pin.SE3(pose.rotation, pose.translation + t * axis)


def _joined(
    body: pin.Model, collision: pin.GeometryModel, frame: pin.Frame, path: Path
) -> tuple[pin.GeometryModel, list[tuple[coal.CollisionGeometry, pin.SE3]]]:
    """The link's collision geometries as ``(shape, oMs)`` in the link frame, and a collision model
    with one geometry: the link's own, or the pieces joined into one mesh (:func:`merged_mesh`)."""
    pieces = [(g.geometry, frame.placement.actInv(g.placement)) for g in collision.geometryObjects]
    if not pieces:
        raise ModelError(f"{path}: the object's link has no <collision> geometry")
    if len(pieces) == 1:
        return collision, pieces
    joined = pin.GeometryModel()
    joined.addGeometryObject(
        pin.GeometryObject(
            f"{frame.name}_0",
            frame.parentJoint,
            body.getFrameId(frame.name),
            frame.placement,
            merged_mesh(pieces),
            str(path),
        )
    )
    return joined, pieces


def load_scene(
    obj: str | os.PathLike,
    *,
    hand: str | os.PathLike | Hand = "three_finger",
    object_pose: pin.SE3 | None = None,
    palm_pose: pin.SE3 | None = None,
    free_object: bool = False,
    convex: bool = False,
    scale: float = 1.0,
    inertia: str = "file",
    mass: float | None = None,
    density: float | None = None,
    hand_description: object = None,
) -> Scene:
    """Load a hand and an object into Pinocchio and coal.

    Args:
        obj: a shipped object's name (``"box"``, ``"cylinder"``, ``"sphere"``, ``"bottle"``), or the
            path to a URDF with a single link (its ``<collision>`` one geometry or several, as a
            convex decomposition's pieces), or to a mesh (.stl, .obj, .dae, .ply).
        hand: a shipped hand's name (:data:`~pingrasp.scene.hands.SHIPPED_HANDS`), a hand URDF's path, or
            a :class:`~pingrasp.scene.hands.Hand`.
        object_pose: the object frame in the hand's root frame, ``wMo`` (default: the hand's
            default object placement, backed off along the hand's approach axis until the open
            hand clears the object by :data:`PLACEMENT_CLEARANCE`).
        palm_pose: the hand's root frame in the object frame, ``oMw`` (the inverse of
            ``object_pose``: give one or the other), so that a planner can move the hand.
        free_object: put the object on a free-flyer joint (its configuration is then the last 7
            entries of q, and starts at the object's pose).
        convex: use a mesh through its convex hull instead of as it is.
        scale: multiply a mesh's coordinates by this (e.g. 0.001 for a mesh in millimetres), on top
            of a URDF's own mesh ``scale`` [-].
        inertia: ``"file"`` (the URDF's ``<inertial>``, checked: a placeholder is refused) or
            ``"geometry"`` (computed from the collision geometry by coal's exact moments, at the
            file's mass or ``mass``/``density``). A bare mesh always takes its geometry's.
        mass: the object's mass [kg]: with ``"file"`` the file's inertia is scaled to it.
        density: the object's density, its mass then the geometry's volume times it [kg/m^3]
            (with ``inertia="geometry"`` or a bare mesh; default for a mesh: :data:`MESH_DENSITY`).
        hand_description: a description for a hand URDF (see :mod:`pingrasp.scene.hands`).

    Raises:
        ModelError: unknown object or hand, unreadable or malformed file, impossible object.
        InvalidInputError: an unknown ``inertia``, both ``mass`` and ``density``, or ``density``
            with a URDF's own inertia.
    """
    free_object = check_bool(free_object, "free_object")
    convex = check_bool(convex, "convex")
    scale = check_positive(scale, "scale")
    source = check_choice(inertia, "inertia", INERTIA_SOURCES)
    mass = None if mass is None else check_positive(mass, "mass", "[kg]")
    density = None if density is None else check_positive(density, "density", "[kg/m^3]")
    if mass is not None and density is not None:
        raise InvalidInputError("give mass= or density= (mass is volume times density), not both")
    hand = load_hand(hand if isinstance(hand, Hand | str) else Path(hand), hand_description)
    path, name = _object_files(obj)
    if object_pose is not None and palm_pose is not None:
        raise InvalidInputError("give object_pose or palm_pose (its inverse), not both")
    pieces: list[tuple[coal.CollisionGeometry, pin.SE3]] = []
    if path.suffix.lower() == ".urdf":
        if density is not None and source == "file":
            raise InvalidInputError(
                "density= sets the mass from the geometry's volume: give inertia='geometry' with it"
            )
        package_dirs = [str(path.parent), str(models_dir()), str(path.parent.parent)]
        body, body_collision, body_visual = load_urdf(
            path, free_object, package_dirs, geometry_inertia=source == "geometry"
        )
        primitives = [
            g.name
            for g in body_collision.geometryObjects
            if not isinstance(g.geometry, coal.BVHModelBase)
        ]
        if scale != 1.0 and primitives:
            raise ModelError(
                f"{path}: scale={scale:g} multiplies mesh coordinates, but {', '.join(primitives)} "
                "is a primitive (box, sphere, cylinder) whose size the URDF gives: change the "
                "size there, or leave scale at 1"
            )
        if scale != 1.0:
            for gmodel in (body_collision, body_visual):
                for g in gmodel.geometryObjects:
                    if isinstance(g.geometry, coal.BVHModelBase):
                        g.meshScale = scale * np.asarray(g.meshScale, dtype=float)
                        g.geometry = _load_mesh(Path(g.meshPath), g.meshScale)
        links = [f.name for f in body.frames if f.type == pin.FrameType.BODY]
        moving = body.nv - (6 if free_object else 0)
        if not links or moving:
            raise ModelError(
                f"{path}: an object URDF must be one rigid body (one link, or links joined by "
                f"fixed joints, as a convex decomposition's pieces), found links {links} with "
                f"{moving} moving joint coordinates"
            )
        frame = body.frames[body.getFrameId(links[0])]  # the root link: the object frame
        body_collision, pieces = _joined(body, body_collision, frame, path)
        file_inertia = frame.placement.actInv(body.inertias[frame.parentJoint])
        if source == "geometry":
            found = _geometry_inertia(
                pieces, name, mass=mass, density=density, file_mass=float(file_inertia.mass)
            )
            body.inertias[frame.parentJoint] = frame.placement.act(found)
        elif mass is not None:
            if not file_inertia.mass > 0.0:
                raise ModelError(
                    f"{path}: the file gives the object mass {file_inertia.mass:g} kg, so mass= has "
                    "no inertia to scale; recompute it with inertia='geometry'"
                )
            body.inertias[frame.parentJoint] = frame.placement.act(with_mass(file_inertia, mass))
        if len(pieces) == 1:
            pieces = []
    else:
        source = "geometry"
        body, body_collision, body_visual = _mesh_object(path, free_object, scale, mass, density)
    links = [f.name for f in body.frames if f.type == pin.FrameType.BODY]
    clashes = {f.name for f in body.frames} & {f.name for f in hand.model.frames} - {"universe"}
    if clashes:
        raise ModelError(
            f"{path}: frame names {sorted(clashes)} clash with the hand's; rename them"
        )
    frame = body.frames[body.getFrameId(links[0])]
    inertia_of = frame.placement.actInv(body.inertias[frame.parentJoint])
    if palm_pose is not None:
        pose = check_se3(palm_pose, "palm_pose").inverse()
    elif object_pose is not None:
        pose = check_se3(object_pose, "object_pose")
    else:
        gobj = body_collision.geometryObjects[0]
        shape = gobj.geometry
        if convex and isinstance(shape, coal.BVHModelBase):
            shape = _convex_hull(shape, name)
        pose = _default_placement(hand, str(obj), shape, frame.placement.actInv(gobj.placement))
    placement = pin.SE3.Identity() if free_object else pose
    model, collision = pin.appendModel(
        hand.model, body, hand.collision_model.copy(), body_collision, 0, placement
    )
    _, visual = pin.appendModel(
        hand.model, body, hand.visual_model.copy(), body_visual, 0, placement
    )
    return Scene(
        hand,
        model,
        collision,
        visual,
        name,
        links[0],
        free_object,
        pose,
        inertia_of,
        convex,
        object_pieces=pieces,
        inertia_source=source,
    )
