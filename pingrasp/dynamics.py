"""Constrained dynamics with Lagrange multipliers (seed problem 6; MLS ch. 6), checked against
Pinocchio.

**Sign convention.** The seed writes Lagrange's equations with constraints as (eq. 39)

.. math::

    M(q) \\ddot q + b(q, \\dot q) + A(q)^T \\lambda = \\Upsilon, \\qquad A(q) \\dot q = 0,

with :math:`b` the Coriolis, centrifugal and gravity terms and :math:`\\Gamma = A^T \\lambda` the
*constraint force* of eq. (38). With this sign, the force the constraint exerts on the system is
:math:`-\\Gamma`. Pinocchio writes :math:`M \\ddot q + b = \\tau + J^T \\lambda_{pin}`, so
:math:`\\lambda_{pin} = -\\lambda`. Differentiating the constraint gives
:math:`A \\ddot q + \\dot A \\dot q = 0`, and with it

.. math::

    \\lambda = (A M^{-1} A^T)^{-1} \\left(A M^{-1} (\\Upsilon - b) + \\dot A \\dot q\\right).

**Holonomic constraints.** For :math:`h(q) = 0`, :math:`A = \\partial h / \\partial q`, whose rows are
the normals of the surfaces :math:`h_i(q) = 0` (seed problem 6.1): :math:`\\Gamma = A^T \\lambda` is a
combination of those normals.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ._validation import as_array, check_positive
from .contact import basis_rows
from .errors import DynamicsError, InvalidInputError
from .grasp import grasp_map
from .scene import HandGrasp

__all__ = [
    "DynamicsError",
    "GraspDynamics",
    "HolonomicConstraint",
    "ParticleOnParabola",
    "Trajectory",
    "constrained_dynamics",
    "grasp_dynamics",
    "holding_torques",
    "pinocchio_constraint_dynamics",
    "pinocchio_contact_dynamics",
]


def _solve_kkt(
    M: np.ndarray, A: np.ndarray, rhs_q: np.ndarray, rhs_c: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    n, k = M.shape[0], A.shape[0]
    K = np.block([[M, A.T], [A, np.zeros((k, k))]])
    try:
        solution = np.linalg.solve(K, np.concatenate([rhs_q, rhs_c]))
    except np.linalg.LinAlgError as exc:
        raise DynamicsError(
            "the KKT matrix [[M, A^T], [A, 0]] is singular: the constraints are redundant or "
            "M is not positive definite"
        ) from exc
    return solution[:n], solution[n:]


def constrained_dynamics(
    M: np.ndarray,
    b: np.ndarray,
    A: np.ndarray,
    drift: np.ndarray,
    upsilon: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Accelerations and multipliers of :math:`M \\ddot q + b + A^T\\lambda = \\Upsilon`,
    :math:`A \\ddot q = -\\text{drift}` (the drift is :math:`\\dot A \\dot q`, plus any stabilisation).

    Args:
        M: mass matrix (n, n).
        b: Coriolis, centrifugal and gravity terms (n,).
        A: constraint matrix (k, n).
        drift: :math:`\\dot A \\dot q` (k,).
        upsilon: other external generalized forces (n,), zero by default.

    Returns:
        ``(qddot, lam)``: accelerations (n,) and multipliers (k,) in the seed's sign.
    """
    n = np.shape(M)[0]
    M = as_array(M, (n, n), "M")
    b = as_array(b, (n,), "b")
    A = as_array(np.atleast_2d(A), (None, n), "A")
    drift = as_array(np.atleast_1d(drift), (A.shape[0],), "drift")
    upsilon = np.zeros(n) if upsilon is None else as_array(upsilon, (n,), "upsilon")
    return _solve_kkt(M, A, upsilon - b, -drift)


@dataclass(frozen=True)
class HolonomicConstraint:
    """Constraints :math:`h(q) = 0` with their Jacobian :math:`A = \\partial h / \\partial q`.

    Attributes:
        h: q -> h(q), shape (k,).
        jacobian: q -> A(q), shape (k, n).
        drift: (q, qdot) -> :math:`\\dot A \\dot q`, shape (k,).
    """

    h: Callable[[np.ndarray], np.ndarray]
    jacobian: Callable[[np.ndarray], np.ndarray]
    drift: Callable[[np.ndarray, np.ndarray], np.ndarray]

    def force(self, q: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """:math:`\\Gamma = A(q)^T \\lambda`, a combination of the normals of the surfaces h_i = 0."""
        return np.atleast_2d(self.jacobian(q)).T @ np.atleast_1d(lam)


class ParticleOnParabola:
    """A particle of mass m sliding without friction on the parabola :math:`y = x^2` (seed 6.2-6.5).

    q = [x, y] [m], gravity g along -y. The unconstrained Lagrangian is (eq. 41)
    :math:`L = \\tfrac12 m (\\dot x^2 + \\dot y^2) - m g y`, the constraint :math:`h = y - x^2 = 0`,
    :math:`A(q) = [-2x, 1]` (eq. 42), :math:`\\dot A \\dot q = -2 \\dot x^2`, and the equations of
    motion (eq. 43) are

    .. math::

        m \\ddot x - 2 x \\lambda = \\Upsilon_x, \\qquad m \\ddot y + m g + \\lambda = \\Upsilon_y,

    so that, with :math:`\\ddot y = 2\\dot x^2 + 2 x \\ddot x` (problem 6.5),

    .. math::

        \\lambda = \\frac{\\Upsilon_y - 2 x \\Upsilon_x - m g - 2 m \\dot x^2}{1 + 4 x^2},
        \\qquad \\Gamma = A^T \\lambda = \\lambda \\begin{bmatrix} -2x \\\\ 1 \\end{bmatrix}.

    Args:
        mass: m [kg] (> 0).
        gravity: g [m/s^2] (>= 0).
    """

    def __init__(self, mass: float, gravity: float = 9.81) -> None:
        self.mass = check_positive(mass, "mass", "[kg]")
        gravity = float(as_array(gravity, (), "gravity"))
        if gravity < 0:
            raise InvalidInputError(f"gravity must be >= 0 [m/s^2], got {gravity!r}")
        self.gravity = gravity
        self.constraint = HolonomicConstraint(
            h=lambda q: np.array([q[1] - q[0] ** 2]),
            jacobian=self.A,
            drift=lambda q, qdot: np.array([-2.0 * qdot[0] ** 2]),
        )

    @staticmethod
    def _state(q, qdot=None):
        q = as_array(q, (2,), "q")
        return (q, None) if qdot is None else (q, as_array(qdot, (2,), "qdot"))

    def _upsilon(self, upsilon) -> np.ndarray:
        return np.zeros(2) if upsilon is None else as_array(upsilon, (2,), "upsilon")

    def A(self, q: np.ndarray) -> np.ndarray:
        """:math:`A(q) = [-2x, 1]`, shape (1, 2)."""
        q, _ = self._state(q)
        return np.array([[-2.0 * q[0], 1.0]])

    def lagrangian(self, q: np.ndarray, qdot: np.ndarray) -> float:
        """:math:`L = T - V` [J] (eq. 41)."""
        q, qdot = self._state(q, qdot)
        return 0.5 * self.mass * float(qdot @ qdot) - self.mass * self.gravity * q[1]

    def energy(self, q: np.ndarray, qdot: np.ndarray) -> float:
        """:math:`E = T + V` [J], conserved on the constraint when :math:`\\Upsilon = 0`."""
        q, qdot = self._state(q, qdot)
        return 0.5 * self.mass * float(qdot @ qdot) + self.mass * self.gravity * q[1]

    def multiplier(
        self, q: np.ndarray, qdot: np.ndarray, upsilon: np.ndarray | None = None
    ) -> float:
        """:math:`\\lambda` in closed form (problem 6.5), in the seed's sign (eq. 39) [N]."""
        q, qdot = self._state(q, qdot)
        ux, uy = self._upsilon(upsilon)
        x, xdot, m = q[0], qdot[0], self.mass
        return (uy - 2 * x * ux - m * self.gravity - 2 * m * xdot**2) / (1 + 4 * x**2)

    def constraint_force(
        self, q: np.ndarray, qdot: np.ndarray, upsilon: np.ndarray | None = None
    ) -> np.ndarray:
        """:math:`\\Gamma = A(q)^T \\lambda` (eq. 38), shape (2,) [N]."""
        return self.constraint.force(q, np.atleast_1d(self.multiplier(q, qdot, upsilon)))

    def accelerations(
        self, q: np.ndarray, qdot: np.ndarray, upsilon: np.ndarray | None = None
    ) -> np.ndarray:
        """:math:`\\ddot q` from the equations of motion with the closed-form multiplier [m/s^2]."""
        q, qdot = self._state(q, qdot)
        lam = self.multiplier(q, qdot, upsilon)
        force = (
            self._upsilon(upsilon) - np.array([0.0, self.mass * self.gravity]) - self.A(q)[0] * lam
        )
        return force / self.mass

    def pinocchio_model(self) -> pin.Model:
        """The unconstrained particle in Pinocchio: prismatic joints along x then y, mass on the
        second, gravity along -y. Its configuration is q = [x, y]."""
        model = pin.Model()
        model.name = "particle"
        jx = model.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "x")
        model.appendBodyToJoint(jx, pin.Inertia.Zero(), pin.SE3.Identity())
        jy = model.addJoint(jx, pin.JointModelPY(), pin.SE3.Identity(), "y")
        model.appendBodyToJoint(
            jy, pin.Inertia(self.mass, np.zeros(3), np.zeros((3, 3))), pin.SE3.Identity()
        )
        model.gravity = pin.Motion(np.array([0.0, -self.gravity, 0.0]), np.zeros(3))
        return model

    def simulate(
        self,
        q0: np.ndarray,
        qdot0: np.ndarray,
        duration: float,
        dt: float = 1e-3,
        stabilization: float = 20.0,
    ) -> Trajectory:
        """Integrate the constrained motion (RK4) with Baumgarte stabilisation.

        The accelerations solve :math:`A \\ddot q = -\\dot A \\dot q - 2\\alpha A\\dot q - \\alpha^2 h`
        with :math:`\\alpha` = ``stabilization`` [1/s], which pulls the drift of :math:`h` and
        :math:`A \\dot q` back to 0 instead of letting it grow.
        """
        duration = check_positive(duration, "duration", "[s]")
        dt = check_positive(dt, "dt", "[s]")
        alpha = float(as_array(stabilization, (), "stabilization"))
        q, qdot = self._state(q0, qdot0)
        M = self.mass * np.eye(2)
        b = np.array([0.0, self.mass * self.gravity])

        def derivative(state: np.ndarray) -> np.ndarray:
            position, velocity = state[:2], state[2:]
            A = self.A(position)
            drift = (
                self.constraint.drift(position, velocity)
                + 2 * alpha * (A @ velocity)
                + alpha**2 * self.constraint.h(position)
            )
            qddot, _ = _solve_kkt(M, A, -b, -drift)
            return np.concatenate([velocity, qddot])

        steps = round(duration / dt)
        states = np.empty((steps + 1, 4))
        states[0] = np.concatenate([q, qdot])
        for i in range(steps):
            s = states[i]
            k1 = derivative(s)
            k2 = derivative(s + 0.5 * dt * k1)
            k3 = derivative(s + 0.5 * dt * k2)
            k4 = derivative(s + dt * k3)
            states[i + 1] = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        times = dt * np.arange(steps + 1)
        drift = np.abs(states[:, 1] - states[:, 0] ** 2)
        energy = np.array([self.energy(s[:2], s[2:]) for s in states])
        return Trajectory(times, states[:, :2], states[:, 2:], drift, energy - energy[0])


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A simulated motion: times (N,) [s], q and qdot (N, n), constraint drift |h(q)| (N,) [m] and
    energy error E(t) - E(0) (N,) [J]."""

    times: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    constraint_drift: np.ndarray
    energy_error: np.ndarray


# --- Hand-object dynamics (MLS §6.2) ---------------------------------------------------------


@dataclass(frozen=True, eq=False)
class GraspDynamics:
    """Accelerations and contact forces of a grasped, free-floating object.

    Attributes:
        qddot: hand joint accelerations (nv_hand,) [rad/s^2].
        object_acceleration: the object's body acceleration :math:`\\dot V_o` in the object frame,
            :math:`[\\dot v; \\dot\\omega]` (6,) [m/s^2, rad/s^2].
        forces: contact forces f of the fingers on the object, stacked (contact coordinates) [N].
    """

    qddot: np.ndarray
    object_acceleration: np.ndarray
    forces: np.ndarray


def _contact_placements(scene, q, contacts):
    """For each contact: (link joint, link-joint placement, object joint, object-joint placement)
    of the contact frame (both coincide with wMc at q)."""
    model = scene.model
    state = scene.at(q)
    object_joint = model.frames[scene.frame_id(scene.object_frame)].parentJoint
    out = []
    for link_joint, contact in zip(contacts.joints, contacts.contacts, strict=True):
        wMc = state.wMo * contact.oMc
        out.append(
            (
                link_joint,
                state.data.oMi[link_joint].inverse() * wMc,
                object_joint,
                state.data.oMi[object_joint].inverse() * wMc,
            )
        )
    return out


def _check_grasp_state(scene, q, v, tau):
    if not scene.free_object:
        raise InvalidInputError(
            "grasp dynamics need a free-floating object: load_scene(..., free_object=True)"
        )
    model = scene.model
    q = as_array(q, (model.nq,), "q")
    v = as_array(v, (model.nv,), "v")
    tau = as_array(tau, (model.nv - 6,), "tau")
    return q, v, np.concatenate([tau, np.zeros(6)])


def grasp_dynamics(scene, q: np.ndarray, v: np.ndarray, tau: np.ndarray, contacts) -> GraspDynamics:
    """Solve the grasp's equations of motion and contact constraint as one KKT system (MLS §6.2).

    .. math::

        M_h \\ddot q + C_h = \\tau - J_h^T f, \\qquad M_o \\dot V_o + C_o = G f + F_{ext}, \\qquad
        J_h \\ddot q + \\dot J_h \\dot q = G^T \\dot V_o + \\dot G^T V_o,

    the last from differentiating the grasp constraint :math:`J_h \\dot q = G^T V_o` (the contacts
    stick). :math:`M`, :math:`C` and the gravity part of :math:`F_{ext}` come from Pinocchio
    (``crba``, ``nle``); :math:`J_h` from :meth:`~pingrasp.scene.Scene.hand_jacobian` and G from
    :func:`~pingrasp.grasp_map`; the velocity terms are the relative classical acceleration of the
    finger and object points at each contact.

    Args:
        scene: a scene with ``free_object=True``.
        q: configuration (nq,); v: velocity (nv,), the object's part its body twist.
        tau: hand joint torques (nv - 6,) [N m].
        contacts: :class:`~pingrasp.scene.SceneContacts` or :class:`~pingrasp.scene.HandGrasp`.
    """

    if isinstance(contacts, HandGrasp):
        contacts = contacts.scene_contacts
    q, v, tau_full = _check_grasp_state(scene, q, v, tau)
    model, data = scene.model, scene.model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    b = pin.nle(model, data, q, v)
    J_h = scene.hand_jacobian(q, contacts)
    G = grasp_map(contacts.contacts)
    J = J_h.copy()
    J[:, -6:] = -G.T
    # Velocity terms: relative classical acceleration of the two contact points, in contact frames.
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    drift = []

    for (jf, fMc, jo, oMc), contact in zip(
        _contact_placements(scene, q, contacts), contacts.contacts, strict=True
    ):
        relative = np.zeros(6)
        for joint, placement, sign in ((jf, fMc, 1.0), (jo, oMc, -1.0)):
            vel = placement.actInv(data.v[joint])
            acc = placement.actInv(data.a[joint])
            relative[:3] += sign * (acc.linear + np.cross(vel.angular, vel.linear))
            relative[3:] += sign * acc.angular
        drift.append(relative[list(basis_rows(contact.model))])
    a, f = _solve_kkt(M, J, tau_full - b, -np.concatenate(drift))
    return GraspDynamics(a[:-6], a[-6:], f)


def pinocchio_contact_dynamics(
    scene, q: np.ndarray, v: np.ndarray, tau: np.ndarray, contacts
) -> GraspDynamics:
    """The same motion from Pinocchio's ``constraintDynamics`` with a 3-D point contact
    (``RigidConstraintModel(CONTACT_3D, ..., LOCAL)``) between each touching link and the object.

    Pinocchio's ``contact_force`` is the force on the finger link (joint 1), so f is its opposite.
    Point contacts with friction only (Pinocchio's 3-D contact).
    """

    if isinstance(contacts, HandGrasp):
        contacts = contacts.scene_contacts
    q, v, tau_full = _check_grasp_state(scene, q, v, tau)
    if any(c.model.m != 3 for c in contacts.contacts):
        raise InvalidInputError("Pinocchio's 3-D contact models point contacts with friction only")
    model, data = scene.model, scene.model.createData()
    models = pin.StdVec_RigidConstraintModel()
    for jf, fMc, jo, oMc in _contact_placements(scene, q, contacts):
        models.append(
            pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, model, jf, fMc, jo, oMc, pin.LOCAL)
        )
    datas = pin.StdVec_RigidConstraintData()
    for constraint in models:
        datas.append(constraint.createData())
    pin.initConstraintDynamics(model, data, models, datas)
    a = pin.constraintDynamics(
        model, data, q, v, tau_full, models, datas, pin.ProximalSettings(1e-14, 0.0, 1)
    )
    forces = -np.concatenate([d.contact_force.linear for d in datas])
    return GraspDynamics(np.array(a[:-6]), np.array(a[-6:]), forces)


def pinocchio_constraint_dynamics(
    scene, q: np.ndarray, v: np.ndarray, tau: np.ndarray, contacts, *, tol: float = 1e-12
) -> GraspDynamics:
    """The same motion from Pinocchio 4's constraint API: a bilateral
    ``PointAnchorConstraintModel`` per contact, solved by ``ADMMConstraintSolver``.

    With :math:`J = J_{object} - J_{finger}` from the constraint models (contact frames), the
    Delassus matrix :math:`G = J M^{-1} J^T` and the drift :math:`\\gamma` that ``calc`` leaves in
    ``constraint_acceleration_error`` after kinematics at zero joint acceleration, ADMM finds the
    forces on the object with :math:`G f + J M^{-1}(\\tau - b) + \\gamma = 0`; then
    :math:`\\ddot q = M^{-1}(\\tau - b + J^T f)`.

    Where the contacts stick (:math:`J v = 0`, the case of a grasp) it equals
    :func:`grasp_dynamics` and :func:`pinocchio_contact_dynamics`. Where they slide, Pinocchio 4's
    anchor constraint differentiates the relative velocity in its own constraint frame, not as the
    relative classical acceleration of the legacy 3-D contact, and the velocity terms differ.

    Args:
        tol: the ADMM feasibility tolerance.

    Raises:
        DynamicsError: ADMM did not converge (its residuals are in the message).
    """

    if isinstance(contacts, HandGrasp):
        contacts = contacts.scene_contacts
    q, v, tau_full = _check_grasp_state(scene, q, v, tau)
    tol = check_positive(tol, "tol")
    model, data = scene.model, scene.model.createData()
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.computeJointJacobians(model, data, q)
    models, datas = pin.StdVec_ConstraintModel(), pin.StdVec_ConstraintData()
    rows, bias = [], []
    for jf, fMc, jo, oMc in _contact_placements(scene, q, contacts):
        constraint = pin.ConstraintModel(pin.PointAnchorConstraintModel(model, jf, fMc, jo, oMc))
        cdata = constraint.createData()
        constraint.calc(model, data, cdata)
        rows.append(constraint.jacobian(model, data, cdata))
        bias.append(np.array(cdata.extract().constraint_acceleration_error))
        models.append(constraint)
        datas.append(cdata)
    J = np.vstack(rows)
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    b = pin.nle(model, data, q, v)
    free = np.linalg.solve(M, tau_full - b)
    MinvJT = np.linalg.solve(M, J.T)
    G = J @ MinvJT
    settings = pin.ADMMSolverSettings()
    for name in (
        "absolute_feasibility_tol",
        "relative_feasibility_tol",
        "absolute_complementarity_tol",
        "relative_complementarity_tol",
    ):
        setattr(settings, name, tol)
    settings.max_iterations = 10_000
    result = pin.ADMMSolverResult()
    pin.ADMMConstraintSolver().solve(
        pin.DelassusOperatorDense(0.5 * (G + G.T)),
        J @ free + np.concatenate(bias),
        models,
        datas,
        settings,
        result,
    )
    if not result.converged:
        raise DynamicsError(
            f"Pinocchio's ADMM did not converge in {result.iterations} iterations (primal "
            f"residual {result.primal_feasibility:.3g}, dual {result.dual_feasibility:.3g}); "
            "loosen tol"
        )
    forces = np.array(result.retrieveConstraintImpulses())
    a = free + MinvJT @ forces
    return GraspDynamics(a[:-6], a[-6:], forces)


def holding_torques(scene, q: np.ndarray, contacts, forces: np.ndarray) -> np.ndarray:
    """The hand torques that hold a grasp still with contact forces f (static case of MLS §6.2).

    .. math::

        \\tau = C_h(q, 0) + J_h^T f,

    with :math:`C_h(q, 0)` the hand's gravity torques (Pinocchio's ``nle`` at zero velocity). With f
    balancing the object's weight (:func:`~pingrasp.optimal_contact_forces` of
    :meth:`~pingrasp.scene.Scene.gravity_wrench`), nothing accelerates.

    Returns:
        Shape (nv - 6,) for a free object (nv otherwise) [N m].
    """

    if isinstance(contacts, HandGrasp):
        contacts = contacts.scene_contacts
    model = scene.model
    q = as_array(q, (model.nq,), "q")
    hand = model.nv - (6 if scene.free_object else 0)
    J = scene.hand_jacobian(q, contacts)
    forces = as_array(forces, (J.shape[0],), "forces")
    gravity = pin.nle(model, model.createData(), q, np.zeros(model.nv))
    return (gravity + J.T @ forces)[:hand]
