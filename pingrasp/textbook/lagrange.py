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
import numpy.typing as npt
import pinocchio as pin

from .._kkt import solve_kkt
from .._validation import as_array, check_positive
from ..errors import InvalidInputError

__all__ = [
    "HolonomicConstraint",
    "ParticleOnParabola",
    "Trajectory",
    "constrained_dynamics",
]


def constrained_dynamics(
    M: npt.ArrayLike,
    b: npt.ArrayLike,
    A: npt.ArrayLike,
    drift: npt.ArrayLike,
    upsilon: npt.ArrayLike | None = None,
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
    return solve_kkt(M, A, upsilon - b, -drift)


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
    def _state(q: npt.ArrayLike, qdot: npt.ArrayLike = (0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
        return as_array(q, (2,), "q"), as_array(qdot, (2,), "qdot")

    def _upsilon(self, upsilon: npt.ArrayLike | None) -> np.ndarray:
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
            qddot, _ = solve_kkt(M, A, -b, -drift)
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
    """A simulated motion: times (N,) [s], q and qdot (N, n), constraint drift :math:`|h(q)|`
    (N,) [m] and energy error E(t) - E(0) (N,) [J]."""

    times: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    constraint_drift: np.ndarray
    energy_error: np.ndarray
