"""Closure and epsilon for the exact friction cones (pingrasp.analysis.cones) against a conic solver
(Clarabel), pyramids converging from inside and outside, closed forms and frame invariance."""

from __future__ import annotations

import clarabel
import numpy as np
import pinocchio as pin
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

import pingrasp as pg
from pingrasp.analysis import _epa
from pingrasp.analysis.closure import _closure_with
from pingrasp.analysis.cones import cone_support, cone_table

from .grasps import random_grasp, tilted_tripod

SETTINGS = pg.SolverSettings()


def _cone_rows(contacts):
    """Clarabel's cone constraints on the stacked contact forces (contact coordinates):
    ``(rows of A, cones)`` with ``s = -A x`` in each cone."""
    rows, cones, start = [], [], 0
    size = sum(c.m for c in contacts)
    for c in contacts:
        if c.contact_model is pg.ContactModel.FRICTIONLESS:
            row = np.zeros((1, size))
            row[0, start] = -1.0
            rows.append(row)
            cones.append(clarabel.NonnegativeConeT(1))
        else:
            row = np.zeros((3, size))
            row[0, start + 2] = -c.mu
            row[1, start] = -1.0
            row[2, start + 1] = -1.0
            rows.append(row)
            cones.append(clarabel.SecondOrderConeT(3))
            if c.contact_model is pg.ContactModel.SOFT_FINGER:
                row = np.zeros((2, size))
                row[:, start + 2] = -c.torsion_mu
                row[0, start + 3], row[1, start + 3] = 1.0, -1.0
                rows.append(row)
                cones.append(clarabel.NonnegativeConeT(2))
        start += c.m
    return np.vstack(rows), cones


def _normal_rows(contacts):
    size = sum(c.m for c in contacts)
    rows, start = [], 0
    for c in contacts:
        row = np.zeros(size)
        row[start + (0 if c.contact_model is pg.ContactModel.FRICTIONLESS else 2)] = 1.0
        rows.append(row)
        start += c.m
    return np.array(rows)


def _solve(q, A, b, cones, almost=False):
    solver_settings = clarabel.DefaultSettings()
    solver_settings.verbose = False
    solver_settings.tol_gap_abs = solver_settings.tol_gap_rel = 1e-10
    solver_settings.tol_feas = 1e-10
    n = A.shape[1]
    solver = clarabel.DefaultSolver(
        sp.csc_matrix((n, n)), q, sp.csc_matrix(A), b, cones, solver_settings
    )
    solution = solver.solve()
    assert str(solution.status) in (("Solved", "AlmostSolved") if almost else ("Solved",)), (
        solution.status
    )
    return np.array(solution.x)


def clarabel_gauge(contacts, almost=False) -> float:
    """The exact gauge as an SOCP: min lambda with sum_i G_i g_i - lambda c = -c,
    sum_i g_in = lambda, g in the cones (c the mean of the sections' centres). ``almost`` accepts
    Clarabel's "AlmostSolved" (near the boundary, where its interior-point steps stall)."""
    G = pg.grasp_map(contacts)
    centre = np.mean([np.r_[c.normal, np.cross(c.point, c.normal)] for c in contacts], axis=0)
    N = _normal_rows(contacts).sum(axis=0)
    size = G.shape[1]
    A_eq = np.vstack([np.hstack([G, -centre[:, None]]), np.r_[N, -1.0][None]])
    b_eq = np.r_[-centre, 0.0]
    cone_rows, cones = _cone_rows(contacts)
    A = np.vstack([A_eq, np.hstack([cone_rows, np.zeros((len(cone_rows), 1))])])
    b = np.r_[b_eq, np.zeros(len(cone_rows))]
    x = _solve(np.r_[np.zeros(size), 1.0], A, b, [clarabel.ZeroConeT(7), *cones], almost)
    return float(x[-1])


def clarabel_reach(contacts, direction, torque_scale, norm="L1") -> float:
    """How far the exact GWS reaches along a unit direction (scaled wrench coordinates): max rho
    with rho d in it (an SOCP)."""
    G = pg.grasp_map(contacts).copy()
    G[3:] *= torque_scale
    N = _normal_rows(contacts)
    size = G.shape[1]
    cone_rows, cones = _cone_rows(contacts)
    rows = [np.hstack([G, -np.asarray(direction)[:, None]])]
    first = [clarabel.ZeroConeT(6)]
    b = [np.zeros(6)]
    if norm == "L1":
        rows.append(np.r_[N.sum(axis=0), 0.0][None])
        first.append(clarabel.ZeroConeT(1))
        b.append(np.ones(1))
        rest = []
    else:
        rows_ub = np.hstack([N, np.zeros((len(N), 1))])
        rest = [(rows_ub, np.ones(len(N)), clarabel.NonnegativeConeT(len(N)))]
    A = [*rows]
    bb = [*b]
    all_cones = [*first]
    for rows_ub, b_ub, cone in rest:
        A.append(rows_ub)
        bb.append(b_ub)
        all_cones.append(cone)
    A.append(np.hstack([cone_rows, np.zeros((len(cone_rows), 1))]))
    bb.append(np.zeros(len(cone_rows)))
    all_cones.extend(cones)
    x = _solve(np.r_[np.zeros(size), -1.0], np.vstack(A), np.concatenate(bb), all_cones)
    return float(x[-1])


def _grasps(seed, count, models=("point_friction", "soft_finger")):
    rng = np.random.default_rng(seed)
    return [
        random_grasp(rng, 3 + i % 3, models[i % len(models)], mu=float(rng.uniform(0.3, 0.8)))
        for i in range(count)
    ]


def test_exact_margin_equals_the_conic_solvers_gauge():
    decided = 0
    for contacts in _grasps(1, 24):
        result = pg.force_closure(contacts, cone="exact")
        assert result.cone == "exact"
        gauge = clarabel_gauge(contacts)
        if result.status == "force_closure":
            decided += 1
            assert result.margin == pytest.approx(1.0 - gauge, abs=1e-6)
            assert result.solver_status == "EXACT_CONES"
        elif result.status == "not_force_closure":
            decided += 1
            assert gauge > 1.0 - 1e-6
    assert decided >= 20


def test_exact_margin_lies_between_the_inner_and_outer_pyramids():
    for contacts in _grasps(2, 12):
        exact = pg.force_closure(contacts, cone="exact")
        for k in (8, 32):
            inner, _ = _closure_with(contacts, k, False, False, SETTINGS, 1e-6)
            outer, _ = _closure_with(contacts, k, False, True, SETTINGS, 1e-6)
            inner_margin = 1.0 - inner.gauge if inner.status == "force_closure" else -np.inf
            outer_margin = 1.0 - outer.gauge if outer.status == "force_closure" else -np.inf
            if exact.is_force_closure:
                assert inner_margin <= exact.margin + 1e-9
                assert exact.margin <= outer_margin + 1e-9
            else:
                assert inner.status != "force_closure"


def test_internal_forces_balance_strictly_inside_the_exact_cones():
    seen = 0
    for contacts in _grasps(3, 20):
        result = pg.force_closure(contacts, cone="exact")
        if not result.is_force_closure:
            continue
        seen += 1
        f = result.internal_forces
        assert np.linalg.norm(pg.grasp_map(contacts) @ f) < 1e-10
        start, normal_total = 0, 0.0
        for c in contacts:
            block = f[start : start + c.m]
            start += c.m
            normal_total += block[2]
            assert np.hypot(block[0], block[1]) < c.mu * block[2]
            if c.contact_model is pg.ContactModel.SOFT_FINGER:
                assert abs(block[3]) < c.torsion_mu * block[2]
        assert normal_total == pytest.approx(1.0, abs=1e-9)
    assert seen >= 5


def test_the_unresisted_wrench_is_unresisted_by_the_exact_cones():
    seen = 0
    for contacts in _grasps(4, 20):
        result = pg.force_closure(contacts, cone="exact")
        if result.status != "not_force_closure":
            continue
        seen += 1
        u = result.unresisted_wrench
        # Every section point has a positive component along u (closed form of the support).
        assert -cone_support(cone_table(contacts), -u).max() > 0.0
        assert result.certificate > 0.0
    assert seen >= 5


@pytest.mark.parametrize(("factor", "expected"), [(0.99, True), (1.01, False), (0.9999, True)])
def test_the_tilted_tripod_flips_exactly_at_the_friction_angle(factor, expected):
    # Closure iff tan(beta) < mu for the true cones (the 8-edge inner pyramid says no either way).
    mu = 0.5
    contacts = tilted_tripod(np.arctan(factor * mu), mu)
    assert not pg.force_closure(contacts, cone="pyramid", cone_edges=8).is_force_closure
    exact = pg.force_closure(contacts, cone="exact")
    assert exact.is_force_closure is expected
    assert exact.status == ("force_closure" if expected else "not_force_closure")


def test_soft_fingers_on_the_friction_angle_are_a_boundary_not_a_verdict():
    def pinch(beta):
        return [
            pg.Contact.from_point_normal(
                [s * 0.05, 0, 0], [-s * np.cos(beta), np.sin(beta), 0], "soft_finger", 1.0, 0.01
            )
            for s in (1.0, -1.0)
        ]

    on = pg.force_closure(pinch(np.arctan(1.0)), cone="exact")
    assert on.status == "boundary" and not on.is_force_closure
    assert on.unresisted_wrench is not None
    assert abs(on.certificate) < 1e-6
    inside = pg.force_closure(pinch(np.arctan(1.0) - 1e-4), cone="exact")
    assert inside.is_force_closure and inside.margin == pytest.approx(
        1.0 - clarabel_gauge(pinch(np.arctan(1.0) - 1e-4)), abs=1e-7
    )


def test_two_contacts_without_torsion_are_degenerate():
    contacts = [
        pg.Contact.from_point_normal([s * 0.05, 0, 0], [-s, 0, 0], "point_friction", 0.5)
        for s in (1.0, -1.0)
    ]
    result = pg.force_closure(contacts, cone="exact")
    assert result.status == "degenerate" and not result.is_force_closure


@pytest.mark.parametrize("norm", ["L1", "Linf"])
def test_exact_epsilon_is_where_the_conic_solver_reaches(norm):
    rng = np.random.default_rng(5)
    measured = 0
    for contacts in _grasps(5, 16):
        result = pg.ferrari_canny(contacts, cone="exact", norm=norm)
        if result.epsilon == 0.0:
            continue
        measured += 1
        eps, s = result.epsilon, result.torque_scale
        assert result.cone == "exact" and eps <= result.upper_bound <= eps * (1 + 1e-6)
        # Along the weakest direction the set reaches exactly epsilon; elsewhere at least that.
        assert clarabel_reach(contacts, result.weakest_wrench, s, norm) == pytest.approx(
            eps, rel=1e-6
        )
        for d in rng.normal(size=(5, 6)):
            assert clarabel_reach(contacts, d / np.linalg.norm(d), s, norm) >= eps * (1 - 1e-7)
    assert measured >= 4


def test_exact_epsilon_lies_between_the_inner_and_outer_pyramids():
    for contacts in _grasps(6, 10, models=("point_friction",)):
        exact = pg.ferrari_canny(contacts, cone="exact")
        if exact.epsilon == 0.0:
            continue
        s = exact.torque_scale
        for k in (8, 16):
            inner = pg.ferrari_canny(contacts, cone="pyramid", cone_edges=k, torque_scale=s).epsilon
            W = pg.primitive_wrenches(contacts, cone_edges=k, outer=True)
            W[3:] *= s
            outer = pg.analysis.quality.hull_epsilon(W.T)[0]
            assert inner <= exact.epsilon + 1e-12 and exact.epsilon <= outer + 1e-12


def test_cone_support_bounds_the_pyramids_support():
    # h_exact(u) >= max_j u.w_j over the inner pyramid and <= over the outer one.
    rng = np.random.default_rng(7)
    for contacts in _grasps(7, 6):
        table = cone_table(contacts)
        inner = pg.primitive_wrenches(contacts, cone_edges=16)
        outer = pg.primitive_wrenches(contacts, cone_edges=16, outer=True)
        u = rng.normal(size=(50, 6))
        exact = cone_support(table, u).max(axis=1)
        assert np.all((u @ inner).max(axis=1) <= exact + 1e-12)
        assert np.all(exact <= (u @ outer).max(axis=1) + 1e-12)


@settings(max_examples=15, deadline=None)
@given(st.lists(st.floats(-np.pi, np.pi), min_size=4, max_size=4), st.integers(0, 50))
def test_turning_contact_frames_about_their_normals_changes_nothing(angles, seed):
    contacts = random_grasp(np.random.default_rng(seed), 4, "point_friction")
    turned = [
        pg.Contact(
            c.oMc * pin.SE3(pin.utils.rotate("z", a), np.zeros(3)),
            c.contact_model,
            c.mu,
            c.torsion_mu,
        )
        for c, a in zip(contacts, angles, strict=True)
    ]
    for norm in ("L1", "Linf"):
        a = pg.ferrari_canny(contacts, cone="exact", norm=norm)
        b = pg.ferrari_canny(turned, cone="exact", norm=norm)
        assert abs(a.epsilon - b.epsilon) <= 1e-12 * max(1.0, a.epsilon)
    a, b = (pg.force_closure(c, cone="exact") for c in (contacts, turned))
    assert a.status == b.status and abs(a.margin - b.margin) <= 1e-12


def test_the_kernel_declines_nothing_it_cannot_bound():
    # A flat set (all sections in one plane of wrench space) is refused as degenerate.
    table = cone_table(
        [pg.Contact.from_point_normal([0, 0, 0], [0, 0, 1], "frictionless", 0.0)] * 3
    )
    normal = np.zeros(6)
    status = _epa.expand(
        table, np.zeros(1, np.int64), _epa.CONES, 6, np.zeros(6), False, 1e-10, True, normal
    )[3]
    assert status == _epa.DEGENERATE


def _without_fast_path(monkeypatch):
    from pingrasp.analysis import cones

    monkeypatch.setattr(cones, "_polished_gauge", lambda *args: (None, None))


def test_the_barrier_and_polish_decide_as_the_polytope_does(monkeypatch):
    # Two independent methods on the same grasps: the barrier with its active-set polish (the
    # default) and the expanding polytope (the fallback). Same status, same margin, and the fast
    # path must actually decide (not hand every grasp to the polytope).
    from pingrasp.analysis import cones

    rng = np.random.default_rng(11)
    grasps = [
        random_grasp(rng, n, model, mu=float(rng.uniform(0.2, 1.0)))
        for n in (3, 4, 5, 8)
        for model in ("point_friction", "soft_finger", "point_friction")
    ] * 3
    decided = []
    original = cones._polished_gauge

    def counted(*args):
        out = original(*args)
        decided.append(out[0] is not None)
        return out

    monkeypatch.setattr(cones, "_polished_gauge", counted)
    fast = [pg.force_closure(c, cone="exact") for c in grasps]
    assert np.mean(decided) >= 0.95, np.mean(decided)
    _without_fast_path(monkeypatch)
    slow = [pg.force_closure(c, cone="exact") for c in grasps]
    for contacts, a, b in zip(grasps, fast, slow, strict=True):
        assert a.status == b.status
        assert abs(a.margin - b.margin) <= 1e-9
        if a.status == "force_closure":
            assert abs(a.gauge - b.gauge) <= 1e-9
        else:  # the polytope stops once the verdict is certain: its gauge is a lower bound
            assert b.gauge <= a.gauge + 1e-12
            assert a.gauge == pytest.approx(clarabel_gauge(contacts), rel=1e-8)
    assert {"force_closure", "not_force_closure"} <= {a.status for a in fast}


def test_faces_that_hold_a_whole_disc_are_polished_too():
    # A contact whose force lies strictly inside its cone at the optimum (the whole disc in the
    # face: the support function has a kink there) is the common case, not a corner: the
    # polish must certify it rather than hand it to the polytope.
    from pingrasp.analysis import cones
    from pingrasp.analysis._cone_gauge import cone_rows, gauge_barrier
    from pingrasp.core._wrench import conditioning

    rng = np.random.default_rng(3)
    inside = certified = 0
    for _ in range(40):
        contacts = random_grasp(rng, 4, "point_friction", mu=0.8)
        points = np.array([c.point for c in contacts])
        centre, scale = conditioning(points)
        table = cone_table(contacts, centre, float(scale))
        p, n = table[:, :3], table[:, 3:6]
        middle = np.concatenate([n.sum(axis=0), np.cross(p, n).sum(axis=0)]) / 4
        A, B, _, _ = cone_rows(table)
        _, u, s, weights, _ = gauge_barrier(A, B, middle, 1e-7, 400)
        shares = np.linalg.norm(np.einsum("kij,j->ki", B, u), axis=1) / (s - A @ u)
        has_disc = bool(np.any((weights > 1e-3) & (shares < 0.99)))
        polished, _ = cones._polished_gauge(contacts, table, middle, float(scale), 1e-10)
        inside += has_disc
        certified += has_disc and polished is not None
        if polished is not None:
            t_low, t_high, _, _ = polished
            assert t_low <= t_high + 1e-15 and t_high - t_low <= 1e-10 * max(1.0, t_low)
            assert 1.0 / t_high == pytest.approx(clarabel_gauge(contacts), abs=1e-8)
    assert inside >= 5 and certified == inside


def critical_friction(contacts, low=0.01, high=3.0):
    """The friction at which the exact gauge of these contacts is 1 (bisected by Clarabel, an
    independent conic solver, to 1e-10), or None when they are force closure at no friction."""

    def gauge(mu):
        return clarabel_gauge(
            [pg.Contact(c.oMc, c.contact_model, mu) for c in contacts], almost=True
        )

    if not gauge(high) < 1.0 or gauge(low) < 1.0:
        return None
    while high - low > 1e-10:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if gauge(middle) >= 1.0 else (low, middle)
    return 0.5 * (low + high)


def test_ridges_of_the_boundary_are_decided_without_the_polytope(monkeypatch):
    # At a grasp's critical friction about half of the optimal directions are not unique (a
    # ridge): the polish's system is singular there. The ridge bracket (an LP over exact section
    # points, closed-form supports) must decide them, as the polytope does, and stay honest.
    from pingrasp.analysis import _epa, cones

    rng = np.random.default_rng(5)
    ridges = []
    original = cones._ridge_bracket

    def counted(table, middle, u, tol):
        out = original(table, middle, u, tol)
        ridges.append(out)
        return out

    monkeypatch.setattr(cones, "_ridge_bracket", counted)
    expand = _epa.expand
    expanded = []
    monkeypatch.setattr(_epa, "expand", lambda *a: expanded.append(1) or expand(*a))
    seen = 0
    for _ in range(12):
        contacts = random_grasp(rng, 4, "point_friction", mu=0.5)
        mu = critical_friction(contacts)
        if mu is None:
            continue
        for factor, expected in ((1.0, "boundary"), (0.999, "not_force_closure")):
            on = [pg.Contact(c.oMc, c.contact_model, mu * factor) for c in contacts]
            ridges.clear()
            expanded.clear()
            result = pg.force_closure(on, cone="exact")
            assert result.status == expected, (factor, result.status)
            if ridges and ridges[-1] is not None:
                seen += 1
                assert not expanded  # decided by the bracket alone
                t_low, t_high, _ = ridges[-1]
                truth = 1.0 / clarabel_gauge(on, almost=True)
                assert t_low <= truth * (1 + 1e-8) and truth <= t_high * (1 + 1e-8)
                if expected == "boundary":
                    assert abs(result.margin) <= 1e-6 and t_high - t_low <= 4e-6
                else:  # the separating wrench: every section's support in it is negative
                    u = np.asarray(result.unresisted_wrench)
                    assert (cone_support(cone_table(on), -u) < 0.0).all()
    assert seen >= 4, seen


def test_a_looser_gap_keeps_epsilon_certified_and_the_verdicts_unchanged():
    # rel_gap trades the bracket's width for time; epsilon stays a certified lower bound (the
    # conic solver reaches at least that far in every direction) and the upper bound is reached
    # along the weakest direction. The pyramids' shortcuts (inscribed force closure, a separator
    # that also separates the exact cones) must agree with the exact closure test on every grasp.
    rng = np.random.default_rng(9)
    grasps = [random_grasp(rng, n, "point_friction", mu=mu) for n in (3, 4, 8) for mu in (0.3, 0.8)]
    grasps = grasps * 4
    rng2 = np.random.default_rng(10)
    measured = 0
    for contacts in grasps:
        contacts = [
            pg.Contact(c.oMc, c.contact_model, float(rng2.uniform(0.2, 1.0))) for c in contacts
        ]
        loose = pg.ferrari_canny(contacts, cone="exact", rel_gap=1e-4)
        closure = pg.force_closure(contacts, cone="exact")
        assert (loose.epsilon > 0.0) == closure.is_force_closure
        if loose.epsilon == 0.0:
            continue
        measured += 1
        tight = pg.ferrari_canny(contacts, cone="exact")
        s = loose.torque_scale
        assert loose.epsilon <= tight.epsilon * (1 + 1e-9) <= loose.upper_bound * (1 + 1e-9)
        # The gap is relative to the set's size: its largest section's (1 + mu)(1 + s |p|).
        size = max((1 + c.mu) * (1 + s * np.linalg.norm(c.point)) for c in contacts)
        assert loose.upper_bound - loose.epsilon <= 1e-4 * size * (1 + 1e-9)
        reach = clarabel_reach(contacts, loose.weakest_wrench, s, "L1")
        assert loose.epsilon * (1 - 1e-7) <= reach <= loose.upper_bound * (1 + 1e-7)
    assert measured >= 8
    for bad in (0.0, 1e-13, 0.1, float("nan"), "1e-4"):
        with pytest.raises((pg.InvalidInputError, pg.InvalidTypeError)):
            pg.ferrari_canny(grasps[0], cone="exact", rel_gap=bad)


def test_contacts_on_one_face_span_a_flat_set_and_say_so():
    """Three contacts on one flat face with one normal: every section lies in the hyperplane
    n.f = 1, so the exact set is flat and the ray from its centre leaves it at once (t = 0; this
    divided by zero). Both cones call it degenerate, one grasp or in a batch."""
    points = np.array([[0.06, -0.016, 0.003], [0.06, 0.003, -0.0097], [0.06, 0.0035, 0.017]])
    normals = np.tile([-1.0, 0.0, -4.9e-12], (3, 1))
    contacts = [
        pg.Contact.from_point_normal(p, n, "point_friction", 0.5)
        for p, n in zip(points, normals, strict=True)
    ]
    for cone in ("exact", "pyramid"):
        result = pg.force_closure(contacts, cone=cone)
        assert result.status == "degenerate" and not result.is_force_closure
        assert pg.ferrari_canny(contacts, cone=cone).epsilon == 0.0
    scores = pg.score_grasps(points[None], normals[None], mu=0.5)
    assert scores.status[0] == "degenerate" and scores.epsilon[0] == 0.0
