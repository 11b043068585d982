"""Does the grasp hold? DexGraspBench's test (the one the field reports), and a gravity test.

:func:`simulate_hold` replays a grasp's three configurations (pregrasp, grasp, squeeze: see
:meth:`~pingrasp.Scene.grasp_stages`) on a free object, in one of two engines (Pinocchio 4's
contact solvers, :class:`~pingrasp.dynamics.simulation.ContactSimulator`, the default; or MuJoCo,
an extra), under one of two protocols:

- ``"dexgraspbench"``: DexGraspBench's ``fc_mocap.py`` (commit 1e7a5a6), number for number (every
  number is a field of :class:`HoldSettings`, whose defaults are its own). Gravity is off. For each
  of six pushes (-x, +x, -y, +y, -z, +z of the world) the run starts again from the pregrasp at
  rest, drives the fingers' position targets to the grasp and then to the squeeze by two linear
  interpolations of 10 points, 10 steps each (0.4 s each), then pushes the object at its centre of
  mass with ``10 * mass`` [N] for 2 s, checking every 0.2 s and at the end that the object has
  moved less than 5 cm and turned less than 15 degrees from where it started; the first push that
  fails ends the run. A pregrasp that penetrates the object by more than 1 cm fails at once.
- ``"gravity"``: gravity along the world's -z, the palm placed as planned. The same approach with
  the object at rest (as on a support removed at the squeeze), then gravity for 2 s, then gravity
  and each push. Displacements are the object's relative to the hand. The object is not held if it
  moves beyond the thresholds, or if it ends a phase touching the palm when it did not touch it at
  the squeeze (it slid onto the palm: the fingers alone did not hold it).

The world: the object stands in it as its file gives it (its frame's axes are the world's at the
grasp) unless ``object_rotation`` says otherwise. The palm is DexGraspBench's mocap palm: where
the three configurations place it differently (grasps read from files whose palm moves, as BODex's
do; pingrasp's own keep it still), it moves at each interpolation point before the fingers' targets
do, its position linearly and its rotation by slerp (DexGraspBench's ``interplote_pose``), as a
kinematic body in both engines (the object keeps its pose and velocity in the world as the palm
jumps; DexGraspBench's palm follows its mocap body through a soft weld, which neither engine models).
Object poses are recorded in the grasp's palm frame.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field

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
)
from ..errors import InvalidInputError, InvalidTypeError, UnknownOptionError
from ..planning.planner import PlannedGrasp
from ..scene.scene import Scene
from ..scene.state import HandGrasp
from ..tolerances import HOLD_DT_SLACK, HOLD_TOL, PALM_LOAD_TOL, PALM_POSE_TOL, ROTATION_TOL
from ._engine import Engine, PinocchioEngine, Trace

__all__ = [
    "ENGINES",
    "HOLD_DIRECTIONS",
    "MAX_DURATION",
    "MAX_OBJECT_MASS",
    "PROTOCOLS",
    "PUSH_NAMES",
    "HoldPhase",
    "HoldResult",
    "HoldSettings",
    "grasp_configurations",
    "simulate_hold",
]

#: The protocols of :func:`simulate_hold`.
PROTOCOLS = ("dexgraspbench", "gravity")
#: The engines of :func:`simulate_hold`: Pinocchio (the default) and MuJoCo (``pingrasp[mujoco]``).
ENGINES = ("pinocchio", "mujoco")

#: The six pushes, in the world frame, in DexGraspBench's order (``fc_mocap.py``):
#: -x, +x, -y, +y, -z, +z (:data:`PUSH_NAMES`).
HOLD_DIRECTIONS = np.array(
    [[-1.0, 0, 0], [1.0, 0, 0], [0, -1.0, 0], [0, 1.0, 0], [0, 0, -1.0], [0, 0, 1.0]]
)
HOLD_DIRECTIONS.setflags(write=False)
PUSH_NAMES = ("-x", "+x", "-y", "+y", "-z", "+z")

#: Bounds of the physical settings: phases of at most 10 minutes [s], an object of at most 1 t
#: [kg]. Beyond them the solver's matrices overflowed instead of simulating anything.
MAX_DURATION, MAX_OBJECT_MASS = 600.0, 1000.0
#: Most steps in one run of :func:`simulate_hold`.
MAX_STEPS = 1_000_000


@dataclass(frozen=True)
class HoldSettings:
    """Every number of :func:`simulate_hold`. The defaults are DexGraspBench's (commit 1e7a5a6).

    Attributes:
        object_mass: the object's mass [kg], its inertia scaled to it; None keeps the scene's.
            0.1: ``config/task/eval.yaml`` ``obj_mass`` (``base.py`` sets the density to match).
        mu: tangential friction [-]: ``eval.yaml`` ``miu_coef[0]`` = 0.6.
        torsion_mu: torsional friction [m]: ``miu_coef[1]`` = 0.02 (MuJoCo's condim 4; the
            Pinocchio engine's contacts carry it as two points at a lever torsion_mu / mu, see
            :class:`~pingrasp.dynamics.simulation.ContactSimulator`, and none when mu = 0).
        push: the push per unit of object mass [m/s^2]: ``fc_mocap.py`` applies
            ``10 * direction * obj_mass`` [N].
        push_duration: how long each push lasts [s]: ``fc_mocap.py``, 10 checks of 50 steps.
        check_interval: time between the early-stop checks during a push [s]: 50 steps.
        approach_points: points of each linear interpolation (pregrasp to grasp, grasp to
            squeeze): ``util/hand_util.py`` ``control_hand_with_interp`` ``step_outer`` = 10.
        approach_duration: time of each interpolation [s]: 10 points of ``step_inner`` = 10 steps.
        dt: the time step [s]: ``hand_util.py`` ``spec.option.timestep`` = 0.004.
        max_translation: the object fails beyond this displacement [m]: ``eval.yaml``
            ``trans_thre`` = 0.05.
        max_rotation: ... or this rotation [deg]: ``angle_thre`` = 15.
        max_penetration: a pregrasp deeper than this in the object fails [m]: ``max_pene`` = 0.01.
        stiffness: the position controller of revolute joints [N m/rad]: ``<position kp="5">`` of
            ``assets/hand/{allegro,shadow,leap}`` (its README: "kp is set to 5").
        damping: joint damping [N m s/rad]: the Allegro's ``<joint damping=".1">``.
        prismatic_stiffness: [N/m] and prismatic_damping: [N s/m] of prismatic joints
            (DexGraspBench's hands have none): pingrasp's, the revolute ones over (7 cm)^2, a
            finger's lever.
        gravity: g [m/s^2] of the ``"gravity"`` protocol (DexGraspBench's has none).
        margin: contact detection distance of the Pinocchio engine [m].
        solver, tol, max_iterations: the Pinocchio engine's contact solver (``"admm"`` or
            ``"pgs"``), its tolerance and iteration limit per step.
        max_step_penetration: the Pinocchio engine stops with an error when a contact goes deeper
            than this [m] (the step is too coarse); None: a tenth of the object's radius.
    """

    object_mass: float | None = 0.1
    mu: float = 0.6
    torsion_mu: float = 0.02
    push: float = 10.0
    push_duration: float = 2.0
    check_interval: float = 0.2
    approach_points: int = 10
    approach_duration: float = 0.4
    dt: float = 0.004
    max_translation: float = 0.05
    max_rotation: float = 15.0
    max_penetration: float = 0.01
    stiffness: float = 5.0
    damping: float = 0.1
    prismatic_stiffness: float = 1000.0
    prismatic_damping: float = 20.0
    gravity: float = 9.81
    margin: float = 1e-3
    solver: str = "admm"
    tol: float = HOLD_TOL
    max_iterations: int = 5000
    max_step_penetration: float | None = None

    def __post_init__(self) -> None:
        if self.object_mass is not None:
            mass = check_positive(self.object_mass, "object_mass", "[kg]")
            if mass > MAX_OBJECT_MASS:
                raise InvalidInputError(
                    f"object_mass must be at most {MAX_OBJECT_MASS:g} kg, got {mass!r}"
                )
        check_friction(self.mu, "mu")
        check_friction(self.torsion_mu, "torsion_mu")
        check_nonnegative(self.push, "push", "[m/s^2]")
        check_nonnegative(self.gravity, "gravity", "[m/s^2]")
        for name in ("push_duration", "check_interval", "approach_duration", "dt", "margin"):
            check_positive(getattr(self, name), name)
        for name in ("max_translation", "max_rotation", "max_penetration", "tol"):
            check_positive(getattr(self, name), name)
        for name in ("stiffness", "prismatic_stiffness"):
            check_positive(getattr(self, name), name)
        for name in ("damping", "prismatic_damping"):
            check_nonnegative(getattr(self, name), name)
        check_int(self.approach_points, "approach_points", 1, 10_000)
        check_int(self.max_iterations, "max_iterations", 1, 10_000_000)
        if self.max_step_penetration is not None:
            check_positive(self.max_step_penetration, "max_step_penetration", "[m]")
        if self.solver not in ("admm", "pgs"):
            raise InvalidInputError(f"solver must be 'admm' or 'pgs', got {self.solver!r}")
        if max(self.push_duration, self.approach_duration) > MAX_DURATION:
            raise InvalidInputError(
                f"push_duration and approach_duration must be at most {MAX_DURATION:g} s"
            )
        for name in ("push_duration", "check_interval", "approach_duration"):
            if self.dt > getattr(self, name) * (1 + HOLD_DT_SLACK):
                raise InvalidInputError(
                    f"dt = {self.dt} s is longer than {name} = {getattr(self, name)} s"
                )
        if self.check_interval > self.push_duration * (1 + HOLD_DT_SLACK):
            raise InvalidInputError("check_interval must be at most push_duration")
        travel = (self.push + self.gravity) * self.dt**2
        if travel > self.margin:
            limit = np.sqrt(self.margin / (self.push + self.gravity))
            raise InvalidInputError(
                f"dt = {self.dt} s is too large for these loads: in one step from rest the object "
                f"would move {travel:.3g} m, more than the contact margin {self.margin} m, so "
                f"contacts would be found too late; use dt <= {limit:.3g} s or a larger margin"
            )
        steps = 7 * (2 * self.approach_duration + 2 * self.push_duration) / self.dt
        if steps > MAX_STEPS:
            raise InvalidInputError(
                f"these settings take {steps:.3g} steps, more than {MAX_STEPS:,}: take a longer dt "
                "or shorter phases"
            )

    def replace(self, **changes: object) -> HoldSettings:
        """A copy with some fields changed (checked like the constructor's).

        Raises:
            UnknownOptionError: a name that is not a field.
        """
        names = [f.name for f in dataclasses.fields(self)]
        for key in changes:
            if key not in names:
                raise UnknownOptionError("HoldSettings", key, names)
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]


@dataclass(frozen=True, eq=False)
class HoldPhase:
    """One phase of :func:`simulate_hold`: from the pregrasp at rest, the approach, then one load.

    Attributes:
        name: the load, ``"gravity"`` or the push along the world's axes (``"-x"``, ``"+x"``...).
        direction: the push direction (3,) in the scene's world (the hand's root frame), or None
            (gravity alone, protocol ``"gravity"``).
        held: the object stayed within the thresholds at every check (and, protocol
            ``"gravity"``, did not slide onto the palm).
        times: time of each recorded state (N,) [s], from 0 at the pregrasp.
        object_poses: the object frame in the hand's root frame at each time,
            ``[x, y, z, qx, qy, qz, qw]`` (N, 7) [m, -].
        translation: distance of the object's origin from its start, per time (N,) [m].
        rotation: angle of the object's rotation from its start, per time (N,) [deg].
        load_start: index in ``times`` where the push (or gravity) starts.
        forces: per step, the contact forces on the object (k, 3), hand's root frame [N].
        points: per step, the contact points (k, 3), hand's root frame [m].
        normal_force: the sum of the normal contact forces per step (N - 1,) [N].
        slip: per geometry pair that touched, the sliding distance accumulated over the phase
            [m] (Pinocchio engine; empty with MuJoCo).
        steps: steps run (fewer than planned when a check failed).
        reason: why the phase failed, or None.
    """

    name: str
    direction: np.ndarray | None
    held: bool
    times: np.ndarray
    object_poses: np.ndarray
    translation: np.ndarray
    rotation: np.ndarray
    load_start: int
    forces: tuple[np.ndarray, ...] = field(repr=False)
    points: tuple[np.ndarray, ...] = field(repr=False)
    normal_force: np.ndarray = field(repr=False)
    slip: dict[int, float] = field(repr=False)
    steps: int
    reason: str | None = None

    @property
    def max_slip(self) -> float:
        """The largest accumulated slip of any touching pair in the phase [m]."""
        return max(self.slip.values(), default=0.0)


@dataclass(frozen=True, eq=False)
class HoldResult:
    """The outcome of :func:`simulate_hold`.

    Attributes:
        held: the grasp held in every phase.
        protocol: ``"dexgraspbench"`` or ``"gravity"``; engine: ``"pinocchio"`` or ``"mujoco"``.
        phases: the phases run (with ``stop_early``, up to the first that failed; none when the
            pregrasp penetrated too deep).
        reason: why the grasp did not hold, or None.
        max_translation: largest displacement of the object over all checks [m].
        max_rotation: largest rotation of the object over all checks [deg].
        max_slip: largest accumulated slip at any contact pair in any phase [m].
        pregrasp_penetration: the deepest hand-object penetration at the pregrasp [m] (0: none).
        mass: the object's mass used [kg]; push: the push's force [N].
        steps: steps simulated in all.
        settings: the :class:`HoldSettings` of the run.
    """

    held: bool
    protocol: str
    engine: str
    phases: tuple[HoldPhase, ...]
    reason: str | None
    max_translation: float
    max_rotation: float
    max_slip: float
    pregrasp_penetration: float
    mass: float
    push: float
    steps: int
    settings: HoldSettings = field(repr=False)


def grasp_configurations(
    scene: Scene, grasp: HandGrasp | PlannedGrasp | npt.ArrayLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(pregrasp, grasp, squeeze)`` as configurations of the scene (nq,), from a
    :class:`~pingrasp.HandGrasp`, a :class:`~pingrasp.PlannedGrasp` (its joints, the object at
    its palm pose) or a q (its stages by :meth:`~pingrasp.Scene.grasp_stages`).

    Raises:
        InvalidInputError: a grasp of another hand, a q that is not one of the scene's.
    """
    if isinstance(grasp, HandGrasp):
        if grasp.scene is not None and grasp.scene is not scene:
            if grasp.scene.model.nq != scene.model.nq:
                raise InvalidInputError("that HandGrasp belongs to a scene of another hand")
        if len(grasp.pregrasp_q) == 0:
            pre, squeeze = scene.grasp_stages(grasp.q)
            return pre, scene.check_q(grasp.q), squeeze
        pre, q, squeeze = (scene.check_q(q) for q in (grasp.pregrasp_q, grasp.q, grasp.squeeze_q))
        return pre, q, squeeze
    if isinstance(grasp, PlannedGrasp):
        nh = scene.model.nq - 7
        if len(grasp.q) != nh:
            raise InvalidInputError(
                f"that PlannedGrasp has {len(grasp.q)} joints; this scene's hand has {nh}"
            )
        place = pin.SE3ToXYZQUAT(grasp.palm_pose.inverse())
        q = scene.check_q(np.concatenate([grasp.q, place]))
        if len(grasp.pregrasp_q) == 0:
            pre, squeeze = scene.grasp_stages(q)
            return pre, q, squeeze
        pre_palm, squeeze_palm = grasp.pregrasp_palm_pose, grasp.squeeze_palm_pose
        pre_palm = grasp.palm_pose if pre_palm is None else pre_palm
        squeeze_palm = grasp.palm_pose if squeeze_palm is None else squeeze_palm
        return (
            scene.check_q(np.concatenate([grasp.pregrasp_q, pin.SE3ToXYZQUAT(pre_palm.inverse())])),
            q,
            scene.check_q(
                np.concatenate([grasp.squeeze_q, pin.SE3ToXYZQUAT(squeeze_palm.inverse())])
            ),
        )
    if isinstance(grasp, Scene | str | dict):
        raise InvalidTypeError("grasp", "a HandGrasp, a PlannedGrasp or a configuration", grasp)
    q = scene.check_q(grasp)
    pre, squeeze = scene.grasp_stages(q)
    return pre, q, squeeze


def _make_engine(name: str, scene: Scene, settings: HoldSettings) -> Engine:
    if name == "pinocchio":
        return PinocchioEngine(scene, settings)
    from ._mujoco import MujocoEngine

    return MujocoEngine(scene, settings)


def simulate_hold(
    scene: Scene,
    grasp: HandGrasp | PlannedGrasp | npt.ArrayLike,
    *,
    protocol: str = "dexgraspbench",
    engine: str = "pinocchio",
    settings: HoldSettings | None = None,
    object_rotation: npt.ArrayLike | None = None,
    stop_early: bool = True,
) -> HoldResult:
    """Does the hand hold the object? DexGraspBench's test, or a gravity test (see the module).

    The hand's joints follow a position controller (:class:`HoldSettings` ``stiffness`` and
    ``damping``; an MJCF hand in the MuJoCo engine: its file's own actuators, as DexGraspBench
    runs it) whose target moves from the pregrasp to the grasp to the squeeze; the object is
    free, its mass ``settings.object_mass``. Each phase starts again from the pregrasp at rest.

    Cost (Pinocchio engine, dt 4 ms): about 0.3 s of compute per simulated second for the
    three-finger hand on the box; a full DexGraspBench run simulates 6 x 2.8 s.

    Args:
        scene: a scene with ``free_object=True``.
        grasp: a :class:`~pingrasp.HandGrasp` (from :meth:`~pingrasp.Scene.close_hand`), a
            :class:`~pingrasp.PlannedGrasp`, or a configuration (nq,) at which the hand touches
            the object (its pregrasp and squeeze then by :meth:`~pingrasp.Scene.grasp_stages`).
        protocol: ``"dexgraspbench"`` or ``"gravity"``.
        engine: ``"pinocchio"`` or ``"mujoco"`` (``pip install "pingrasp[mujoco]"``).
        settings: the :class:`HoldSettings` (default: DexGraspBench's numbers).
        object_rotation: the object's orientation in the world, ``lRo`` (3, 3), whose axes the
            pushes and gravity follow (default: the object stands as its file gives it; for
            DexGraspBench's data, the rotation of its ``obj_pose``).
        stop_early: stop at the first phase that fails (the verdict is then known).

    Raises:
        InvalidInputError: a fixed object, a configuration or closing that does not touch the
            object (a PlannedGrasp with its own stages runs as given), a bad setting.
        SimulationError: the contact solver did not converge, or a contact went deeper than
            ``max_step_penetration``: never reported as held.
    """
    if not isinstance(scene, Scene):
        raise InvalidTypeError("scene", "a pingrasp Scene", scene)
    if not scene.free_object:
        raise InvalidInputError(
            "simulate_hold needs a free object: load_scene(..., free_object=True)"
        )
    protocol = check_choice(protocol, "protocol", PROTOCOLS)
    engine = check_choice(engine, "engine", ENGINES)
    if settings is None:
        settings = HoldSettings()
    elif not isinstance(settings, HoldSettings):
        raise InvalidTypeError("settings", "a HoldSettings (HoldSettings(mu=0.3, ...))", settings)
    stop_early = check_bool(stop_early, "stop_early")
    lRo = (
        np.eye(3)
        if object_rotation is None
        else as_array(object_rotation, (3, 3), "object_rotation")
    )
    if np.abs(lRo.T @ lRo - np.eye(3)).max() > ROTATION_TOL or np.linalg.det(lRo) < 0:
        raise InvalidInputError("object_rotation must be a rotation matrix (R^T R = I, det R = 1)")
    sim = _make_engine(engine, scene, settings)
    pregrasp, q, squeeze = grasp_configurations(scene, grasp)
    explicit = isinstance(grasp, PlannedGrasp) and len(grasp.pregrasp_q) > 0
    touching = scene.contacts(q, on_penetration="report")
    # A planned grasp with its own three stages runs as given (one read from a file may touch
    # only at the squeeze, as DexGraspBench runs it); a closing or a bare q must touch.
    if not explicit and not touching.contacts and not touching.penetrating:
        raise InvalidInputError(
            "the grasp does not touch the object: no finger link is in contact at this "
            "configuration; close the hand first (Scene.close_hand)"
        )
    mass = float(sim.mass)
    # The world's axes in the hand's root frame: wRl = wRo oRl.
    wRl = scene.object_placement(q).rotation @ lRo.T
    gravity = wRl @ np.array([0.0, 0.0, -settings.gravity])
    zero = np.zeros(3)
    directions: list[np.ndarray | None] = [wRl @ d for d in HOLD_DIRECTIONS]
    names = list(PUSH_NAMES)
    if protocol == "gravity":
        directions = [None, *directions] if settings.push > 0 else [None]
        names = ["gravity", *names]
    depth = sim.penetration(pregrasp)
    base = dict(protocol=protocol, engine=engine, mass=mass, settings=settings)
    if depth > settings.max_penetration:
        return HoldResult(
            held=False,
            phases=(),
            reason=f"the pregrasp penetrates {depth:.3g} m, more than max_penetration = "
            f"{settings.max_penetration:g} m",
            max_translation=0.0,
            max_rotation=0.0,
            max_slip=0.0,
            pregrasp_penetration=depth,
            push=mass * settings.push,
            steps=0,
            **base,  # type: ignore[arg-type]
        )
    dt = settings.dt
    per_point = max(1, round(settings.approach_duration / settings.approach_points / dt))
    per_check = max(1, round(settings.check_interval / dt))
    checks = max(1, round(settings.push_duration / settings.check_interval))
    palms = _palm_path(scene, pregrasp, q, squeeze)
    # At the squeeze, the world's axes in the palm's frame there.
    wRs = np.eye(3) if palms is None else palms[2].rotation.T
    phases: list[HoldPhase] = []
    for name, direction in zip(names, directions, strict=False):
        sim.reset(pregrasp, None if palms is None else palms[0])
        for k, (start, end) in enumerate(((pregrasp, q), (q, squeeze))):
            for j in range(1, settings.approach_points + 1):
                if palms is not None:  # the palm moves first, as DexGraspBench's mocap does
                    sim.move_palm(_between(palms[k], palms[k + 1], j / settings.approach_points))
                sim.advance(
                    start + (end - start) * j / settings.approach_points, per_point, None, zero
                )
        trace = sim.trace()
        load_start = len(trace.poses) - 1
        palm_at_squeeze = bool(trace.palm) and trace.palm[-1] > PALM_LOAD_TOL
        load = wRs @ gravity if protocol == "gravity" else zero
        push = None if direction is None else settings.push * (wRs @ direction)
        measure = _measure(trace, protocol)
        reason = None
        for _ in range(checks):
            sim.advance(squeeze, per_check, push, load)
            moved, turned = measure()
            if moved >= settings.max_translation or turned >= settings.max_rotation:
                reason = f"the object moved {moved:.3g} m and turned {turned:.3g} deg"
                break
        if (
            reason is None
            and protocol == "gravity"
            and not palm_at_squeeze
            and trace.palm
            and trace.palm[-1] > 0.01 * mass * settings.gravity
        ):
            reason = "the object slid onto the palm: the fingers alone did not hold it"
        phases.append(_phase(trace, name, direction, reason, load_start, dt))
        if reason is not None and stop_early:
            break
    failed = [p for p in phases if not p.held]
    if failed:
        first = failed[0]
        which = "gravity" if first.direction is None else f"the push along {first.name}"
        reason = f"{which}: {first.reason}"
    else:
        reason = None
    return HoldResult(
        held=not failed and len(phases) == len(directions),
        phases=tuple(phases),
        reason=reason,
        max_translation=max(float(p.translation.max()) for p in phases),
        max_rotation=max(float(p.rotation.max()) for p in phases),
        max_slip=max(p.max_slip for p in phases),
        pregrasp_penetration=depth,
        push=mass * settings.push,
        steps=sum(p.steps for p in phases),
        **base,  # type: ignore[arg-type]
    )


def _palm_path(
    scene: Scene, pregrasp: np.ndarray, q: np.ndarray, squeeze: np.ndarray
) -> tuple[pin.SE3, pin.SE3, pin.SE3] | None:
    """The palm at the pregrasp, the grasp and the squeeze in the grasp's palm frame, ``gMp``
    (the object rests in the world while the palm moves: ``gMp = gMo pMo^{-1}``, from each
    configuration's object placement), or None when the three are the same pose."""
    gMo = scene.object_placement(q)
    palms = (
        gMo * scene.object_placement(pregrasp).inverse(),
        pin.SE3.Identity(),
        gMo * scene.object_placement(squeeze).inverse(),
    )
    if all(np.abs(p.homogeneous - np.eye(4)).max() <= PALM_POSE_TOL for p in palms):
        return None
    return palms


def _between(a: pin.SE3, b: pin.SE3, t: float) -> pin.SE3:
    """DexGraspBench's ``interplote_pose``: the position linear, the rotation by slerp."""
    rotation = a.rotation @ pin.exp3(t * pin.log3(a.rotation.T @ b.rotation))
    return pin.SE3(rotation, (1.0 - t) * a.translation + t * b.translation)


def _measure(trace: Trace, protocol: str) -> Callable[[], tuple[float, float]]:
    """The check: the object's displacement and rotation from its pose at the pregrasp."""
    start = pin.XYZQUATToSE3(trace.poses[0])

    def measure() -> tuple[float, float]:
        now = pin.XYZQUATToSE3(trace.poses[-1])
        moved = float(np.linalg.norm(now.translation - start.translation))
        turned = float(np.degrees(np.linalg.norm(pin.log3(start.rotation.T @ now.rotation))))
        return moved, turned

    return measure


def _phase(
    trace: Trace,
    name: str,
    direction: np.ndarray | None,
    reason: str | None,
    load_start: int,
    dt: float,
) -> HoldPhase:
    poses = np.array(trace.poses)
    start = pin.XYZQUATToSE3(poses[0])
    translation = np.linalg.norm(poses[:, :3] - start.translation, axis=1)
    rotation = np.array(
        [
            np.degrees(np.linalg.norm(pin.log3(start.rotation.T @ pin.XYZQUATToSE3(p).rotation)))
            for p in poses
        ]
    )
    steps = len(poses) - 1
    return HoldPhase(
        name=name,
        direction=None if direction is None else np.array(direction),
        held=reason is None,
        times=dt * np.arange(steps + 1),
        object_poses=poses,
        translation=translation,
        rotation=rotation,
        load_start=load_start,
        forces=tuple(trace.forces),
        points=tuple(trace.points),
        normal_force=np.array(trace.normal),
        slip=dict(trace.slip),
        steps=steps,
        reason=reason,
    )
