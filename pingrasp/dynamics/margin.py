"""A holding margin that knows the hand: how many times each test push a grasp can resist.

For a disturbance wrench :math:`w_d` on the object (a push of :math:`m\\,a\\,u_d` at its centre of
mass, :math:`u_d` one of DexGraspBench's six world directions), the margin along it is the LP

.. math::

    s_d = \\max_{f,\\,s} \\; s \\quad \\text{s.t.} \\quad G f + s\\,w_d = 0, \\quad
    f_i \\in \\mathcal{P}_i, \\quad |J_h^T f| \\le \\tau_{max}, \\quad 0 \\le s \\le s_{max}

with :math:`G` the grasp map, :math:`\\mathcal{P}_i` the friction pyramid of contact i (inscribed
in its cone, ``cone_edges`` edges), :math:`J_h` the hand Jacobian (the contact forces' joint
torques are :math:`J_h^T f`) and :math:`\\tau_{max}` what each joint can apply: by default the
torque its position controller reaches at the squeeze (the hold test's PD gains times the joint's
travel from the grasp to the squeeze, at least ``deflection``), or the URDF's effort limits. The
margin is :math:`\\min_d s_d`, with the direction that limits it: at least 1 means forces inside
the pyramids and within the hand's torques resist every push. This is the quantity the field's
hold test probes (close to BODex's lower-level QP); it is solved by HiGHS (scipy's ``linprog``)
and checked against Clarabel in the tests.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .._validation import as_array, check_choice, check_edge_count, check_positive
from ..core.grasp import grasp_map
from ..errors import InvalidInputError, InvalidTypeError, SolverError
from ..planning.planner import PlannedGrasp
from ..scene.scene import HandGrasp, Scene
from ._engine import hand_gains, object_model
from .hold import HOLD_DIRECTIONS, PUSH_NAMES, HoldSettings, grasp_configurations

__all__ = ["TORQUE_LIMITS", "HoldMargin", "hold_margin"]

#: Where the joints' torque limits come from.
TORQUE_LIMITS = ("squeeze", "effort")

#: The largest margin reported: a grasp that resists 1000 pushes resists them all.
MAX_MARGIN = 1000.0


@dataclass(frozen=True)
class HoldMargin:
    """The result of :func:`hold_margin`.

    Attributes:
        margin: :math:`\\min_d s_d` [-] (0 when some push cannot be resisted at all).
        limiting: the name of the direction that limits it (``"-x"``, ...).
        per_direction: :math:`s_d` for each direction, in order [-].
        directions: the disturbance directions, in the world frame (k, 3).
        torque_limits: :math:`\\tau_{max}` per hand velocity coordinate [N m or N].
        forces: the contact forces at the limiting direction's optimum (contact frames) [N].
        contacts: how many contacts the grasp has.
    """

    margin: float
    limiting: str
    per_direction: np.ndarray
    directions: np.ndarray
    torque_limits: np.ndarray
    forces: np.ndarray
    contacts: int


def _pyramid_rows(mu: float, edges: int) -> np.ndarray:
    """Rows A with A f <= 0 for f = (f_x, f_y, f_z) inside the pyramid inscribed in the cone."""
    angles = 2 * np.pi * (np.arange(edges) + 0.5) / edges
    apothem = mu * np.cos(np.pi / edges)  # the facets' distance, per unit f_z
    return np.column_stack([np.cos(angles), np.sin(angles), -apothem * np.ones(edges)])


def hold_margin(
    scene: Scene,
    grasp: HandGrasp | PlannedGrasp | npt.ArrayLike,
    *,
    directions: object = None,
    settings: HoldSettings | None = None,
    torque_limits: str | object = "squeeze",
    deflection: float = 0.05,
    cone_edges: int = 8,
) -> HoldMargin:
    """How many times each test push the grasp can resist (see the module docstring).

    Args:
        scene: the scene (its object free).
        grasp: a :class:`~pingrasp.HandGrasp`, a :class:`~pingrasp.PlannedGrasp`, or a q.
        directions: unit push directions in the world frame (k, 3); default DexGraspBench's six.
        settings: the hold test's settings: the push per unit mass ``push`` [m/s^2], the
            object's mass, the friction ``mu`` and the PD gains (default :class:`HoldSettings`).
        torque_limits: ``"squeeze"`` (the PD torque at the squeeze), ``"effort"`` (the URDF's
            effort limits) or one limit per hand velocity coordinate [N m or N].
        deflection: with ``"squeeze"``, the least travel credited to a joint [rad or m]: a joint
            held in place (a spread) resists with the PD torque of this deflection.
        cone_edges: edges of the inscribed friction pyramids.

    Raises:
        InvalidInputError: bad settings, a fixed object, a grasp with no contacts.
        SolverError: HiGHS did not solve an LP.
    """
    from scipy.optimize import linprog

    settings = HoldSettings() if settings is None else settings
    if not isinstance(settings, HoldSettings):
        raise InvalidTypeError("settings", "a HoldSettings", settings)
    if not scene.free_object:
        raise InvalidInputError("hold_margin needs a free object: load_scene(free_object=True)")
    edges = check_edge_count(cone_edges)
    deflection = check_positive(deflection, "deflection", "[rad or m]")
    if directions is None:
        u = np.array(HOLD_DIRECTIONS)
        names = list(PUSH_NAMES)
    else:
        u = as_array(directions, (None, 3), "directions")
        norms = np.linalg.norm(u, axis=1)
        if len(u) == 0 or np.any(norms == 0.0):
            raise InvalidInputError("directions must be one or more non-zero 3-vectors")
        u = u / norms[:, None]
        names = [f"d{k}" for k in range(len(u))]
    _, q, squeeze = grasp_configurations(scene, grasp)
    state = scene.at(q)
    found = state.contacts(mu=settings.mu, tol=2e-3, on_penetration="report")
    if not found.contacts:
        raise InvalidInputError("the grasp has no contacts: nothing can resist a push")
    contacts = found.contacts  # point contacts with friction at settings.mu
    G = grasp_map(contacts)
    n = len(contacts)
    J = state.hand_jacobian(found)
    model, _, mass = object_model(scene, settings.object_mass)
    nh = model.nv - 6
    J = J[:, :nh]
    if isinstance(torque_limits, str):
        source = check_choice(torque_limits, "torque_limits", TORQUE_LIMITS)
        if source == "effort":
            tau = np.array(model.effortLimit[:nh], dtype=float)
        else:
            kp, _ = hand_gains(model, nh, settings)
            travel = np.abs(np.asarray(squeeze[:nh]) - np.asarray(q[:nh]))
            tau = kp[:nh] * np.maximum(travel, deflection)
    else:
        tau = as_array(torque_limits, (nh,), "torque_limits")
    if np.any(tau < 0.0) or not np.all(np.isfinite(tau)):
        raise InvalidInputError(f"torque limits must be finite and >= 0, got {tau.tolist()}")
    # Variables x = (f_1 .. f_n, s); maximise s.
    cone = _pyramid_rows(settings.mu, edges)
    A_ub = np.zeros((n * edges + 2 * nh, 3 * n + 1))
    for i in range(n):
        A_ub[i * edges : (i + 1) * edges, 3 * i : 3 * i + 3] = cone
    A_ub[n * edges : n * edges + nh, : 3 * n] = J.T
    A_ub[n * edges + nh :, : 3 * n] = -J.T
    b_ub = np.concatenate([np.zeros(n * edges), tau, tau])
    bounds = [(None, None), (None, None), (0.0, None)] * n + [(0.0, MAX_MARGIN)]
    rotation = state.wMo.rotation
    com = np.array(scene.object_inertia.lever)
    margins, forces = np.zeros(len(u)), []
    for k, direction in enumerate(u):
        push = rotation.T @ (mass * settings.push * direction)  # in the object frame
        wrench = np.concatenate([push, np.cross(com, push)])
        A_eq = np.column_stack([G, wrench])
        cost = np.zeros(3 * n + 1)
        cost[-1] = -1.0
        result = linprog(
            cost, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=np.zeros(6), bounds=bounds, method="highs"
        )
        if result.status != 0:
            raise SolverError(
                "holding-margin LP",
                f"HIGHS_{result.status}: {result.message}",
                int(getattr(result, "nit", 0)),
                float("nan"),
                float("nan"),
                {"c": cost, "A_ub": A_ub, "b_ub": b_ub, "A_eq": A_eq},
            )
        margins[k] = float(result.x[-1])
        forces.append(result.x[:-1].reshape(n, 3))
    worst = int(np.argmin(margins))
    return HoldMargin(
        margin=float(margins[worst]),
        limiting=names[worst],
        per_direction=margins,
        directions=u,
        torque_limits=tau,
        forces=forces[worst],
        contacts=n,
    )
