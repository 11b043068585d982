"""Force closure and positive span (seed problem 4), each verdict checked by a second method.

The second method is scipy's HiGHS ``linprog`` on the primal LP (max t s.t. W a = 0, 1^T a = 1,
a >= t), written here from the definition, plus closed-form verdicts argued in comments.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import linprog

import pingrasp as pg
from pingrasp.textbook.grasps import box_seven_contacts, circle_contacts, rectangle_contacts

from .grasps import planar, random_grasp, tilted_tripod
from .strategies import poses


def linprog_margin(W: np.ndarray) -> float:
    """k t* of max t s.t. W a = 0, sum a = 1, a >= t (HiGHS); -inf when infeasible."""
    d, k = W.shape
    c = np.zeros(k + 1)
    c[k] = -1.0
    A_eq = np.vstack([np.hstack([W, np.zeros((d, 1))]), np.r_[np.ones(k), 0.0]])
    b_eq = np.r_[np.zeros(d), 1.0]
    A_ub = np.hstack([-np.eye(k), np.ones((k, 1))])
    result = linprog(
        c,
        A_ub=A_ub,
        b_ub=np.zeros(k),
        A_eq=A_eq,
        b_eq=b_eq,
        bounds=[(None, None)] * (k + 1),
        method="highs",
    )
    if result.status == 2:
        return -np.inf
    assert result.status == 0, result.message
    return -k * result.fun


def linprog_closure(W: np.ndarray) -> bool:
    """Force closure by the definition: full rank and a strictly positive null vector."""
    return np.linalg.matrix_rank(W, tol=1e-9) == W.shape[0] and linprog_margin(W) > 1e-6


def balanceable(W: np.ndarray, wrench: np.ndarray) -> bool:
    """Whether some a >= 0 has W a = -wrench (linprog feasibility)."""
    k = W.shape[1]
    result = linprog(np.zeros(k), A_eq=W, b_eq=-wrench, bounds=[(0, None)] * k, method="highs")
    return result.status == 0


def assert_strictly_inside(contacts: list[pg.Contact], forces: np.ndarray) -> None:
    start = 0
    for c in contacts:
        f = forces[start : start + c.m]
        start += c.m
        normal = f[0] if c.contact_model is pg.ContactModel.FRICTIONLESS else f[2]
        assert normal > 0
        if c.contact_model is not pg.ContactModel.FRICTIONLESS:
            assert np.hypot(f[0], f[1]) < c.mu * normal
        if c.contact_model is pg.ContactModel.SOFT_FINGER:
            assert abs(f[3]) < c.torsion_mu * normal


@pytest.mark.parametrize("contact_model", ["frictionless", "point_friction", "soft_finger"])
def test_verdicts_and_margins_match_linprog(contact_model):
    rng = np.random.default_rng(42)
    verdicts = []
    for _ in range(60):
        contacts = random_grasp(rng, int(rng.integers(2, 9)), contact_model)
        result = pg.force_closure(contacts, cone="pyramid")
        W = pg.primitive_wrenches(contacts)
        verdicts.append(result.is_force_closure)
        assert result.is_force_closure == linprog_closure(W), result
        G = pg.grasp_map(contacts)
        if result.is_force_closure:
            assert result.margin == pytest.approx(linprog_margin(W), abs=1e-6)
            assert 0 < result.margin <= 1
            # The witness: an internal force, strictly inside the cones, total normal force 1 N.
            np.testing.assert_allclose(G @ result.internal_forces, 0.0, atol=1e-7)
            assert_strictly_inside(contacts, result.internal_forces)
            assert result.unresisted_wrench is None
        else:
            assert result.margin == 0.0 and result.internal_forces is None
            u = result.unresisted_wrench
            assert np.linalg.norm(u) == pytest.approx(1.0)
            # The certificate holds, and a second method agrees that u cannot be balanced.
            assert (W.T @ u).min() >= -1e-7
            if result.status in ("not_force_closure", "degenerate"):
                assert not balanceable(W, u)
    assert any(verdicts) or contact_model == "frictionless"
    assert not all(verdicts)


def test_positive_span_problem_4_4():
    """k vectors positively span R^n only if k >= n + 1; n + 1 can (the simplex), n cannot."""
    rng = np.random.default_rng(0)
    for n in (2, 3, 6):
        basis = rng.normal(size=(n, n))
        simplex = np.vstack([basis, -basis.sum(axis=0, keepdims=True) * rng.uniform(0.5, 2.0)])
        assert pg.positively_spans(simplex)
        assert not pg.positively_spans(basis)
        assert not pg.positively_spans(simplex[:-1])
        both = np.vstack([basis, -basis])
        assert pg.positively_spans(both)
    # A non-positive combination closing the simplex breaks it (the hint of problem 4.4).
    assert not pg.positively_spans(np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]))
    with pytest.raises(pg.ShapeError):
        pg.positively_spans(np.zeros(3))


def test_six_frictionless_contacts_are_never_enough():
    """Problem 4.4: six frictionless wrenches cannot positively span R^6; seven can."""
    rng = np.random.default_rng(7)
    for _ in range(50):
        contacts = random_grasp(rng, 6, "frictionless")
        result = pg.force_closure(contacts)
        assert not result.is_force_closure and result.status == "degenerate"
        assert linprog_margin(pg.primitive_wrenches(contacts)) < 1e-9
    seven = box_seven_contacts()
    result = pg.force_closure(seven)
    assert result.is_force_closure
    assert result.margin == pytest.approx(linprog_margin(pg.primitive_wrenches(seven)), abs=1e-6)
    # Removing any one of the seven breaks closure.
    for i in range(7):
        assert not pg.force_closure(seven[:i] + seven[i + 1 :]).is_force_closure


# --- Problem 4.1: a gallery of planar frictionless grasps (the seed's figure is missing).


L = 0.1  # the rectangle is 2L x L


def test_gallery_rectangle_side_centres_cannot_resist_a_torque():
    # Every normal passes through the centre: no contact force has a moment about z, so a pure
    # torque tau_z is unresisted (the planar wrenches span only the force plane).
    result = pg.force_closure(
        rectangle_contacts(
            L, ("left", "top", "right", "bottom"), contact_model="frictionless", mu=0.0
        ),
        planar=True,
    )
    assert not result.is_force_closure and result.status == "degenerate"
    np.testing.assert_allclose(np.abs(result.unresisted_wrench), [0, 0, 1], atol=1e-12)


def test_gallery_rectangle_two_opposite_fingers_cannot_resist_sideways_pull():
    # Left and right fingers push along x only: a force along y (and any torque) is unresisted.
    result = pg.force_closure(
        rectangle_contacts(L, ("left", "right"), contact_model="frictionless"), planar=True
    )
    assert not result.is_force_closure
    u = result.unresisted_wrench
    W = pg.primitive_wrenches(
        rectangle_contacts(L, ("left", "right"), contact_model="frictionless"), planar=True
    )
    assert abs(u[0]) < 1e-12 and not balanceable(W, u)


def test_gallery_rectangle_three_fingers_are_too_few_in_the_plane():
    # The planar wrench space is R^3, so frictionless closure needs 4 fingers (problem 4.4, n = 3).
    for sides in (("left", "top", "right"), ("left", "bottom", "top")):
        contacts = rectangle_contacts(L, sides, contact_model="frictionless")
        assert not pg.force_closure(contacts, planar=True).is_force_closure


def test_gallery_rectangle_offset_fingers_are_force_closure():
    # Left finger high and right finger low make moments -L/4 each; bottom finger right and top
    # finger left make +L/2 each. With w1..w4 the planar wrenches, w1 + w2 + (w3 + w4)/2 = 0 and
    # w1, w2, w3 are independent, so they positively span R^3: force closure.
    contacts = planar(
        [(-2 * L / 2, L / 4), (2 * L / 2, -L / 4), (L / 2, -L / 2), (-L / 2, L / 2)],
        [(1, 0), (-1, 0), (0, 1), (0, -1)],
    )
    W = pg.primitive_wrenches(contacts, planar=True)
    np.testing.assert_allclose(W[:, 0] + W[:, 1] + (W[:, 2] + W[:, 3]) / 2, 0.0, atol=1e-15)
    result = pg.force_closure(contacts, planar=True)
    assert result.is_force_closure
    assert result.margin == pytest.approx(linprog_margin(W), abs=1e-6)
    np.testing.assert_allclose(
        result.internal_forces / result.internal_forces[0], [1, 1, 0.5, 0.5], atol=1e-6
    )


@pytest.mark.parametrize("n", [3, 4, 8])
def test_gallery_circle_b_is_never_frictionless_force_closure(n):
    # B is a perfect circle: every frictionless normal passes through the centre, so no finger can
    # oppose a torque about the centre, however many fingers there are.
    angles = 2 * np.pi * np.arange(n) / n + 0.1
    contacts = planar(
        np.c_[np.cos(angles), np.sin(angles)] * 0.05, -np.c_[np.cos(angles), np.sin(angles)]
    )
    result = pg.force_closure(contacts, planar=True)
    assert not result.is_force_closure
    np.testing.assert_allclose(np.abs(result.unresisted_wrench), [0, 0, 1], atol=1e-12)
    # With friction two antipodal fingers suffice: the tangential forces supply the torque.
    frictional = planar([(0.05, 0), (-0.05, 0)], [(-1, 0), (1, 0)], "point_friction", 0.3)
    assert pg.force_closure(frictional, planar=True).is_force_closure


@pytest.mark.parametrize("mu", [0.2, 0.5, 1.0])
def test_planar_two_finger_threshold_is_exact(mu):
    # Two fingers at (+-r, 0) with normals tilted by beta from the line joining them: the only
    # internal force is along that line, inside both cones iff tan(beta) < mu (the planar cone is
    # exact, so the verdict flips exactly there).
    r = 0.05
    for factor, expected in [(0.999, True), (1.001, False)]:
        beta = np.arctan(factor * mu)
        contacts = planar(
            [(r, 0), (-r, 0)],
            [(-np.cos(beta), np.sin(beta)), (np.cos(beta), np.sin(beta))],
            "point_friction",
            mu,
        )
        assert pg.force_closure(contacts, planar=True).is_force_closure is expected


@pytest.mark.parametrize(("factor", "expected"), [(0.99, True), (1.01, False)])
def test_exact_cones_decide_where_pyramids_cannot(factor, expected, monkeypatch):
    # Internal forces of three fingers lie in their plane; with normals tilted out of it by beta the
    # best one (radial) makes the angle beta with each normal: closure iff tan(beta) < mu, exactly.
    mu = 0.5
    contacts = tilted_tripod(np.arctan(factor * mu), mu)
    pyramid = pg.force_closure(contacts, cone="pyramid", cone_edges=8)
    assert not pyramid.is_force_closure  # the 8-edge inner pyramid is too small either way
    exact = pg.force_closure(contacts, cone="exact")
    assert exact.is_force_closure is expected and exact.cone == "exact"
    assert exact.status in ("force_closure", "not_force_closure")
    # Fine pyramids, checked by linprog, agree: the inscribed one holds it, the circumscribed not.
    W = pg.primitive_wrenches(contacts, cone_edges=64, outer=not expected)
    assert linprog_closure(W) is expected
    # Where the exact polytope cannot be built, pyramids refine; too coarse a limit says so.
    from pingrasp.analysis import closure

    def unbuilt(contacts, tol):
        outcome = pg.analysis._gauge.GaugeOutcome("force_closure", 0.0, None, None, 0.0, "", 0)
        return outcome, None, None

    monkeypatch.setattr(closure, "exact_closure", unbuilt)
    refined = pg.force_closure(contacts, cone="exact")
    assert refined.is_force_closure is expected and refined.cone_edges >= 16
    limited = pg.force_closure(contacts, cone="exact", max_cone_edges=8)
    assert limited.status == "undecided" and not limited.is_force_closure


def test_exact_agrees_with_pyramid_away_from_the_boundary():
    rng = np.random.default_rng(11)
    for _ in range(20):
        contacts = random_grasp(rng, 3, "point_friction")
        exact = pg.force_closure(contacts, cone="exact")
        fine_inner = linprog_closure(pg.primitive_wrenches(contacts, cone_edges=64))
        fine_outer = linprog_closure(pg.primitive_wrenches(contacts, cone_edges=64, outer=True))
        # Closure of the inscribed pyramids implies exact closure, which implies closure of the
        # circumscribed ones.
        if fine_inner:
            assert exact.is_force_closure
        if exact.is_force_closure:
            assert fine_outer
        assert fine_inner <= fine_outer


@given(poses)
def test_margin_is_invariant_under_change_of_object_frame(aMo):
    contacts = random_grasp(np.random.default_rng(3), 4, "point_friction")
    moved = [pg.Contact(aMo * c.oMc, c.contact_model, c.mu, c.torsion_mu) for c in contacts]
    a, b = pg.force_closure(contacts), pg.force_closure(moved)
    assert a.is_force_closure == b.is_force_closure
    assert a.margin == pytest.approx(b.margin, abs=1e-6)


@given(st.floats(0.01, 100.0))
def test_margin_is_invariant_under_scaling_the_object(scale):
    contacts = random_grasp(np.random.default_rng(5), 4, "point_friction")
    scaled = [
        pg.Contact(pin.SE3(c.oMc.rotation, scale * c.oMc.translation), c.contact_model, c.mu)
        for c in contacts
    ]
    assert pg.force_closure(scaled).margin == pytest.approx(
        pg.force_closure(contacts).margin, abs=1e-6
    )


def test_symmetric_tripod_has_margin_one():
    # Three equal fingers at 120 degrees with radial normals: the centroid of the primitive
    # wrenches is the origin itself, so gamma = 0 and the margin is its maximum, 1.
    contacts = tilted_tripod(0.0, 0.5)
    result = pg.force_closure(contacts)
    assert result.is_force_closure and result.margin == pytest.approx(1.0, abs=1e-9)


def test_proxsuite_failure_falls_back_on_highs_with_the_same_verdict():
    contacts = random_grasp(np.random.default_rng(1), 4, "point_friction")
    reference = pg.force_closure(contacts, cone="pyramid", solver="proxsuite")
    starved = pg.force_closure(
        contacts,
        cone="pyramid",
        settings=pg.SolverSettings(eps_abs=1e-14, max_iter=1),
        solver="proxsuite",
    )
    assert starved.solver_status == "HIGHS_OPTIMAL" and reference.solver_status == "PROXQP_SOLVED"
    assert starved.is_force_closure == reference.is_force_closure
    assert starved.margin == pytest.approx(reference.margin, abs=1e-7)


def test_solver_failure_is_an_error_not_a_verdict(monkeypatch):
    import scipy.optimize

    def failing_linprog(*args, **kwargs):
        return scipy.optimize.OptimizeResult(status=4, message="numerical difficulties (forced)")

    monkeypatch.setattr(scipy.optimize, "linprog", failing_linprog)
    contacts = random_grasp(np.random.default_rng(1), 4, "point_friction")
    with pytest.raises(pg.SolverError) as info:
        pg.force_closure(
            contacts,
            cone="pyramid",
            settings=pg.SolverSettings(eps_abs=1e-14, max_iter=1),
            solver="proxsuite",
        )
    assert info.value.status == "PROXQP_MAX_ITER_REACHED" and info.value.iterations == 1
    assert info.value.fallback_status == "HIGHS_4"
    assert "gauge LP" in str(info.value) and "H" in info.value.data
    assert any("HiGHS" in note for note in info.value.__notes__)


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"cone_edges": 2}, pg.InvalidInputError),
        ({"cone": "round"}, pg.InvalidInputError),
        ({"tol": -1.0}, pg.InvalidInputError),
        ({"max_cone_edges": 1, "cone": "exact"}, pg.InvalidInputError),
    ],
)
def test_bad_arguments(kwargs, error):
    contacts = random_grasp(np.random.default_rng(1), 3, "point_friction")
    with pytest.raises(error):
        pg.force_closure(contacts, **kwargs)


def test_empty_and_planar_errors():
    with pytest.raises(pg.EmptyGraspError):
        pg.force_closure([])
    with pytest.raises(pg.NotPlanarError):
        pg.force_closure(circle_contacts(0.05, [0.0, 2.0, 4.0]), planar=True)
    with pytest.raises(pg.InvalidInputError):
        pg.SolverSettings(eps_abs=-1.0)
    with pytest.raises(pg.InvalidInputError):
        pg.SolverSettings(max_iter=0)
