"""Grasp quality: epsilon against brute-force facets and zonotope closed forms, singular values
against eigenvalues, optimal forces against scipy's SLSQP and their KKT conditions."""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given
from scipy.optimize import linprog, lsq_linear, minimize

import pingrasp as pg
from pingrasp.textbook.grasps import box_seven_contacts, circle_contacts, rectangle_contacts

from .grasps import planar, random_grasp, tilted_tripod
from .strategies import poses


def brute_force_inradius(points: np.ndarray) -> float:
    """min over supporting hyperplanes a^T x = 1 (through d of the points) of 1 / |a|."""
    n, d = points.shape
    best = np.inf
    for subset in itertools.combinations(range(n), d):
        X = points[list(subset)]
        if abs(np.linalg.det(X)) < 1e-12:
            continue
        a = np.linalg.solve(X, np.ones(d))
        if (points @ a <= 1 + 1e-9).all():
            best = min(best, 1.0 / np.linalg.norm(a))
    return best


def zonotope_inradius(generators: np.ndarray) -> float:
    """Inradius about 0 of sum_k [0, g_k] in R^3: facet normals are g_i x g_j."""
    best = np.inf
    for i, j in itertools.combinations(range(len(generators)), 2):
        normal = np.cross(generators[i], generators[j])
        if np.linalg.norm(normal) < 1e-12:
            continue
        for n in (normal, -normal):
            support = np.maximum(generators @ n, 0.0).sum()
            best = min(best, support / np.linalg.norm(n))
    return best


OFFSET_RECTANGLE = (
    [(-0.1, 0.025), (0.1, -0.025), (0.05, -0.05), (-0.05, 0.05)],
    [(1, 0), (-1, 0), (0, 1), (0, -1)],
)


def test_epsilon_l1_planar_matches_brute_force():
    contacts = planar(*OFFSET_RECTANGLE)
    for scale in (1.0, 10.0):
        result = pg.ferrari_canny(contacts, planar=True, torque_scale=scale)
        W = pg.primitive_wrenches(contacts, planar=True)
        W[2] *= scale
        assert result.epsilon == pytest.approx(brute_force_inradius(W.T), rel=1e-9)
        # The weakest direction is a facet normal: the hull reaches exactly epsilon along it.
        assert (W.T @ result.weakest_wrench).max() == pytest.approx(result.epsilon, rel=1e-9)


def test_epsilon_linf_planar_is_the_zonotope_inradius():
    contacts = planar(*OFFSET_RECTANGLE)
    W = pg.primitive_wrenches(contacts, planar=True)
    result = pg.ferrari_canny(contacts, planar=True, norm="Linf")  # the default torque scale
    W[2] *= result.torque_scale
    assert result.epsilon == pytest.approx(zonotope_inradius(W.T), rel=1e-9)
    assert result.epsilon >= pg.ferrari_canny(contacts, planar=True).epsilon


def test_epsilon_l1_spatial_matches_brute_force():
    contacts = tilted_tripod(0.1, 0.6)
    result = pg.ferrari_canny(contacts, cone="pyramid", cone_edges=4, torque_scale=20.0)
    W = pg.primitive_wrenches(contacts, cone_edges=4)
    W[3:] *= 20.0
    assert result.epsilon > 0
    assert result.epsilon == pytest.approx(brute_force_inradius(W.T), rel=1e-9)


def test_epsilon_l1_random_grasps_against_radial_lps():
    """For random force-closure grasps: the ball of radius epsilon is inside the hull (checked by
    linprog along random directions) and the hull's support along the weakest direction is epsilon."""
    rng = np.random.default_rng(9)
    checked = 0
    for _ in range(30):
        contacts = random_grasp(rng, 4, "point_friction")
        result = pg.ferrari_canny(contacts, cone="pyramid", torque_scale=20.0)
        if result.epsilon == 0:
            assert not pg.force_closure(contacts, cone="pyramid").is_force_closure
            continue
        checked += 1
        W = pg.primitive_wrenches(contacts)
        W[3:] *= 20.0
        assert (W.T @ result.weakest_wrench).max() == pytest.approx(result.epsilon, rel=1e-9)
        for u in rng.normal(size=(5, 6)):
            u *= 0.999 * result.epsilon / np.linalg.norm(u)
            k = W.shape[1]
            # u = W a with a >= 0, sum a <= 1: inside the L1 grasp wrench space.
            lp = linprog(
                np.zeros(k),
                A_eq=W,
                b_eq=u,
                A_ub=np.ones((1, k)),
                b_ub=[1.0],
                bounds=[(0, None)] * k,
                method="highs",
            )
            assert lp.status == 0
    assert checked >= 5


@given(poses)
def test_epsilon_is_invariant_under_rotating_the_object_frame(aMo):
    contacts = tilted_tripod(0.05, 0.5)
    rotation = pin.SE3(aMo.rotation, np.zeros(3))
    rotated = [pg.Contact(rotation * c.oMc, c.contact_model, c.mu) for c in contacts]
    a = pg.ferrari_canny(contacts, cone="pyramid", torque_scale=20.0).epsilon
    b = pg.ferrari_canny(rotated, cone="pyramid", torque_scale=20.0).epsilon
    assert a == pytest.approx(b, rel=1e-7)


@pytest.mark.parametrize(
    "contacts",
    [
        circle_contacts(0.05, [0.0]),  # one contact
        rectangle_contacts(0.1, ("left", "right"), contact_model="frictionless"),  # rank deficient
        circle_contacts(0.05, [0.0, 2.0, 4.0]),  # frictionless disc: coplanar wrenches
        tilted_tripod(0.0, 0.0),  # no friction: the tripod cannot hold a torque
    ],
)
def test_degenerate_grasps_have_zero_epsilon_without_qhull_errors(contacts):
    for norm in ("L1", "Linf"):
        result = pg.ferrari_canny(contacts, norm=norm)
        assert result.epsilon == 0.0 and result.num_facets == 0
        assert np.linalg.norm(result.weakest_wrench) == pytest.approx(1.0)


def test_seven_finger_box_epsilon_is_positive():
    contacts = box_seven_contacts()
    result = pg.ferrari_canny(contacts)  # the default rule: 1 / max |p|
    scale = result.torque_scale
    assert scale == pytest.approx(1.0 / np.linalg.norm([0.1, 0.025, 0.015]))
    eps = result.epsilon
    W = pg.primitive_wrenches(contacts)
    W[3:] *= scale
    assert eps == pytest.approx(brute_force_inradius(W.T), rel=1e-9)


def test_singular_values_match_eigenvalues_of_g_gt():
    rng = np.random.default_rng(2)
    for n in (2, 3, 5):
        contacts = random_grasp(rng, n, "point_friction")
        G = pg.grasp_map(contacts)
        G[3:] *= 7.0
        eigenvalues = np.linalg.eigvalsh(G @ G.T)
        # eigvalsh is exact to rounding of the largest eigenvalue, so compare squares: the square
        # root of a rounding-level eigenvalue (n = 2: G has rank 5) is 1e-8, not 0.
        assert pg.min_singular_value(contacts, torque_scale=7.0) ** 2 == pytest.approx(
            max(eigenvalues[0], 0.0), abs=1e-13 * eigenvalues[-1]
        )
        assert pg.isotropy(contacts, torque_scale=7.0) ** 2 == pytest.approx(
            max(eigenvalues[0], 0.0) / eigenvalues[-1], abs=1e-13
        )
    # Rank deficient: fewer columns than rows.
    assert pg.min_singular_value(circle_contacts(0.05, [0.0, 1.0])) == 0.0
    assert pg.isotropy(circle_contacts(0.05, [0.0, 1.0])) == 0.0


def test_quality_bad_input():
    contacts = tilted_tripod(0.0, 0.5)
    with pytest.raises(pg.InvalidInputError):
        pg.ferrari_canny(contacts, norm="L2")
    with pytest.raises(pg.InvalidInputError):
        pg.ferrari_canny(contacts, torque_scale=0.0)
    with pytest.raises(pg.NonFiniteError):
        pg.ferrari_canny(contacts, torque_scale=float("nan"))
    with pytest.raises(pg.InvalidInputError, match="object_radius"):
        pg.ferrari_canny([pg.Contact(pin.SE3.Identity(), "frictionless", 0.0)])


# --- Optimal contact forces.


def slsqp_forces(G, C, F):
    m = G.shape[1]
    result = minimize(
        lambda f: 0.5 * f @ f,
        np.zeros(m),
        jac=lambda f: f,
        constraints=[
            {"type": "eq", "fun": lambda f: G @ f + F, "jac": lambda f: G},
            {"type": "ineq", "fun": lambda f: C @ f, "jac": lambda f: C},
        ],
        method="SLSQP",
        options={"ftol": 1e-12, "maxiter": 500},
    )
    assert result.success, result.message
    return result.x


def gravity(mass: float) -> np.ndarray:
    return np.array([0.0, 0.0, -9.81 * mass, 0.0, 0.0, 0.0])


@pytest.mark.parametrize("contact_model", ["point_friction", "soft_finger"])
def test_optimal_forces_hold_the_object_and_match_slsqp(contact_model):
    contacts = [pg.Contact(c.oMc, contact_model, c.mu, 0.005) for c in tilted_tripod(0.0, 0.8)]
    F = gravity(0.3)
    result = pg.optimal_contact_forces(contacts, F)
    assert result.feasible and result.certificate is None
    G = pg.grasp_map(contacts)
    np.testing.assert_allclose(G @ result.forces, -F, atol=1e-7)
    for i, c in enumerate(contacts):
        assert c.contains(result.forces[i * c.m : (i + 1) * c.m], tol=1e-7)
    C = pg.analysis._force_qp.block_halfspaces(contacts, 8, False)
    reference = slsqp_forces(G, C, F)
    assert result.norm == pytest.approx(np.linalg.norm(reference), rel=1e-5)
    np.testing.assert_allclose(result.forces, reference, atol=1e-5)
    # KKT of min 1/2 |f|^2 s.t. G f = -F, C f >= 0: f = G^T y + C^T z with z >= 0 and z = 0 off the
    # active constraints. Find such multipliers with a bounded least-squares solve (scipy).
    f = result.forces
    assert (C @ f).min() >= -1e-7
    active = np.flatnonzero(C @ f < 1e-7)
    basis = np.hstack([G.T, C[active].T])
    bounds = ([-np.inf] * G.shape[0] + [0.0] * len(active), [np.inf] * basis.shape[1])
    multipliers = lsq_linear(basis, f, bounds=bounds)
    assert np.linalg.norm(basis @ multipliers.x - f) < 1e-6


def test_optimal_forces_frictionless_tripod_cannot_hold_gravity():
    # Frictionless fingers on the equator push horizontally: nothing can hold the weight.
    contacts = [pg.Contact(c.oMc, "frictionless", 0.0) for c in tilted_tripod(0.0, 0.0)]
    F = gravity(0.3)
    result = pg.optimal_contact_forces(contacts, F)
    assert not result.feasible
    u = result.certificate
    W = pg.primitive_wrenches(contacts)
    assert (W.T @ u).min() >= -1e-9  # no admissible force pushes against u ...
    assert u @ F == pytest.approx(result.residual, rel=1e-6)  # ... yet F has a part along u
    assert result.residual == pytest.approx(9.81 * 0.3, rel=1e-6)  # all of the weight


def test_optimal_forces_planar_and_bad_input():
    contacts = planar(*OFFSET_RECTANGLE)
    result = pg.optimal_contact_forces(contacts, [0.0, -2.0, 0.0], planar=True)
    assert result.feasible
    np.testing.assert_allclose(
        pg.planar_grasp_map(contacts) @ result.forces, [0.0, 2.0, 0.0], atol=1e-7
    )
    assert (result.forces >= -1e-9).all()
    with pytest.raises(pg.ShapeError):
        pg.optimal_contact_forces(contacts, np.zeros(6), planar=True)
    with pytest.raises(pg.NonFiniteError):
        pg.optimal_contact_forces(contacts, [0.0, np.nan, 0.0], planar=True)


def test_hull_epsilon_fast_path_equals_qhull_with_merging():
    # hull_epsilon runs the expanding polytope, and its qhull fallback in 6-D first runs qhull
    # without pre-merging (Q0) and checks every facet: both must equal default qhull's (Qx
    # merging) to 1e-9 on random and on degenerate sets.
    from scipy.spatial import ConvexHull

    from pingrasp.analysis._hull import _qhull_epsilon
    from pingrasp.analysis.quality import hull_epsilon

    rng = np.random.default_rng(9)
    checked = 0
    for trial in range(60):
        contacts = (
            random_grasp(rng, 4, "point_friction")
            if trial % 3
            else pg.textbook.grasps.box_seven_contacts()
            + random_grasp(rng, 1, "point_friction", mu=0.3)
        )
        if not pg.force_closure(contacts).is_force_closure:
            continue
        W = pg.primitive_wrenches(contacts)
        W[3:] *= 20.0
        expected = (-ConvexHull(np.unique(W.T, axis=0)).equations[:, -1]).min()
        assert hull_epsilon(W.T)[0] == pytest.approx(expected, rel=1e-9)
        assert _qhull_epsilon(W.T)[0] == pytest.approx(expected, rel=1e-9)
        checked += 1
    assert checked > 20


def test_block_diag_equals_scipys():
    import scipy.linalg

    from pingrasp.analysis._force_qp import block_diag

    rng = np.random.default_rng(1)
    blocks = [rng.normal(size=shape) for shape in ((8, 3), (1, 1), (10, 4), (2, 3))]
    np.testing.assert_array_equal(block_diag(blocks), scipy.linalg.block_diag(*blocks))
    same = [blocks[0]] * 3
    np.testing.assert_array_equal(block_diag(same), scipy.linalg.block_diag(*same))


def test_the_force_qp_is_solved_again_in_full_when_its_short_solve_stops(monkeypatch):
    """proxsuite first gets FORCE_QP_ITERATIONS; when that is not enough and the certificate QP
    finds the wrench in reach, the QP is solved again with the full settings, not given up."""
    import pingrasp.analysis._force_qp as force_qp

    contacts = tilted_tripod(0.2, 0.5)
    wrench = np.array([0.3, -0.2, -2.0, 0.01, 0.02, 0.0])
    reference = pg.optimal_contact_forces(contacts, wrench, solver="kernel")
    monkeypatch.setattr(force_qp, "FORCE_QP_ITERATIONS", 1)
    again = pg.optimal_contact_forces(contacts, wrench, solver="proxsuite")
    assert again.feasible and again.solver_status == "PROXQP_SOLVED"
    np.testing.assert_allclose(again.forces, reference.forces, atol=1e-6)
