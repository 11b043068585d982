"""The engines of :func:`~pingrasp.dynamics.hold.simulate_hold`: what the protocol asks of a
simulator (reset, advance under a position target, record the object), and Pinocchio's."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

import coal
import numpy as np
import pinocchio as pin

from ..errors import SimulationError
from ..scene._shapes import mesh_data, with_mass
from ..scene.scene import Scene
from .simulation import ContactSimulator

if TYPE_CHECKING:
    from .hold import HoldSettings

__all__ = [
    "CONVEX_SHARE",
    "Engine",
    "PinocchioEngine",
    "Trace",
    "hand_gains",
    "hull_share",
    "joint_axis",
    "object_model",
]

#: A mesh with at least this share of its convex hull's volume counts as convex: MuJoCo collides
#: a mesh through its hull, so both engines then simulate the same object.
CONVEX_SHARE = 0.99


def hull_share(mesh: coal.BVHModelBase) -> float:
    """The mesh's volume over its convex hull's (scipy's qhull) [-]: 1 for a convex mesh."""
    from scipy.spatial import ConvexHull

    vertices, _ = mesh_data(mesh)
    return float(mesh.computeVolume()) / float(ConvexHull(vertices).volume)


class Engine(Protocol):
    """What a simulator offers the protocol: reset, advance under a target, read the object."""

    mass: float

    def reset(self, q: np.ndarray, palm: pin.SE3 | None = None) -> None:
        """At rest at q; ``palm``: the palm's pose in the frame the trace records in (the
        grasp's palm frame), ``gMp``, when it moves (None: it stays at the identity)."""

    def move_palm(self, palm: pin.SE3) -> None:
        """Move the palm to ``gMp`` = ``palm`` at once (a kinematic palm, as a mocap body):
        the object keeps its pose and velocity in the world, so in the palm's frame it moves."""

    def advance(
        self, target: np.ndarray, steps: int, push: np.ndarray | None, gravity: np.ndarray
    ) -> None: ...

    def penetration(self, q: np.ndarray) -> float: ...

    def trace(self) -> Trace: ...


@dataclass
class Trace:
    """What an engine records over one phase."""

    poses: list[np.ndarray] = field(default_factory=list)
    forces: list[np.ndarray] = field(default_factory=list)
    points: list[np.ndarray] = field(default_factory=list)
    normal: list[float] = field(default_factory=list)
    palm: list[float] = field(default_factory=list)  # normal force of the palm on the object
    slip: dict[int, float] = field(default_factory=dict)


def object_model(scene: Scene, mass: float | None) -> tuple[pin.Model, int, float]:
    """A copy of the scene's model, the object's mass set to ``mass`` (same shape)."""
    model = pin.Model(scene.model)
    joint = model.frames[scene.object_frame_id].parentJoint
    inertia = model.inertias[joint]
    if mass is not None:
        model.inertias[joint] = with_mass(inertia, mass)
    return model, joint, float(model.inertias[joint].mass)


def joint_axis(joint: pin.JointModel) -> tuple[bool, np.ndarray]:
    """(prismatic?, the unit axis in the joint frame) of a 1-DoF joint, from its motion subspace."""
    data = joint.createData()
    joint.calc(data, np.zeros(joint.nq) if joint.nq == 1 else np.array([1.0, 0.0]))
    S = np.array(data.S).reshape(6)
    prismatic = bool(np.linalg.norm(S[:3]) > np.linalg.norm(S[3:]))
    axis = S[:3] if prismatic else S[3:]
    return prismatic, axis / np.linalg.norm(axis)


def hand_gains(model: pin.Model, nh_v: int, settings: HoldSettings) -> tuple[np.ndarray, ...]:
    """Per velocity coordinate of the hand: (stiffness, damping) of its position controller."""
    kp, kd = np.zeros(model.nv), np.zeros(model.nv)
    for joint in model.joints[1:]:
        if joint.idx_v >= nh_v:
            continue
        prismatic = joint_axis(joint)[0]
        kp[joint.idx_v] = settings.prismatic_stiffness if prismatic else settings.stiffness
        kd[joint.idx_v] = settings.prismatic_damping if prismatic else settings.damping
    return kp, kd


class PinocchioEngine:
    """The hold test on :class:`ContactSimulator` (Pinocchio's ADMM, coal's contacts)."""

    def __init__(self, scene: Scene, settings: HoldSettings) -> None:
        self.scene = scene
        model, self.object_joint, self.mass = object_model(scene, settings.object_mass)
        model.gravity = pin.Motion.Zero()
        self.nh = model.nv - 6
        kp, kd = hand_gains(model, self.nh, settings)
        target = scene.object_geometry_id
        collision = scene.collision_model
        geometries = collision.geometryObjects
        pairs = [
            (i, target)
            for i, g in enumerate(geometries)
            if g.parentJoint != self.object_joint and i != target
        ]
        self.palm_pairs = {k for k, (i, _) in enumerate(pairs) if geometries[i].parentJoint == 0}
        self.sim = ContactSimulator(
            model,
            collision,
            pairs,
            mu=settings.mu,
            # Torsion rides on the tangential friction (a lever torsion_mu / mu): none without it.
            torsion_mu=settings.torsion_mu if settings.mu > 0.0 else 0.0,
            dt=settings.dt,
            margin=settings.margin,
            solver=settings.solver,
            tol=settings.tol,
            max_iterations=settings.max_iterations,
            stiffness=kp,
            damping=kd,
        )
        self.depth_limit = (
            0.1 * scene.object_radius
            if settings.max_step_penetration is None
            else settings.max_step_penetration
        )
        # A convex mesh object's hull (built by the scene): coal's depth against a mesh is the
        # depth below its nearest triangle, less than the depth MuJoCo's hull gives.
        shape = scene.object_shape
        self.hull: coal.ConvexBase | None = None
        if isinstance(shape, coal.BVHModelBase) and shape.convex is not None:
            self.hull = shape.convex if hull_share(shape) >= CONVEX_SHARE else None
        self.q, self.v = scene.neutral(), np.zeros(model.nv)
        self.palm: pin.SE3 | None = None
        self.time = 0.0
        self.start_penetration = 0.0
        self._trace = Trace()

    def reset(self, q: np.ndarray, palm: pin.SE3 | None = None) -> None:
        self.q, self.v, self.time = q.copy(), np.zeros(self.sim.model.nv), 0.0
        self.palm = palm
        self._trace = Trace()
        self._trace.poses.append(self._pose())

    def move_palm(self, palm: pin.SE3) -> None:
        # pMo' = (gMp')^-1 gMp pMo; the free-flyer's velocity is in the object's own frame.
        old = pin.SE3.Identity() if self.palm is None else self.palm
        pMo = pin.XYZQUATToSE3(self.q[-7:])
        self.q[-7:] = pin.SE3ToXYZQUAT(palm.actInv(old * pMo))
        self.palm = palm

    def _pose(self) -> np.ndarray:
        model, data = self.sim.model, self.sim.data
        pin.forwardKinematics(model, data, self.q)
        pMo = data.oMi[self.object_joint]
        return pin.SE3ToXYZQUAT(pMo if self.palm is None else self.palm * pMo)

    def penetration(self, q: np.ndarray) -> float:
        """The deepest penetration at q (the pregrasp) [m]; a step may go deeper than it by
        ``max_step_penetration`` before the run stops (a grasp that starts in the object is
        simulated, as DexGraspBench does up to its ``max_pene``)."""
        state = self.scene.at(q)
        results = state.geometry_data.distanceResults
        deepest = min(float(r.min_distance) for r in results)
        if self.hull is not None:  # and each hand geometry against the object's hull
            oMg, target = state.geometry_data.oMg, self.scene.object_geometry_id
            hull_pose = coal.Transform3s(oMg[target].rotation, oMg[target].translation)
            for i, g in enumerate(self.scene.collision_model.geometryObjects):
                if i == target or g.parentJoint == self.object_joint:
                    continue
                result = coal.DistanceResult()
                pose = coal.Transform3s(oMg[i].rotation, oMg[i].translation)
                coal.distance(
                    g.geometry, pose, self.hull, hull_pose, coal.DistanceRequest(), result
                )
                deepest = min(deepest, float(result.min_distance))
        self.start_penetration = max(0.0, -deepest)
        return self.start_penetration

    def advance(
        self, target: np.ndarray, steps: int, push: np.ndarray | None, gravity: np.ndarray
    ) -> None:
        sim, model, data, dt = self.sim, self.sim.model, self.sim.data, self.sim.dt
        model.gravity = pin.Motion(np.asarray(gravity, dtype=float), np.zeros(3))
        forces = () if push is None else ((self.object_joint, self.mass * push),)
        compensate = bool(np.any(gravity))
        trace = self._trace
        for _ in range(steps):
            tau = np.zeros(model.nv)
            if compensate:
                tau[: self.nh] = pin.computeGeneralizedGravity(model, data, self.q)[: self.nh]
            try:
                step = sim.step(self.q, self.v, tau, q_target=target, body_forces=forces)
            except SimulationError as exc:
                raise SimulationError(exc.reason, self.time, dt, exc.residuals) from exc
            contacts = step.contacts
            limit = self.depth_limit + self.start_penetration
            if len(contacts) and contacts.gaps.min() < -limit:
                raise SimulationError(
                    f"a contact penetrated {-contacts.gaps.min():.3g} m, deeper than "
                    f"max_step_penetration = {self.depth_limit:.3g} m past the pregrasp's "
                    f"{self.start_penetration:.3g} m: the step is too coarse for these contacts; "
                    f"use a smaller dt (try {dt / 4:.3g} s)",
                    self.time,
                    dt,
                )
            self.q, self.v = step.q, step.v
            self.time += dt
            frames = contacts.frames
            world = [f.rotation @ i for f, i in zip(frames, step.impulses, strict=True)]
            trace.forces.append(np.array(world).reshape(-1, 3) / dt)
            trace.points.append(np.array([f.translation for f in frames]).reshape(-1, 3))
            trace.normal.append(float(step.impulses[:, 2].sum()) / dt)
            palm = [i for i, p in enumerate(contacts.pairs) if p in self.palm_pairs]
            trace.palm.append(float(step.impulses[palm, 2].sum()) / dt)
            sliding: dict[int, float] = {}
            speeds = np.linalg.norm(step.velocities[:, :2], axis=1)
            for pair, speed in zip(contacts.pairs, speeds, strict=True):
                sliding[pair] = max(sliding.get(pair, 0.0), float(speed))
            for pair, speed in sliding.items():
                trace.slip[pair] = trace.slip.get(pair, 0.0) + speed * dt
            trace.poses.append(self._pose())

    def trace(self) -> Trace:
        return self._trace
