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

from pathlib import Path
from typing import TYPE_CHECKING, Any

import coal
import numpy as np
import pinocchio as pin

from ..errors import InvalidInputError, ModelError
from ..scene._shapes import mesh_data
from ..scene.scene import Scene
from ._engine import CONVEX_SHARE, Trace, hand_gains, hull_share, joint_axis, object_model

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
    """Each piece of the object is convex (a mesh within ``CONVEX_SHARE`` of its hull)."""
    for k, (shape, _) in enumerate(scene.object_pieces):
        if not isinstance(shape, coal.BVHModelBase):
            continue
        share = hull_share(shape)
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
    _options(mujoco, spec, settings)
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
    obj = _object_body(spec, scene, model, object_joint, mass)
    geometries = _object_geometries(scene, model, object_joint)
    for i, g in enumerate(geometries):
        is_object = g.parentJoint == object_joint
        body = obj if is_object else bodies[g.parentJoint]
        geom = _add_geom(mujoco, spec, body, g, f"g{i}")
        if is_object:
            _object_geom(geom, settings)
            object_geoms.append(f"g{i}")
        else:
            _hand_geom(geom, settings)
            if g.parentJoint == 0:
                palm.append(f"g{i}")
    return spec, {"joints": joints, "palm": palm, "object": object_geoms, "mass": mass}


def _options(mujoco: Any, spec: Any, settings: HoldSettings) -> None:
    """DexGraspBench's solver options (``hand_util.py``), gravity off (the protocol sets it)."""
    option = spec.option
    option.timestep = settings.dt
    option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    option.impratio = IMPRATIO
    option.noslip_iterations = NOSLIP_ITERATIONS
    option.gravity = [0.0, 0.0, 0.0]


def _object_body(spec: Any, scene: Scene, model: pin.Model, object_joint: int, mass: float) -> Any:
    obj = spec.worldbody.add_body(name="object")
    obj.add_freejoint(name="object_free")
    inertia = model.inertias[object_joint]
    obj.mass = mass
    obj.ipos = np.array(inertia.lever).tolist()
    obj.fullinertia = _full_inertia(np.array(inertia.inertia))
    obj.explicitinertial = True
    return obj


def _object_geometries(
    scene: Scene, model: pin.Model, object_joint: int
) -> list[pin.GeometryObject]:
    """The scene's collision geometries, the object's as its convex pieces (MuJoCo collides with
    each piece of a convex decomposition)."""
    geometries = list(scene.collision_model.geometryObjects)
    if len(scene.object_pieces) > 1:
        jMo = model.frames[scene.object_frame_id].placement
        geometries = [g for g in geometries if g.parentJoint != object_joint]
        for k, (shape, oMs) in enumerate(scene.object_pieces):
            piece = pin.GeometryObject(f"piece{k}", object_joint, 0, jMo * oMs, shape)
            geometries.append(piece)
    return geometries


def _object_geom(geom: Any, settings: HoldSettings) -> None:
    geom.friction = [settings.mu, settings.torsion_mu, 0.0001]
    geom.condim = CONDIM
    geom.contype, geom.conaffinity = 1, 1


def _hand_file_spec(mujoco: Any, path: Path) -> Any:
    """The MJCF's ``MjSpec`` without the geoms whose mesh file is missing (visual meshes:
    :func:`~pingrasp.load_hand` warned, and refuses a hand whose collision mesh is missing)."""
    spec = mujoco.MjSpec.from_file(str(path))
    folder = path.parent / spec.meshdir
    missing = {m.name for m in spec.meshes if m.file and not (folder / m.file).is_file()}
    for geom in list(spec.geoms):
        if geom.meshname in missing:
            spec.delete(geom)
    for mesh in list(spec.meshes):
        if mesh.name in missing:
            spec.delete(mesh)
    return spec


def _file_spec(scene: Scene, settings: HoldSettings) -> tuple[Any, dict[str, Any]]:
    """An MJCF hand as its own file gives it (its actuators, tendons, joint damping, armature
    and force ranges, its contact exclusions), the object added, DexGraspBench's options and
    contact settings (as DexGraspBench's ``MjHO`` builds it, the palm fixed: see the module)."""
    mujoco = import_mujoco()
    _check_convex_object(scene)
    model, object_joint, mass = object_model(scene, settings.object_mass)
    spec = _hand_file_spec(mujoco, scene.hand.source)
    _options(mujoco, spec, settings)
    hand_geoms = list(spec.geoms)
    for geom in hand_geoms:  # hand_util.py: every geom's friction and condim, solimp, solref
        geom.friction = [settings.mu, settings.torsion_mu, float(geom.friction[2])]
        geom.condim = CONDIM
        geom.solimp = [*HAND_SOLIMP, *list(geom.solimp)[3:]]
        geom.solref = list(HAND_SOLREF)
    root = spec.worldbody.first_body()
    # MuJoCo skips parent-child contacts, except with a body welded to the world (which the fixed
    # root is here, and DexGraspBench's floating palm is not): skip them by name instead.
    child = root.first_body()
    while child is not None:
        spec.add_exclude(bodyname1=root.name, bodyname2=child.name)
        child = root.next_body(child)
    palm = [g.name or f"palm{k}" for k, g in enumerate(root.geoms)]
    for name, geom in zip(palm, root.geoms, strict=True):
        geom.name = name
    obj = _object_body(spec, scene, model, object_joint, mass)
    object_geoms = []
    for i, g in enumerate(_object_geometries(scene, model, object_joint)):
        if g.parentJoint == object_joint:
            _object_geom(_add_geom(mujoco, spec, obj, g, f"object_g{i}"), settings)
            object_geoms.append(f"object_g{i}")
    hand = scene.model
    joints = [j for j in range(1, hand.njoints) if j != object_joint]
    return spec, {"joints": joints, "palm": palm, "object": object_geoms, "mass": mass}


def _hand_geom(geom: Any, settings: HoldSettings) -> None:
    """DexGraspBench's contact settings of a hand geom; it touches the object, not the hand."""
    geom.friction = [settings.mu, settings.torsion_mu, 0.0001]
    geom.condim = CONDIM
    geom.contype, geom.conaffinity = 1, 0
    geom.solimp = [*HAND_SOLIMP, 0.5, 2.0]
    geom.solref = list(HAND_SOLREF)


class MujocoEngine:
    """The hold test in MuJoCo (see the module).

    The engine's frame is the hand's root frame: targets, pushes and recorded poses are in it.
    MuJoCo's world is the hand file's (an MJCF runs as its file gives it), whose root body sits
    at ``fMr`` (:attr:`~pingrasp.scene.hands.Hand.root_in_file`; the identity for a hand built
    from Pinocchio's model).
    """

    def __init__(self, scene: Scene, settings: HoldSettings) -> None:
        mujoco = import_mujoco()
        self.mujoco, self.scene = mujoco, scene
        from_file = scene.hand.source.suffix.lower() == ".xml"
        spec, names = _file_spec(scene, settings) if from_file else _scene_spec(scene, settings)
        try:
            self.model = spec.compile()
        except ValueError as exc:  # pragma: no cover - the spec is built from checked models
            raise ModelError(f"MuJoCo could not compile the scene: {exc}") from exc
        m = self.model
        self.data = mujoco.MjData(m)
        self.mass = float(names["mass"])
        self.object_body = m.body("object").id
        self.object_geoms = {m.geom(n).id for n in names["object"]}
        self.palm_geoms = {m.geom(n).id for n in names["palm"]}
        pm = scene.model
        self.q_index = [pm.joints[j].idx_q for j in names["joints"]]
        joint_name = (lambda j: pm.names[j]) if from_file else (lambda j: f"joint{j}")
        self.mj_q = [m.joint(joint_name(j)).qposadr[0] for j in names["joints"]]
        self.free_q = m.joint("object_free").qposadr[0]
        self.free_v = m.joint("object_free").dofadr[0]
        self.fMr = scene.hand.root_in_file if from_file else pin.SE3.Identity()
        self.root_moved = not np.array_equal(self.fMr.homogeneous, np.eye(4))
        self.ctrl = self._controls(names["joints"]) if from_file else None
        self._trace = Trace()
        self._force = np.zeros(6)
        self.palm: pin.SE3 | None = None

    def _controls(self, joints: list[int]) -> np.ndarray:
        """(nu, len(joints)): each actuator's control from the hand joints' targets, its length
        (a joint's position, or a fixed tendon's sum of coefficient times position) times its
        gear, as DexGraspBench's ``_qpos2ctrl`` reads the actuator moments."""
        mujoco, m = self.mujoco, self.model
        column = {int(a): k for k, a in enumerate(self.mj_q)}
        out = np.zeros((m.nu, len(joints)))
        for a in range(m.nu):
            gear, target = float(m.actuator_gear[a, 0]), int(m.actuator_trnid[a, 0])
            if m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT:
                out[a, column[int(m.jnt_qposadr[target])]] = gear
            elif m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_TENDON:
                first, count = int(m.tendon_adr[target]), int(m.tendon_num[target])
                for w in range(first, first + count):
                    if m.wrap_type[w] != mujoco.mjtWrap.mjWRAP_JOINT:
                        raise ModelError(f"actuator {a} pulls a spatial tendon: not a hand joint's")
                    joint = int(m.wrap_objid[w])
                    out[a, column[int(m.jnt_qposadr[joint])]] += gear * float(m.wrap_prm[w])
            else:
                raise ModelError(f"actuator {a} acts on a site or a body, not on the hand's joints")
        return out

    def _set_controls(self, target: np.ndarray) -> None:
        q = target[self.q_index]
        self.data.ctrl[:] = q if self.ctrl is None else self.ctrl @ q

    def _set(self, q: np.ndarray) -> None:
        d = self.data
        d.qpos[self.mj_q] = q[self.q_index]
        xyzquat = q[-7:]
        if self.root_moved:  # MuJoCo's world is the file's: wMo = fMr rMo
            xyzquat = pin.SE3ToXYZQUAT(self.fMr * pin.XYZQUATToSE3(xyzquat))
        x, y, z, qx, qy, qz, qw = xyzquat
        d.qpos[self.free_q : self.free_q + 7] = [x, y, z, qw, qx, qy, qz]

    def _local_pose(self) -> np.ndarray:
        """The object in the root frame, [x, y, z, qx, qy, qz, qw]."""
        p = self.data.qpos[self.free_q : self.free_q + 7]
        pose = np.array([*p[:3], p[4], p[5], p[6], p[3]])
        if not self.root_moved:
            return pose
        return pin.SE3ToXYZQUAT(self.fMr.actInv(pin.XYZQUATToSE3(pose)))

    def _pose(self) -> np.ndarray:
        pose = self._local_pose()
        if self.palm is None:
            return pose
        return pin.SE3ToXYZQUAT(self.palm * pin.XYZQUATToSE3(pose))

    def reset(self, q: np.ndarray, palm: pin.SE3 | None = None) -> None:
        mujoco, d = self.mujoco, self.data
        mujoco.mj_resetData(self.model, d)
        self._set(q)
        self._set_controls(q)
        mujoco.mj_forward(self.model, d)
        self.palm = palm
        self._trace = Trace()
        self._trace.poses.append(self._pose())

    def move_palm(self, palm: pin.SE3) -> None:
        # rMo' = (gMr')^-1 gMr rMo; a free joint's linear velocity is in MuJoCo's world (fixed to
        # the root here), its angular velocity in the object's frame.
        old = pin.SE3.Identity() if self.palm is None else self.palm
        moved = palm.actInv(old * pin.XYZQUATToSE3(self._local_pose()))
        wMo = self.fMr * moved
        d, i, v = self.data, self.free_q, self.free_v
        x, y, z, qx, qy, qz, qw = pin.SE3ToXYZQUAT(wMo)
        d.qpos[i : i + 7] = [x, y, z, qw, qx, qy, qz]
        turn = self.fMr.rotation @ palm.rotation.T @ old.rotation @ self.fMr.rotation.T
        d.qvel[v : v + 3] = turn @ d.qvel[v : v + 3]
        self.mujoco.mj_forward(self.model, d)
        self.palm = palm

    def penetration(self, q: np.ndarray) -> float:
        mujoco, d = self.mujoco, self.data
        self._set(q)
        mujoco.mj_forward(self.model, d)
        # Every contact, the hand's own too (DexGraspBench fails either beyond max_pene).
        depths = [-float(c.dist) for c in d.contact[: d.ncon]]
        return max(0.0, *depths) if depths else 0.0

    def advance(
        self, target: np.ndarray, steps: int, push: np.ndarray | None, gravity: np.ndarray
    ) -> None:
        mujoco, m, d = self.mujoco, self.model, self.data
        R = self.fMr.rotation
        m.opt.gravity[:] = R @ gravity
        self._set_controls(target)
        d.xfrc_applied[self.object_body, :3] = 0.0 if push is None else self.mass * (R @ push)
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
                world = R.T @ (frame.T @ force[:3])
                forces.append(world if on_object else -world)
                points.append(self.fMr.actInv(np.array(c.pos)))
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
