"""MuJoCo as the second engine of :func:`~pingrasp.dynamics.hold.simulate_hold` (``pingrasp[mujoco]``).

The scene's hand and object are rebuilt in MuJoCo with ``mujoco.MjSpec`` from the same Pinocchio
models (so the kinematics, inertias and collision shapes are the ones pingrasp loaded from the URDF
and meshes): one body per joint at its ``jointPlacements`` placement, a hinge or slide along the
joint's axis, the joint's inertia, and one geom per collision geometry (boxes, spheres, cylinders and
capsules as themselves; meshes by their vertices and triangles, which MuJoCo collides through their
convex hull). The hand's root is the world body (DexGraspBench's mocap palm: where the palm moves,
the object is moved the other way in the palm's frame, see ``MujocoEngine.move_palm``); the object
hangs on a free joint.

DexGraspBench's contact settings (``util/hand_util.py``, commit 1e7a5a6): elliptic cones,
``impratio`` 10, 2 no-slip iterations, condim 4 with friction (mu, torsion_mu), the hand's geoms
with ``solimp`` (0.5, 0.99, 0.0001) and ``solref`` (0.005, 1), the implicit-fast integrator,
position actuators of gain ``stiffness`` and joint ``damping``. Hand-hand contacts are left out, as
in the Pinocchio engine.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import coal
import numpy as np
import pinocchio as pin

from ..errors import InvalidInputError, ModelError
from ..scene._shapes import mesh_data
from ..scene.scene import Scene
from ._engine import Trace, hand_gains, joint_axis, object_model

if TYPE_CHECKING:
    from .hold import HoldSettings

__all__ = [
    "CONDIM",
    "IMPRATIO",
    "NOSLIP_ITERATIONS",
    "MujocoEngine",
    "import_mujoco",
    "mesh_data",
    "mujoco_spec",
]

#: DexGraspBench's contact parameters of the hand's geoms (``hand_util.py``, ``_add_hand``).
HAND_SOLIMP = (0.5, 0.99, 0.0001)
HAND_SOLREF = (0.005, 1.0)
#: DexGraspBench's solver options (``hand_util.py``, ``_set_friction``).
IMPRATIO, NOSLIP_ITERATIONS, CONDIM = 10.0, 2, 4
#: A mesh object whose volume is below this share of its convex hull's is refused: MuJoCo would
#: collide with the hull.
CONVEX_SHARE = 0.99


def import_mujoco() -> Any:
    """The ``mujoco`` module, or an error naming the extra that installs it."""
    try:
        import mujoco
    except ImportError as exc:
        raise InvalidInputError(
            'engine="mujoco" needs MuJoCo: pip install "pingrasp[mujoco]" (the mujoco-core package)'
        ) from exc
    return mujoco


def _wxyz(rotation: np.ndarray) -> list[float]:
    q = pin.Quaternion(rotation)
    return [q.w, q.x, q.y, q.z]


def _full_inertia(inertia: np.ndarray) -> list[float]:
    """MuJoCo's ``fullinertia``: (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the centre of mass [kg m^2]."""
    return [
        inertia[0, 0],
        inertia[1, 1],
        inertia[2, 2],
        inertia[0, 1],
        inertia[0, 2],
        inertia[1, 2],
    ]


def _add_geom(mujoco: Any, spec: Any, body: Any, g: pin.GeometryObject, name: str) -> Any:
    shape = g.geometry
    kw: dict[str, Any] = {
        "name": name,
        "pos": g.placement.translation.tolist(),
        "quat": _wxyz(g.placement.rotation),
    }
    types = mujoco.mjtGeom
    if isinstance(shape, coal.Box):
        return body.add_geom(type=types.mjGEOM_BOX, size=list(shape.halfSide), **kw)
    if isinstance(shape, coal.Sphere):
        return body.add_geom(type=types.mjGEOM_SPHERE, size=[shape.radius, 0, 0], **kw)
    if isinstance(shape, coal.Cylinder):
        size = [shape.radius, shape.halfLength, 0]
        return body.add_geom(type=types.mjGEOM_CYLINDER, size=size, **kw)
    if isinstance(shape, coal.Capsule):
        size = [shape.radius, shape.halfLength, 0]
        return body.add_geom(type=types.mjGEOM_CAPSULE, size=size, **kw)
    if isinstance(shape, coal.BVHModelBase | coal.ConvexBase):
        vertices, faces = mesh_data(shape)
        spec.add_mesh(
            name=f"{name}_mesh", uservert=vertices.ravel().tolist(), userface=faces.ravel().tolist()
        )
        return body.add_geom(type=types.mjGEOM_MESH, meshname=f"{name}_mesh", **kw)
    raise ModelError(
        f"geometry {g.name!r} is a {type(shape).__name__}, which the MuJoCo engine cannot build"
    )


def _check_convex_object(scene: Scene) -> None:
    """Each piece of the object is convex (a mesh within :data:`CONVEX_SHARE` of its hull)."""
    from scipy.spatial import ConvexHull

    for k, (shape, _) in enumerate(scene.object_pieces):
        if not isinstance(shape, coal.BVHModelBase):
            continue
        vertices, _ = mesh_data(shape)
        share = float(shape.computeVolume()) / float(ConvexHull(vertices).volume)
        if share < CONVEX_SHARE:
            piece = f"'s piece {k}" if len(scene.object_pieces) > 1 else ""
            raise InvalidInputError(
                f"the object {scene.object_name!r}{piece} is a non-convex mesh ({share:.1%} of its "
                "convex hull): MuJoCo collides with a mesh through its convex hull, so the two "
                "engines would simulate different objects; load it with convex=True (the hull in "
                "both), or as a URDF of convex pieces (a convex decomposition, e.g. CoACD's)"
            )


def mujoco_spec(
    scene: Scene, settings: HoldSettings | None = None, *, include_object: bool = True
) -> Any:
    """The scene (or its hand alone) as a ``mujoco.MjSpec``, with DexGraspBench's contact
    settings (see :mod:`pingrasp.dynamics._mujoco`): bodies ``j<i>_<joint name>``, joints
    ``joint<i>`` and position actuators ``act<i>`` in Pinocchio's joint order, geoms ``g<i>`` for
    the collision geometries, the object's body ``object`` on the free joint ``object_free``.
    ``spec.compile()`` gives the ``MjModel``, ``spec.to_xml()`` the MJCF.

    Raises:
        InvalidInputError: MuJoCo is not installed (the error names the extra), or the object is a
            non-convex mesh (MuJoCo would collide with its hull).
    """
    return _scene_spec(scene, settings, include_object)[0]


def _scene_spec(
    scene: Scene, settings: HoldSettings | None, include_object: bool = True
) -> tuple[Any, dict[str, Any]]:
    """:func:`mujoco_spec`, and what the engine needs to find in it (the palm's geoms, the
    object's body, the actuators in hand-joint order)."""
    from .hold import HoldSettings

    settings = HoldSettings() if settings is None else settings
    mujoco = import_mujoco()
    if include_object:
        _check_convex_object(scene)
    model, object_joint, mass = object_model(scene, settings.object_mass)
    nh_v = model.nv - 6
    kp, kd = hand_gains(model, nh_v, settings)
    spec = mujoco.MjSpec()
    spec.compiler.degree = False  # joint ranges in radians, as Pinocchio's
    option = spec.option
    option.timestep = settings.dt
    option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    option.impratio = IMPRATIO
    option.noslip_iterations = NOSLIP_ITERATIONS
    option.gravity = [0.0, 0.0, 0.0]
    # One root body (no joint: welded to the world) holds the palm, as MJCF parsers expect.
    bodies = {0: spec.worldbody.add_body(name="hand_root")}
    joints = []
    for j in range(1, model.njoints):
        if j == object_joint:
            continue
        jmodel = model.joints[j]
        placement = model.jointPlacements[j]
        body = bodies[model.parents[j]].add_body(
            name=f"j{j}_{model.names[j]}",
            pos=placement.translation.tolist(),
            quat=_wxyz(placement.rotation),
        )
        inertia = model.inertias[j]
        body.mass = max(float(inertia.mass), 1e-6)
        body.ipos = np.array(inertia.lever).tolist()
        body.fullinertia = _full_inertia(np.array(inertia.inertia) + 1e-9 * np.eye(3))
        body.explicitinertial = True
        prismatic, axis = joint_axis(jmodel)
        kind = mujoco.mjtJoint.mjJNT_SLIDE if prismatic else mujoco.mjtJoint.mjJNT_HINGE
        name = f"joint{j}"
        joint = body.add_joint(
            name=name, type=kind, axis=axis.tolist(), damping=float(kd[jmodel.idx_v])
        )
        low, high = model.lowerPositionLimit[jmodel.idx_q], model.upperPositionLimit[jmodel.idx_q]
        if np.isfinite(low) and np.isfinite(high):
            joint.range = [float(low), float(high)]
            joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator = spec.add_actuator(name=f"act{j}", target=name)
        actuator.trntype = mujoco.mjtTrn.mjTRN_JOINT
        actuator.set_to_position(kp=float(kp[jmodel.idx_v]))
        bodies[j] = body
        joints.append(j)
    palm, object_geoms = [], []
    if not include_object:
        for i, g in enumerate(scene.collision_model.geometryObjects):
            if g.parentJoint != object_joint:
                _hand_geom(_add_geom(mujoco, spec, bodies[g.parentJoint], g, f"g{i}"), settings)
        return spec, {"joints": joints}
    obj = spec.worldbody.add_body(name="object")
    obj.add_freejoint(name="object_free")
    inertia = model.inertias[object_joint]
    obj.mass = mass
    obj.ipos = np.array(inertia.lever).tolist()
    obj.fullinertia = _full_inertia(np.array(inertia.inertia))
    obj.explicitinertial = True
    geometries = list(scene.collision_model.geometryObjects)
    if len(scene.object_pieces) > 1:  # a convex decomposition: MuJoCo collides with each piece
        jMo = model.frames[scene.object_frame_id].placement
        geometries = [g for g in geometries if g.parentJoint != object_joint]
        for k, (shape, oMs) in enumerate(scene.object_pieces):
            piece = pin.GeometryObject(f"piece{k}", object_joint, 0, jMo * oMs, shape)
            geometries.append(piece)
    for i, g in enumerate(geometries):
        is_object = g.parentJoint == object_joint
        body = obj if is_object else bodies[g.parentJoint]
        geom = _add_geom(mujoco, spec, body, g, f"g{i}")
        if is_object:
            geom.friction = [settings.mu, settings.torsion_mu, 0.0001]
            geom.condim = CONDIM
            geom.contype, geom.conaffinity = 1, 1
            object_geoms.append(f"g{i}")
        else:
            _hand_geom(geom, settings)
            if g.parentJoint == 0:
                palm.append(f"g{i}")
    return spec, {"joints": joints, "palm": palm, "object": object_geoms, "mass": mass}


def _hand_geom(geom: Any, settings: HoldSettings) -> None:
    """DexGraspBench's contact settings of a hand geom; it touches the object, not the hand."""
    geom.friction = [settings.mu, settings.torsion_mu, 0.0001]
    geom.condim = CONDIM
    geom.contype, geom.conaffinity = 1, 0
    geom.solimp = [*HAND_SOLIMP, 0.5, 2.0]
    geom.solref = list(HAND_SOLREF)


class MujocoEngine:
    """The hold test in MuJoCo (see the module)."""

    def __init__(self, scene: Scene, settings: HoldSettings) -> None:
        mujoco = import_mujoco()
        self.mujoco, self.scene = mujoco, scene
        spec, names = _scene_spec(scene, settings)
        try:
            self.model = spec.compile()
        except ValueError as exc:  # pragma: no cover - the spec is built from checked models
            raise ModelError(f"MuJoCo could not compile the scene: {exc}") from exc
        self.data = mujoco.MjData(self.model)
        self.mass = float(names["mass"])
        self.object_body = self.model.body("object").id
        self.object_geoms = {self.model.geom(n).id for n in names["object"]}
        self.palm_geoms = {self.model.geom(n).id for n in names["palm"]}
        pm = scene.model
        self.q_index = [pm.joints[j].idx_q for j in names["joints"]]
        self.mj_q = [self.model.joint(f"joint{j}").qposadr[0] for j in names["joints"]]
        self.free_q = self.model.joint("object_free").qposadr[0]
        self._trace = Trace()
        self._force = np.zeros(6)
        self.palm: pin.SE3 | None = None

    def _set(self, q: np.ndarray) -> None:
        d = self.data
        d.qpos[self.mj_q] = q[self.q_index]
        xyzquat = q[-7:]
        d.qpos[self.free_q : self.free_q + 3] = xyzquat[:3]
        d.qpos[self.free_q + 3 : self.free_q + 7] = [xyzquat[6], *xyzquat[3:6]]

    def _local_pose(self) -> np.ndarray:
        p = self.data.qpos[self.free_q : self.free_q + 7]
        return np.array([*p[:3], p[4], p[5], p[6], p[3]])

    def _pose(self) -> np.ndarray:
        pose = self._local_pose()
        if self.palm is None:
            return pose
        return pin.SE3ToXYZQUAT(self.palm * pin.XYZQUATToSE3(pose))

    def reset(self, q: np.ndarray, palm: pin.SE3 | None = None) -> None:
        mujoco, d = self.mujoco, self.data
        mujoco.mj_resetData(self.model, d)
        self._set(q)
        d.ctrl[:] = q[self.q_index]
        mujoco.mj_forward(self.model, d)
        self.palm = palm
        self._trace = Trace()
        self._trace.poses.append(self._pose())

    def move_palm(self, palm: pin.SE3) -> None:
        # pMo' = (gMp')^-1 gMp pMo; a free joint's linear velocity is in the world (here the
        # palm's) frame, its angular velocity in the object's.
        old = pin.SE3.Identity() if self.palm is None else self.palm
        moved = palm.actInv(old * pin.XYZQUATToSE3(self._local_pose()))
        d, i = self.data, self.free_q
        x, y, z, w = pin.SE3ToXYZQUAT(moved)[3:]
        d.qpos[i : i + 7] = [*moved.translation, w, x, y, z]
        v = self.model.joint("object_free").dofadr[0]
        d.qvel[v : v + 3] = (palm.rotation.T @ old.rotation) @ d.qvel[v : v + 3]
        self.mujoco.mj_forward(self.model, d)
        self.palm = palm

    def penetration(self, q: np.ndarray) -> float:
        mujoco, d = self.mujoco, self.data
        self._set(q)
        mujoco.mj_forward(self.model, d)
        depths = [-float(c.dist) for c in d.contact[: d.ncon]]
        return max(0.0, *depths) if depths else 0.0

    def advance(
        self, target: np.ndarray, steps: int, push: np.ndarray | None, gravity: np.ndarray
    ) -> None:
        mujoco, m, d = self.mujoco, self.model, self.data
        m.opt.gravity[:] = gravity
        d.ctrl[:] = target[self.q_index]
        d.xfrc_applied[self.object_body, :3] = 0.0 if push is None else self.mass * push
        trace, force = self._trace, self._force
        for _ in range(steps):
            mujoco.mj_step(m, d)
            forces, points, normal, palm = [], [], 0.0, 0.0
            for i in range(d.ncon):
                c = d.contact[i]
                on_object = c.geom2 in self.object_geoms
                if not (on_object or c.geom1 in self.object_geoms):
                    continue
                mujoco.mj_contactForce(m, d, i, force)
                frame = np.array(c.frame).reshape(3, 3)
                world = frame.T @ force[:3]
                forces.append(world if on_object else -world)
                points.append(np.array(c.pos))
                normal += float(force[0])
                hand = c.geom1 if on_object else c.geom2
                if hand in self.palm_geoms:
                    palm += float(force[0])
            trace.forces.append(np.array(forces).reshape(-1, 3))
            trace.points.append(np.array(points).reshape(-1, 3))
            trace.normal.append(normal)
            trace.palm.append(palm)
            trace.poses.append(self._pose())

    def trace(self) -> Trace:
        return self._trace
