"""Seed problem 6 and grasp dynamics: closed forms, finite differences and Pinocchio's algorithms."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pingrasp as pg
from pingrasp.dynamics import (
    grasp_dynamics,
    holding_torques,
    pinocchio_constraint_dynamics,
    pinocchio_contact_dynamics,
)
from pingrasp.errors import DynamicsError
from pingrasp.textbook.lagrange import HolonomicConstraint, ParticleOnParabola, constrained_dynamics


def finite_jacobian(h, q, step=1e-7):
    return np.column_stack(
        [(h(q + step * e) - h(q - step * e)) / (2 * step) for e in np.eye(len(q))]
    )


def test_holonomic_constraint_force_is_a_combination_of_surface_normals():
    """Problem 6.1: for a point on a sphere and a plane, Gamma = A^T lambda lies in the span of
    the normals grad h_i, here computed by finite differences of h."""
    h = lambda q: np.array([q @ q - 1.0, q[2] - 0.3])  # noqa: E731
    constraint = HolonomicConstraint(
        h=h,
        jacobian=lambda q: np.array([2 * q, [0.0, 0.0, 1.0]]),
        drift=lambda q, qdot: np.array([2 * qdot @ qdot, 0.0]),
    )
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.normal(size=3)
        normals = finite_jacobian(h, q)
        np.testing.assert_allclose(constraint.jacobian(q), normals, atol=1e-6)
        gamma = constraint.force(q, rng.normal(size=2))
        coefficients, *_ = np.linalg.lstsq(normals.T, gamma, rcond=None)
        np.testing.assert_allclose(normals.T @ coefficients, gamma, atol=1e-9)


def test_parabola_closed_forms():
    particle = ParticleOnParabola(0.7)
    rng = np.random.default_rng(1)
    for _ in range(50):
        x, xdot = rng.uniform(-2, 2), rng.uniform(-3, 3)
        q, qdot = np.array([x, x * x]), np.array([xdot, 2 * x * xdot])
        # A(q) = dh/dq for h = y - x^2 (eq. 42), and A qdot = 0 on the constraint.
        np.testing.assert_allclose(
            particle.A(q), finite_jacobian(particle.constraint.h, q), atol=1e-6
        )
        assert particle.A(q) @ qdot == pytest.approx(0.0, abs=1e-12)
        # Eq. (43) with Upsilon = 0: lambda = -m (g + 2 xdot^2) / (1 + 4 x^2).
        lam = particle.multiplier(q, qdot)
        assert lam == pytest.approx(-0.7 * (9.81 + 2 * xdot**2) / (1 + 4 * x**2), rel=1e-14)
        np.testing.assert_allclose(
            particle.constraint_force(q, qdot), lam * np.array([-2 * x, 1.0])
        )
        # The equations of motion and the differentiated constraint hold with these accelerations.
        upsilon = rng.normal(size=2)
        qddot = particle.accelerations(q, qdot, upsilon)
        lam = particle.multiplier(q, qdot, upsilon)
        residual = 0.7 * qddot + np.array([0.0, 0.7 * 9.81]) + particle.A(q)[0] * lam - upsilon
        np.testing.assert_allclose(residual, 0.0, atol=1e-12)
        assert qddot[1] == pytest.approx(2 * xdot**2 + 2 * x * qddot[0], abs=1e-12)
        # The generic KKT solver gives the same.
        generic, generic_lam = constrained_dynamics(
            0.7 * np.eye(2), [0.0, 0.7 * 9.81], particle.A(q), [-2 * xdot**2], upsilon
        )
        np.testing.assert_allclose(generic, qddot, atol=1e-12)
        assert generic_lam[0] == pytest.approx(lam, abs=1e-12)


def test_parabola_against_pinocchio_forward_dynamics():
    """Pinocchio's constrained forward dynamics on two prismatic joints, with J = A and
    gamma = Adot qdot, gives the same accelerations and lambda_pin = -lambda, to 1e-9."""
    rng = np.random.default_rng(2)
    for mass in (0.1, 1.0, 7.5):
        particle = ParticleOnParabola(mass, gravity=9.81)
        model = particle.pinocchio_model()
        data = model.createData()
        for _ in range(100):
            x, xdot = rng.uniform(-3, 3), rng.uniform(-4, 4)
            q, qdot = np.array([x, x * x]), np.array([xdot, 2 * x * xdot])
            upsilon = rng.normal(size=2) * mass * 10
            gamma = particle.constraint.drift(q, qdot)
            a = pin.forwardDynamics(model, data, q, qdot, upsilon, particle.A(q), gamma, 0.0)
            scale = 1 + abs(particle.multiplier(q, qdot, upsilon))
            assert data.lambda_c[0] == pytest.approx(
                -particle.multiplier(q, qdot, upsilon), abs=1e-9 * scale
            )
            np.testing.assert_allclose(
                a, particle.accelerations(q, qdot, upsilon), atol=1e-9 * scale
            )


def test_parabola_simulation_keeps_the_constraint_and_the_energy():
    particle = ParticleOnParabola(0.5)
    trajectory = particle.simulate([1.0, 1.0], [0.0, 0.0], duration=5.0, dt=1e-3)
    assert trajectory.times[-1] == pytest.approx(5.0)
    # Bounds stated in the example: drift below 1e-8 m, energy error below 1e-6 J (E ~ 5 J).
    assert trajectory.constraint_drift.max() < 1e-8
    assert np.abs(trajectory.energy_error).max() < 1e-6
    # The particle oscillates between x = +1 and x = -1 (energy conservation, V = m g x^2).
    assert trajectory.q[:, 0].min() == pytest.approx(-1.0, abs=1e-3)


def test_dynamics_bad_input():
    with pytest.raises(pg.InvalidInputError):
        ParticleOnParabola(-1.0)
    with pytest.raises(pg.ShapeError):
        ParticleOnParabola(1.0).multiplier([0.0], [0.0, 0.0])
    with pytest.raises(DynamicsError):
        constrained_dynamics(
            np.eye(2), np.zeros(2), np.array([[1.0, 0.0], [2.0, 0.0]]), np.zeros(2)
        )
    with pytest.raises(pg.InvalidInputError, match="free-floating"):
        scene = pg.load_scene("sphere")
        grasp = scene.close_hand()
        grasp_dynamics(scene, grasp.q, np.zeros(8), np.zeros(8), grasp)


@pytest.fixture(scope="module", params=["sphere", "cylinder", "box"])
def held(request):
    scene = pg.load_scene(request.param, free_object=True)
    return scene, scene.close_hand()


def test_grasp_dynamics_equal_pinocchio_contact_dynamics(held):
    scene, grasp = held
    rng = np.random.default_rng(3)
    J = scene.hand_jacobian(grasp.q, grasp)
    J[:, -6:] = -pg.grasp_map(grasp.contacts).T
    for sticking in (True, False):
        for _ in range(5):
            v = 0.5 * rng.normal(size=scene.model.nv)
            if sticking:  # a velocity that keeps the contacts (J v = 0)
                v -= np.linalg.pinv(J) @ (J @ v)
            tau = 0.2 * rng.normal(size=scene.model.nv - 6)
            ours = grasp_dynamics(scene, grasp.q, v, tau, grasp)
            theirs = pinocchio_contact_dynamics(scene, grasp.q, v, tau, grasp)
            np.testing.assert_allclose(ours.forces, theirs.forces, atol=1e-8)
            np.testing.assert_allclose(ours.qddot, theirs.qddot, atol=1e-8)
            np.testing.assert_allclose(
                ours.object_acceleration, theirs.object_acceleration, atol=1e-8
            )


def test_pinocchio_4_constraint_api_agrees_where_the_contacts_stick(held):
    """Pinocchio 4's PointAnchorConstraintModel + ADMM, against our KKT solve and the legacy
    constraintDynamics, at velocities that keep the contacts (J v = 0)."""
    scene, grasp = held
    rng = np.random.default_rng(11)
    J = scene.hand_jacobian(grasp.q, grasp)
    J[:, -6:] = -pg.grasp_map(grasp.contacts).T
    for _ in range(4):
        v = 0.5 * rng.normal(size=scene.model.nv)
        v -= np.linalg.pinv(J) @ (J @ v)
        tau = 0.2 * rng.normal(size=scene.model.nv - 6)
        new = pinocchio_constraint_dynamics(scene, grasp.q, v, tau, grasp)
        for reference in (
            grasp_dynamics(scene, grasp.q, v, tau, grasp),
            pinocchio_contact_dynamics(scene, grasp.q, v, tau, grasp),
        ):
            np.testing.assert_allclose(new.forces, reference.forces, atol=1e-8)
            np.testing.assert_allclose(new.qddot, reference.qddot, atol=1e-8)
            np.testing.assert_allclose(
                new.object_acceleration, reference.object_acceleration, atol=1e-8
            )


def test_static_grasp_holds_the_object(held):
    """tau = C_h + J_h^T f* for the optimal forces against gravity: Pinocchio says nothing moves."""
    scene, grasp = held
    q = grasp.q
    weight = scene.gravity_wrench(q)
    hold = pg.optimal_contact_forces(grasp.contacts, weight)
    assert hold.feasible
    data = scene.model.createData()
    b = pin.nle(scene.model, data, q, np.zeros(scene.model.nv))
    np.testing.assert_allclose(b[-6:], -weight, atol=1e-12)  # Pinocchio's gravity = our wrench
    J = scene.hand_jacobian(q, grasp)
    tau = b[:-6] + J[:, :-6].T @ hold.forces
    np.testing.assert_allclose(holding_torques(scene, q, grasp, hold.forces), tau, atol=1e-12)
    result = pinocchio_contact_dynamics(scene, q, np.zeros(scene.model.nv), tau, grasp)
    np.testing.assert_allclose(result.qddot, 0.0, atol=1e-8)
    np.testing.assert_allclose(result.object_acceleration, 0.0, atol=1e-8)
    np.testing.assert_allclose(result.forces, hold.forces, atol=1e-8)
    for i, contact in enumerate(grasp.contacts):
        assert contact.contains(result.forces[3 * i : 3 * i + 3], tol=1e-7)  # solver accuracy
