"""A three-finger hand and an object in Pinocchio, with contact frames from coal (MLS §5.4).

The world frame is the hand's palm frame (the hand is fixed there; see ``urdf/README.md``). The
object is appended to the hand's model, fixed at a placement or on a free-flyer joint, and its frame
is named ``"object"`` for the shipped models. Contacts come from coal distance queries between each
fingertip sphere and the object's collision geometry: the witness point on the object is the contact
point, and coal's normal (from the fingertip to the object) is the inward surface normal, the z axis
of the contact frame; contact frames are expressed in the object frame, ready for
:func:`~pingrasp.grasp_map`. Meshes are used through their convex hull (exact for convex objects).
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from ._validation import (
    as_array,
    check_bool,
    check_friction,
    check_int,
    check_nonnegative,
    check_positive,
    check_se3,
)
from .contact import Contact, ContactModel, basis_rows
from .errors import (
    FrameNotFoundError,
    InvalidInputError,
    InvalidTypeError,
    ModelError,
    PenetrationError,
)

#: Objects shipped in ``urdf/objects`` (the bottle is a mesh, ``urdf/meshes/bottle.stl``).
SHIPPED_OBJECTS = ("box", "cylinder", "sphere", "bottle")

#: The fingers of the hand, and their flexion joints (proximal, distal), closed together.
FINGERS = ("f1", "f2", "thumb")

#: Where an object sits in the palm frame unless told otherwise [m]: 11 cm above the palm, between
#: the fingers (the bottle 2 cm along x, so that the fingers meet its body, not its shoulder).
DEFAULT_OBJECT_POSE = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.11]))
DEFAULT_OBJECT_POSES = {"bottle": pin.SE3(np.eye(3), np.array([0.02, 0.0, 0.11]))}

#: How fast (proximal, distal) flex while closing, relative to each other: the distal phalanx curls
#: faster, so that the fingertips, not the inner sides of the fingers, meet the object.
CLOSING_RATES = (0.3, 1.0)

#: Default contact tolerance: a fingertip within this distance of the surface touches it [m].
CONTACT_TOL = 1e-3

#: Density used for the inertia of a bare mesh object [kg/m^3].
MESH_DENSITY = 1000.0


def models_dir() -> Path:
    """The folder of the shipped models (``urdf/`` of the repository, installed as pingrasp/models)."""
    try:
        installed = Path(str(resources.files("pingrasp.models")))
        if (installed / "three_finger_hand.urdf").is_file():
            return installed
    except ModuleNotFoundError:
        pass
    checkout = Path(__file__).resolve().parents[1] / "urdf"
    if (checkout / "three_finger_hand.urdf").is_file():
        return checkout
    raise ModelError(  # pragma: no cover - a broken install
        "the shipped models were not found; reinstall pingrasp (pip install .)"
    )


@contextlib.contextmanager
def _captured_stderr() -> Iterator[io.StringIO]:
    """Capture what C++ libraries (urdfdom, coal) write to file descriptor 2, for an error message.

    urdfdom prints its parse errors on stderr and pinocchio then builds what it could: the messages
    belong in pingrasp's error, not on the user's terminal as loose lines.
    """
    captured = io.StringIO()
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield captured
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            captured.write(sink.read().decode("utf-8", "replace"))


def _first_error(text: str) -> str:
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    errors = [line.removeprefix("Error:").strip() for line in lines if line.startswith("Error")]
    return (errors or lines or [""])[0]


def _load_urdf(path: Path, free: bool, package_dirs: list[str]):
    with _captured_stderr() as messages:
        model, collision, visual = _build_urdf(path, free, package_dirs)
    if "Error" in messages.getvalue():
        raise ModelError(f"could not parse the URDF {path}: {_first_error(messages.getvalue())}")
    return model, collision, visual


def _build_urdf(path: Path, free: bool, package_dirs: list[str]):
    try:
        if free:
            model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
        else:
            model = pin.buildModelFromUrdf(str(path))
        collision = pin.buildGeomFromUrdf(
            model, str(path), pin.COLLISION, package_dirs=package_dirs
        )
        visual = pin.buildGeomFromUrdf(model, str(path), pin.VISUAL, package_dirs=package_dirs)
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"could not load the URDF {path}: {exc}") from exc
    return model, collision, visual


def _mesh_object(path: Path, free: bool):
    """A one-body model for a bare mesh file, inertia from its volume at MESH_DENSITY."""
    try:
        with _captured_stderr():
            mesh = coal.MeshLoader().load(str(path))
    except Exception as exc:  # coal raises plain RuntimeError/ValueError subclasses
        raise ModelError(f"could not load the mesh {path}: {exc}") from exc
    volume = float(mesh.computeVolume())
    if not np.isfinite(volume) or volume <= 0:
        raise ModelError(f"the mesh {path} encloses no volume (is it closed and outward-facing?)")
    mass = MESH_DENSITY * volume
    com = np.array(mesh.computeCOM())
    inertia = MESH_DENSITY * np.array(mesh.computeMomentofInertiaRelatedToCOM())
    model = pin.Model()
    model.name = path.stem
    joint = 0
    if free:
        joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
    model.appendBodyToJoint(joint, pin.Inertia(mass, com, inertia), pin.SE3.Identity())
    parent = model.addJointFrame(joint, 0) if free else 0
    frame = model.addBodyFrame("object", joint, pin.SE3.Identity(), parent)
    geometries = []
    for _ in ("collision", "visual"):
        gmodel = pin.GeometryModel()
        gobj = pin.GeometryObject("object_0", joint, frame, pin.SE3.Identity(), mesh, str(path))
        gmodel.addGeometryObject(gobj)
        geometries.append(gmodel)
    return model, geometries[0], geometries[1]


def _shape_sizes(shape: coal.CollisionGeometry) -> dict[str, np.ndarray]:
    """The size parameters of a coal primitive [m] (empty for meshes and convex hulls)."""
    if isinstance(shape, coal.Box):
        return {"box half sides": np.asarray(shape.halfSide)}
    if isinstance(shape, coal.Sphere):
        return {"sphere radius": np.array([shape.radius])}
    if isinstance(shape, coal.Ellipsoid):
        return {"ellipsoid radii": np.asarray(shape.radii)}
    if isinstance(shape, coal.Cylinder | coal.Cone):
        return {"radius": np.array([shape.radius]), "half length": np.array([shape.halfLength])}
    if isinstance(shape, coal.Capsule):
        return {"radius": np.array([shape.radius]), "half length": np.array([shape.halfLength]) + 1}
    return {}


def check_object(name: str, inertia: pin.Inertia, shape: coal.CollisionGeometry) -> None:
    """Refuse a physically impossible object: non-positive mass, size or volume, or an inertia that
    is not that of a rigid body (positive definite, principal moments obeying the triangle
    inequality :math:`I_1 + I_2 \\ge I_3`).

    Raises:
        ModelError: what is wrong, with the value and how to fix it.
    """
    mass = float(inertia.mass)
    if not np.isfinite(mass) or mass <= 0.0:
        missing = " (a URDF link without <inertial> has mass 0)" if mass == 0.0 else ""
        raise ModelError(
            f"the object {name!r} has mass {mass:g} kg{missing}; give it a positive mass and inertia"
        )
    for what, sizes in _shape_sizes(shape).items():
        if not np.all(np.isfinite(sizes)) or np.any(sizes <= 0.0):
            raise ModelError(
                f"the object {name!r} has a {what} of {np.round(sizes, 6).tolist()} m; sizes must be > 0"
            )
    volume = float(shape.computeVolume()) if hasattr(shape, "computeVolume") else np.nan
    if np.isfinite(volume) and volume <= 0.0:
        raise ModelError(f"the object {name!r} encloses no volume ({volume:.3g} m^3)")
    moments = np.linalg.eigvalsh(0.5 * (inertia.inertia + inertia.inertia.T))
    largest = float(moments.max())
    triangle = moments[0] + moments[1] >= moments[2] - 1e-9 * largest
    if not np.all(np.isfinite(moments)) or moments.min() <= 0.0 or not triangle:
        raise ModelError(
            f"the object {name!r} has principal moments of inertia {moments.tolist()} kg m^2; a rigid "
            "body's are > 0 and each at most the sum of the other two"
        )


def _object_files(obj: str | Path) -> tuple[Path, str]:
    if not isinstance(obj, str | os.PathLike):
        raise InvalidTypeError(
            "obj", f"a shipped object's name ({', '.join(SHIPPED_OBJECTS)}) or a path", obj
        )
    if isinstance(obj, str) and obj in SHIPPED_OBJECTS:
        return models_dir() / "objects" / f"{obj}.urdf", obj
    path = Path(obj)
    if not path.is_file():
        raise ModelError(
            f"unknown object {str(obj)!r}: not a shipped object ({', '.join(SHIPPED_OBJECTS)}) "
            "and no such file"
        )
    if path.suffix.lower() not in (".urdf", ".stl", ".obj", ".dae", ".ply"):
        raise ModelError(f"{path}: expected a .urdf file or a mesh (.stl, .obj, .dae, .ply)")
    return path, path.stem


@dataclass(frozen=True, eq=False)
class SceneContacts:
    """Contacts of the fingertips with the object at one configuration.

    Attributes:
        contacts: one :class:`~pingrasp.Contact` per touching fingertip, frames in the object frame.
        fingers: the touching fingers, in the order of ``contacts``.
        distances: signed fingertip-object distance per finger [m] (negative: penetration).
        separated: fingers farther from the object than the tolerance.
        penetrating: fingers deeper in the object than the tolerance (reported, no contact made).
        link_collisions: fingers whose other links touch or penetrate the object.
    """

    contacts: list[Contact]
    fingers: tuple[str, ...]
    distances: dict[str, float]
    separated: tuple[str, ...]
    penetrating: tuple[str, ...]
    link_collisions: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class HandGrasp:
    """The result of :meth:`Scene.close_hand`.

    Attributes:
        q: the configuration reached [rad, m].
        contacts: contacts of the fingertips that touch the object (object frame).
        fingers: those fingers, in the order of ``contacts``.
        missed: fingers that closed to their joint limits without touching the object.
        blocked: fingers stopped by a link other than the fingertip touching the object.
        scene_contacts: the full :class:`SceneContacts` at ``q``.
    """

    q: np.ndarray
    contacts: list[Contact]
    fingers: tuple[str, ...]
    missed: tuple[str, ...]
    blocked: tuple[str, ...]
    scene_contacts: SceneContacts = field(repr=False)


class Scene:
    """The hand and an object, loaded into Pinocchio and coal. Build it with :func:`load_scene`.

    Attributes:
        model: the Pinocchio model (hand joints first, then the object's free-flyer if any).
        collision_model: coal collision geometry of hand and object.
        visual_model: visual geometry of hand and object.
        object_name: the object's name.
        object_frame: name of the object's frame.
        object_shape: the object's coal collision shape, in the object frame (convex hull for meshes).
        object_inertia: the object's ``pin.Inertia`` in the object frame [kg, m, kg m^2].
        free_object: whether the object is on a free-flyer joint.
    """

    def __init__(
        self,
        model,
        collision_model,
        visual_model,
        object_name,
        object_frame,
        free_object,
        object_pose,
        object_inertia,
    ):
        self.model = model
        self.object_inertia = object_inertia
        self.collision_model = collision_model
        self.visual_model = visual_model
        self.object_name = object_name
        self.object_frame = object_frame
        self.free_object = free_object
        self._object_pose = object_pose
        self.data = model.createData()
        self.collision_data = pin.GeometryData(collision_model)
        self._object_frame_id = self.frame_id(object_frame)
        object_geoms = [
            i for i, g in enumerate(collision_model.geometryObjects)
            if g.parentFrame == self._object_frame_id or g.name.startswith(object_frame + "_")
        ]  # fmt: skip
        if len(object_geoms) != 1:
            raise ModelError(
                f"the object must have exactly one collision geometry, found {len(object_geoms)}"
            )
        self._object_geom = object_geoms[0]
        gobj = collision_model.geometryObjects[self._object_geom]
        if isinstance(gobj.geometry, coal.BVHModelBase):
            try:
                with _captured_stderr():
                    gobj.geometry.buildConvexRepresentation(False)
            except RuntimeError as exc:  # e.g. "Too many neighbors" (a vertex with > 255)
                raise ModelError(
                    f"coal cannot use the mesh of {object_name!r}: {exc}; simplify or remesh it "
                    "(a vertex may have at most 255 neighbours)"
                ) from exc
            gobj.geometry = gobj.geometry.convex
        self.object_shape = gobj.geometry
        self._object_geom_placement = gobj.placement
        check_object(object_name, object_inertia, self.object_shape)
        # Collision pairs: every finger geometry against the object, the fingertip first.
        names = [g.name for g in collision_model.geometryObjects]
        links = ("tip", "distal", "proximal", "knuckle")
        wanted = {
            f: [
                pin.CollisionPair(names.index(f"{f}_{link}_0"), self._object_geom) for link in links
            ]
            for f in FINGERS
        }
        for pairs in wanted.values():
            for pair in pairs:
                collision_model.addCollisionPair(pair)
        # Pairs are stored in Pinocchio's own order: look each one up once they are all in.
        self._pair_list = wanted
        self._pairs = {
            f: [collision_model.findCollisionPair(pair) for pair in pairs]
            for f, pairs in wanted.items()
        }
        self.collision_data = pin.GeometryData(
            collision_model
        )  # coal 3 always fills nearest points
        self._flexion = {
            f: [
                model.joints[model.getJointId(f"{f}_{j}_joint")].idx_q
                for j in ("proximal", "distal")
            ]
            for f in FINGERS
        }
        self._tip_frames = {f: self.frame_id(f"{f}_tip") for f in FINGERS}
        self._tip_joints = {f: model.frames[self._tip_frames[f]].parentJoint for f in FINGERS}
        self._check_clear_of_palm()

    def _check_clear_of_palm(self) -> None:
        """Refuse an object placed through the palm (coal's signed distance at the open hand)."""
        names = [g.name for g in self.collision_model.geometryObjects]
        pair = pin.CollisionPair(names.index("palm_0"), self._object_geom)
        self.collision_model.addCollisionPair(pair)
        self.collision_data = pin.GeometryData(self.collision_model)
        index = self.collision_model.findCollisionPair(pair)
        self._pairs = {
            f: [self.collision_model.findCollisionPair(p) for p in self._pair_list[f]]
            for f in FINGERS
        }
        self.update(self.neutral())
        distance = float(self._distance(index).min_distance)
        if distance < 0.0:
            raise ModelError(
                f"the object {self.object_name!r} penetrates the palm by {-distance * 1e3:.3g} mm at "
                f"its pose {np.round(self._object_pose.translation, 4).tolist()} m; place it above "
                "the palm (object_pose, in the palm frame: z up, the palm's surface at z = 0)"
            )

    # --- names and configurations ------------------------------------------------------------

    def frame_id(self, name: str) -> int:
        """The index of a frame, by name.

        Raises:
            FrameNotFoundError: no frame has that name; the error lists the valid ones.
        """
        if not isinstance(name, str) or not self.model.existFrame(name):
            raise FrameNotFoundError(name, [f.name for f in self.model.frames])
        return self.model.getFrameId(name)

    def neutral(self) -> np.ndarray:
        """The open hand (every joint at 0) with the object at its initial placement."""
        q = pin.neutral(self.model)
        if self.free_object:
            q[-7:] = pin.SE3ToXYZQUAT(self._object_pose)
        return q

    def _check_q(self, q: np.ndarray) -> np.ndarray:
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
                f"[{low[index]:.4g}, {high[index]:.4g}] rad"
            )
        return q

    def update(self, q: np.ndarray) -> None:
        """Kinematics, frames and geometry placements at q."""
        q = self._check_q(q)
        pin.framesForwardKinematics(self.model, self.data, q)
        pin.updateGeometryPlacements(
            self.model, self.data, self.collision_model, self.collision_data
        )

    def gravity_wrench(self, q: np.ndarray, gravity: float = 9.81) -> np.ndarray:
        """The weight of the object as a wrench in the object frame (torque about its origin).

        .. math::

            F = \\begin{bmatrix} f \\\\ c \\times f \\end{bmatrix}, \\quad
            f = R_{wo}^T (0, 0, -m g), \\quad c: \\text{centre of mass in o}

        Args:
            q: configuration (it sets the object's orientation).
            gravity: acceleration of gravity, along the palm frame's -z [m/s^2].

        Returns:
            Shape (6,) [N, N m].
        """
        gravity = check_nonnegative(gravity, "gravity", "[m/s^2]")
        rotation = self.object_placement(q).rotation
        force = rotation.T @ np.array([0.0, 0.0, -self.object_inertia.mass * gravity])
        return np.concatenate([force, np.cross(self.object_inertia.lever, force)])

    def object_placement(self, q: np.ndarray) -> pin.SE3:
        """``wMo``: the object frame in the world (palm) frame at q."""
        self.update(q)
        return pin.SE3(self.data.oMf[self._object_frame_id])

    # --- contacts ------------------------------------------------------------------------------

    def _distance(self, pair: int) -> coal.DistanceResult:
        return pin.computeDistance(self.collision_model, self.collision_data, pair)

    def _finger_distances(self, finger: str) -> tuple[float, float]:
        """(signed fingertip distance, smallest distance of the finger's other links) [m]."""
        pairs = self._pairs[finger]
        tip = self._distance(pairs[0]).min_distance
        links = min(self._distance(p).min_distance for p in pairs[1:])
        return float(tip), float(links)

    def contacts(
        self,
        q: np.ndarray,
        *,
        model: ContactModel | str = ContactModel.POINT_FRICTION,
        mu: float = 0.5,
        torsion_mu: float = 0.0,
        tol: float = CONTACT_TOL,
        on_penetration: str = "raise",
    ) -> SceneContacts:
        """The fingertip contacts at q, from coal distance queries.

        A fingertip whose signed distance d to the object has :math:`|d| \\le` ``tol`` makes a
        contact at the witness point on the object's surface, with z along coal's normal (the
        inward normal).

        Args:
            q: configuration [rad, m].
            model: contact model of every contact.
            mu: Coulomb friction coefficient [-].
            torsion_mu: torsional friction coefficient [m].
            tol: contact tolerance [m].
            on_penetration: ``"raise"`` (a :class:`~pingrasp.errors.PenetrationError`) or
                ``"report"`` (listed in ``penetrating``) for a fingertip deeper than ``tol``.
        """
        model = ContactModel.parse(model)
        check_friction(mu, "mu")
        tol = check_positive(tol, "tol", "[m]")
        if on_penetration not in ("raise", "report"):
            raise InvalidInputError(
                f"on_penetration must be 'raise' or 'report', got {on_penetration!r}"
            )
        self.update(q)
        wMo = pin.SE3(self.data.oMf[self._object_frame_id])
        contacts, fingers, separated, penetrating, colliding = [], [], [], [], []
        distances = {}
        for finger in FINGERS:
            tip, links = self._finger_distances(finger)
            distances[finger] = tip
            if links <= tol:
                colliding.append(finger)
            if tip > tol:
                separated.append(finger)
                continue
            if tip < -tol:
                if on_penetration == "raise":
                    raise PenetrationError(finger, -tip, tol)
                penetrating.append(finger)
                continue
            result = self._distance(self._pairs[finger][0])
            point = wMo.actInv(np.array(result.getNearestPoint2()))
            normal = wMo.rotation.T @ np.array(result.normal)
            contacts.append(
                Contact.from_point_normal(
                    point, normal / np.linalg.norm(normal), model, mu, torsion_mu
                )
            )
            fingers.append(finger)
        return SceneContacts(
            contacts,
            tuple(fingers),
            distances,
            tuple(separated),
            tuple(penetrating),
            tuple(colliding),
        )

    # --- closing the hand ----------------------------------------------------------------------

    def close_hand(
        self,
        q_open: np.ndarray | None = None,
        *,
        fingers: Sequence[str] = FINGERS,
        model: ContactModel | str = ContactModel.POINT_FRICTION,
        mu: float = 0.5,
        torsion_mu: float = 0.0,
        tol: float = CONTACT_TOL,
        steps: int = 64,
        closing_rates: Sequence[float] = CLOSING_RATES,
    ) -> HandGrasp:
        """Close each finger from ``q_open`` until its fingertip touches the object.

        Each finger's proximal and distal joints move together, linearly from their open values,
        :math:`q(s) = q_{open} + s\\,\\sigma r`, :math:`s \\in [0, 1]`, with the rates r =
        ``closing_rates`` (proximal, distal) and :math:`\\sigma` the largest step that keeps both
        joints within their upper limits.
        The first sample where the finger reaches the object is found on a grid of ``steps``; then
        bisection on the fingertip's signed coal distance puts the tip within ``tol / 2`` of the
        surface (outside it). A finger whose other links reach the object first is ``blocked`` (and
        left open before the touch); one that reaches its limits untouched has ``missed``. The
        fingers close one after the other; they do not collide with one another here.
        """
        q = self.neutral() if q_open is None else self._check_q(q_open).copy()
        tol = check_positive(tol, "tol", "[m]")
        if isinstance(fingers, str):
            raise InvalidTypeError(
                "fingers", f"a sequence of finger names from {list(FINGERS)}", fingers
            )
        unknown = [f for f in fingers if f not in FINGERS]
        if unknown:
            raise InvalidInputError(
                f"unknown fingers {unknown}; the hand's fingers are {list(FINGERS)}"
            )
        steps = check_int(steps, "steps", 2, 100_000)
        rates = as_array(closing_rates, (2,), "closing_rates")
        if (rates < 0).any() or not rates.any():
            raise InvalidInputError(
                f"closing_rates must be >= 0 and not both 0, got {rates.tolist()}"
            )
        missed, blocked = [], []
        for finger in fingers:
            idx = self._flexion[finger]
            start = q[idx].copy()
            upper = self.model.upperPositionLimit[idx]
            # The path reaches the first upper limit at s = 1; every joint stays within its limits.
            span = float(np.min((upper - start)[rates > 0] / rates[rates > 0]))

            def at(s: float, idx=idx, start=start, span=span, finger=finger) -> tuple[float, float]:
                q[idx] = start + s * span * rates
                self.update(q)
                return self._finger_distances(finger)

            tip, links = at(0.0)
            if tip <= tol or links <= 0.0:
                raise InvalidInputError(
                    f"finger {finger} already touches the object in q_open (distance {min(tip, links):.3g} m); "
                    "open the hand further or move the object"
                )
            previous, hit = 0.0, None
            for s in np.linspace(0.0, 1.0, steps + 1)[1:]:
                tip, links = at(s)
                if links <= 0.0 and tip > tol / 2:
                    hit = "link"
                    break
                if tip <= tol / 2:
                    hit = "tip"
                    break
                previous = s
            if hit is None:
                missed.append(finger)
                continue
            if hit == "link":
                blocked.append(finger)
                at(previous)
                continue
            low, high = previous, s  # tip > tol/2 at low, <= tol/2 at high
            for _ in range(60):
                mid = 0.5 * (low + high)
                tip, _links = at(mid)
                if 0.0 <= tip <= tol / 2:
                    break
                if tip > tol / 2:
                    low = mid
                else:
                    high = mid
            else:  # pragma: no cover - 60 halvings of [0, 1] always end within tol
                at(low)
        scene_contacts = self.contacts(q, model=model, mu=mu, torsion_mu=torsion_mu, tol=tol)
        return HandGrasp(
            q.copy(),
            scene_contacts.contacts,
            scene_contacts.fingers,
            tuple(missed),
            tuple(blocked),
            scene_contacts,
        )

    # --- the hand Jacobian ---------------------------------------------------------------------

    def hand_jacobian(self, q: np.ndarray, contacts: SceneContacts | HandGrasp) -> np.ndarray:
        """The hand Jacobian :math:`J_h` (MLS eq. 5.14): contact-frame velocities of the fingertips.

        .. math::

            J_h = \\begin{bmatrix} B_{c_1}^T \\mathrm{Ad}^{-1}_{g_{w c_1}} J^s_{f_1} \\\\ \\vdots
            \\end{bmatrix}, \\qquad J^s_{f_i}: \\text{Pinocchio's frame Jacobian in WORLD},

        so that :math:`J_h \\dot q` stacks, for each contact, the components (selected by its wrench
        basis) of the twist of the finger-fixed frame that coincides with the contact frame, in
        contact coordinates. The grasp constraint of a rigid grasp is :math:`J_h \\dot q = G^T V_o`.

        Returns:
            Array of shape (sum of m_i, nv); the columns of the object's free-flyer, if any, are zero.
        """
        if isinstance(contacts, HandGrasp):
            contacts = contacts.scene_contacts
        if not isinstance(contacts, SceneContacts):
            raise InvalidTypeError(
                "contacts",
                "the SceneContacts or HandGrasp of this scene (it says which finger each contact "
                "belongs to; a list of Contact does not)",
                contacts,
            )
        q = self._check_q(q)
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        wMo = pin.SE3(self.data.oMf[self._object_frame_id])
        rows = []
        for finger, contact in zip(contacts.fingers, contacts.contacts, strict=True):
            J = pin.getFrameJacobian(self.model, self.data, self._tip_frames[finger], pin.WORLD)
            wMc = wMo * contact.oMc
            J_c = wMc.toActionMatrixInverse() @ J
            if self.free_object:
                J_c[:, -6:] = 0.0
            rows.append(J_c[list(basis_rows(contact.model))])
        if not rows:
            return np.zeros((0, self.model.nv))
        return np.vstack(rows)


def load_scene(
    obj: str | Path,
    *,
    object_pose: pin.SE3 | None = None,
    free_object: bool = False,
) -> Scene:
    """Load the three-finger hand and an object into Pinocchio and coal.

    Args:
        obj: a shipped object's name (``"box"``, ``"cylinder"``, ``"sphere"``, ``"bottle"``), or the
            path to a URDF with a single collision geometry, or to a mesh (.stl, .obj, .dae, .ply).
        object_pose: the object frame in the palm frame (default :data:`DEFAULT_OBJECT_POSE`, or
            :data:`DEFAULT_OBJECT_POSES` for a shipped object listed there).
        free_object: put the object on a free-flyer joint (its configuration is then the last 7
            entries of q, and starts at ``object_pose``).

    Raises:
        ModelError: unknown object, unreadable or malformed file.
    """
    free_object = check_bool(free_object, "free_object")
    if object_pose is None:
        pose = DEFAULT_OBJECT_POSES.get(str(obj), DEFAULT_OBJECT_POSE)
    else:
        pose = check_se3(object_pose, "object_pose")
    root = models_dir()
    hand, hand_collision, hand_visual = _load_urdf(
        root / "three_finger_hand.urdf", False, [str(root)]
    )
    path, name = _object_files(obj)
    if path.suffix.lower() == ".urdf":
        package_dirs = [str(root), str(path.parent), str(path.parent.parent)]
        body, body_collision, body_visual = _load_urdf(path, free_object, package_dirs)
    else:
        body, body_collision, body_visual = _mesh_object(path, free_object)
    links = [f.name for f in body.frames if f.type == pin.FrameType.BODY]
    if len(links) != 1:
        raise ModelError(f"{path}: an object URDF must have exactly one link, found {links}")
    clashes = {f.name for f in body.frames} & {f.name for f in hand.frames} - {"universe"}
    if clashes:
        raise ModelError(
            f"{path}: frame names {sorted(clashes)} clash with the hand's; rename them"
        )
    frame = body.frames[body.getFrameId(links[0])]
    inertia = frame.placement.actInv(body.inertias[frame.parentJoint])
    placement = pin.SE3.Identity() if free_object else pose
    model, collision = pin.appendModel(hand, body, hand_collision, body_collision, 0, placement)
    _, visual = pin.appendModel(hand, body, hand_visual, body_visual, 0, placement)
    return Scene(model, collision, visual, name, links[0], free_object, pose, inertia)
