"""A hand and an object in Pinocchio and coal (MLS §5.4): the :class:`Scene` and :func:`load_scene`.

The world frame w is the hand's root frame (the hand is fixed there). The object is appended to the
hand's model, fixed at a placement ``wMo`` or on a free-flyer joint, and its frame is ``"object"`` for
the shipped models. The scene's rooms:

- **objects** (:mod:`pingrasp.scene._objects`): shipped objects, meshes as they are (a coal BVH;
  ``convex=True`` for coal's true convex hull, said in ``Scene.object_geometry``), their inertia,
  and the refusal of impossible ones (:func:`~pingrasp.scene._objects.check_object`; an open mesh
  gets a warning and its hull's mass, a mesh above 2 m or below 5 mm a warning that names
  ``scale``);
- **the state** (:mod:`pingrasp.scene.state`): compute once, then read. :meth:`Scene.at` returns a
  frozen :class:`~pingrasp.scene.state.SceneState`, one forward-kinematics pass and one distance
  pass at q, read by every query (contacts from coal's witness points, hand Jacobian, gravity
  wrench, dynamics). The :class:`Scene` itself is not changed by queries;
- **closing** (:mod:`pingrasp.scene.closing`): closing the hand, the pregrasp and squeeze, and
  clearing the open hand off the object, as the methods :meth:`Scene.close_hand`,
  :meth:`Scene.grasp_stages` and :meth:`Scene.backed_off`.
"""

from __future__ import annotations

import dataclasses
import os
import warnings
from collections.abc import Sequence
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
    check_positive,
    check_se3,
)
from ..core.contact import ContactModel
from ..errors import (
    FrameNotFoundError,
    InvalidInputError,
    InvalidTypeError,
    ModelError,
)
from ..tolerances import ROTATION_TOL, ROUNDING
from . import closing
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
from .closing import _default_placement
from .hands import Hand, load_hand, models_dir
from .state import CONTACT_TOL, HandGrasp, SceneContacts, SceneState, _Link

if TYPE_CHECKING:
    from ..analysis.conventions import ObjectExtent

__all__ = [
    "INERTIA_SOURCES",
    "SHIPPED_OBJECTS",
    "Scene",
    "check_object",
    "load_scene",
    "models_dir",
]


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
            if abs(norm - 1.0) > ROTATION_TOL:
                raise InvalidInputError(
                    f"q[-4:], the object's orientation quaternion (x, y, z, w), has norm {norm:.6g}, "
                    "not 1; normalise it (pin.Quaternion(...).normalized())"
                )
        hand = slice(0, self.model.nq - (7 if self.free_object else 0))
        low, high = self.model.lowerPositionLimit[hand], self.model.upperPositionLimit[hand]
        outside = (q[hand] < low - ROUNDING) | (q[hand] > high + ROUNDING)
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

    def _state(self, q: np.ndarray, *, finger_pairs: bool = True) -> SceneState:
        """The state at checked q; ``finger_pairs=False`` leaves the finger-finger distances
        uncomputed (for :func:`close_hand`'s own contacts, which read only the object's)."""
        data = self.model.createData()
        geometry_data = pin.GeometryData(self.collision_model)
        pin.framesForwardKinematics(self.model, data, q)
        pin.updateGeometryPlacements(self.model, data, self.collision_model, geometry_data)
        if finger_pairs:
            pin.computeDistances(self.collision_model, geometry_data)
        else:
            for index in (*self._object_pair.values(), *self._palm_pairs):
                pin.computeDistance(self.collision_model, geometry_data, index)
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
        contact_model: ContactModel | str = ContactModel.POINT_FRICTION,
        mu: float = 0.5,
        torsion_mu: float = 0.0,
        tol: float = CONTACT_TOL,
        on_penetration: str = "raise",
    ) -> SceneContacts:
        """The contacts at q: ``self.at(q).contacts(...)`` (:meth:`SceneState.contacts`)."""
        return self.at(q).contacts(
            contact_model=contact_model,
            mu=mu,
            torsion_mu=torsion_mu,
            tol=tol,
            on_penetration=on_penetration,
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

    # Closing the hand, the configurations around a grasp, clearing the open hand: the functions
    # of pingrasp.scene.closing, as methods.
    close_hand = closing.close_hand
    grasp_stages = closing.grasp_stages
    backed_off = closing.backed_off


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
