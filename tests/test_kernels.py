"""The compiled exact simplex against proxsuite (the solver of record) and HiGHS, also within 1e-6
of the closure boundary."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.optimize import nnls as scipy_nnls

import pingrasp as pg
from pingrasp.analysis._simplex import SOLVED, batch_gauge
from pingrasp.analysis.batch import batch_primitive_wrenches
from pingrasp.core._wrench import condition, condition_dual, conditioning
from pingrasp.core.grasp import batch_grasp_map

from . import grasps
from .grasps import random_grasp, tilted_tripod
from .test_closure import linprog_margin


def random_batch(n: int, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    return grasps.random_batch(count, n, seed, noise=0.4)


@pytest.mark.parametrize("n", [3, 4, 5])
def test_kernel_margins_equal_highs_and_its_separators_hold(n):
    points, normals = random_batch(n, 200, n)
    _, W = batch_primitive_wrenches(points, normals, mu=0.5)
    status, beta, y = batch_gauge(W)
    assert (status == SOLVED).all()
    margin = 1.0 - beta.sum(axis=1)
    for b in range(200):
        assert margin[b] == pytest.approx(linprog_margin(W[b]), abs=1e-9)
        alpha = beta[b] + margin[b] / W.shape[2]
        # W alpha = 0 to rounding, which is relative to sum_j |alpha_j| |w_j| (|w_j| ~ 1 here):
        # 1 for a force-closure alpha, larger where a negative margin makes entries negative.
        np.testing.assert_allclose(W[b] @ alpha, 0.0, atol=1e-12 * np.abs(alpha).sum())
        assert alpha.sum() == pytest.approx(1.0, abs=1e-12)
        if margin[b] < -1e-9:  # the dual's direction separates the origin from every wrench
            u = -y[b] / np.linalg.norm(y[b])
            assert (W[b].T @ u).min() > 0.0


@pytest.mark.parametrize("n", [3, 4])
def test_kernel_and_proxsuite_give_the_same_scores(n):
    points, normals = random_batch(n, 300, 10 + n)
    fast = pg.score_grasps(points, normals, cone="pyramid", mu=0.5, torque_scale=20.0)
    slow = pg.score_grasps(
        points, normals, cone="pyramid", mu=0.5, torque_scale=20.0, solver="proxsuite"
    )
    assert fast.solved_by_kernel > 0.9 * 300
    np.testing.assert_array_equal(fast.is_force_closure, slow.is_force_closure)
    np.testing.assert_allclose(fast.margin, slow.margin, atol=1e-6)
    np.testing.assert_allclose(fast.epsilon, slow.epsilon, rtol=1e-9, atol=1e-12)


def test_within_1e6_of_the_boundary():
    # The tilted tripod's margin (inscribed 8-edge pyramids) crosses zero at some tilt beta*: find
    # it with HiGHS, then decide beta* +- 1e-6 with the kernel, proxsuite and HiGHS.
    mu = 0.5

    def margin(beta: float) -> float:
        return linprog_margin(pg.primitive_wrenches(tilted_tripod(beta, mu)))

    boundary = brentq(margin, 0.2, 0.6, xtol=1e-13)
    for beta in (boundary - 1e-6, boundary + 1e-6, boundary - 1e-4, boundary + 1e-4):
        contacts = tilted_tripod(beta, mu)
        expected = margin(beta) > 0
        for solver in ("kernel", "proxsuite"):
            result = pg.force_closure(contacts, cone="pyramid", solver=solver)
            assert result.status == "boundary" or result.is_force_closure == expected, (
                beta,
                solver,
            )
        assert pg.force_closure(contacts, cone="pyramid", tol=1e-9).is_force_closure == expected


def test_single_calls_use_the_kernel_and_agree_with_proxsuite():
    rng = np.random.default_rng(4)
    for _ in range(100):
        contacts = random_grasp(rng, 4, "point_friction")
        fast, slow = (
            pg.force_closure(contacts, cone="pyramid"),
            pg.force_closure(contacts, cone="pyramid", solver="proxsuite"),
        )
        assert fast.is_force_closure == slow.is_force_closure
        assert fast.margin == pytest.approx(slow.margin, abs=1e-6)
        assert fast.solver_status in ("KERNEL_OPTIMAL", "not run")
    with pytest.raises(pg.InvalidInputError, match="solver"):
        pg.force_closure(contacts, cone="pyramid", solver="gurobi")


# --- Minimum-norm forces: the compiled least-distance NNLS -----------------------------------------


def _kkt_holds(G: np.ndarray, C: np.ndarray, F: np.ndarray, f: np.ndarray) -> bool:
    """f solves min 1/2 |f|^2 s.t. G f = -F, C f >= 0: primal feasible, and f = G^T y + C_a^T z
    with z >= 0 on the active rows, found by scipy's bounded least squares (an independent check)."""
    from scipy.optimize import lsq_linear

    size = max(1.0, np.abs(f).max())
    if np.abs(G @ f + F).max() > 1e-8 * size or (C @ f).min() < -1e-8 * size:
        return False
    active = np.flatnonzero(C @ f < 1e-8 * size)
    basis = np.hstack([G.T, C[active].T])
    bounds = ([-np.inf] * G.shape[0] + [0.0] * len(active), [np.inf] * basis.shape[1])
    multipliers = lsq_linear(basis, f, bounds=bounds, method="bvls", tol=1e-12)
    return bool(np.linalg.norm(basis @ multipliers.x - f) < 1e-6 * size)


@pytest.mark.parametrize(
    ("contact_model", "n", "planar"),
    [
        ("point_friction", 3, False),
        ("point_friction", 4, False),
        ("point_friction", 6, False),
        ("soft_finger", 3, False),
        ("frictionless", 14, False),
        ("point_friction", 3, True),
    ],
)
def test_kernel_forces_equal_proxsuite_and_daqp_and_satisfy_kkt(contact_model, n, planar):
    points, normals = random_batch(n, 120, 30 + n)
    if planar:
        points[..., 2] = 0.0
        normals[..., 2] = 0.0
        normals /= np.linalg.norm(normals, axis=2, keepdims=True)
    wrench = np.array([0.3, -0.2, -1.0] if planar else [0.3, -0.2, -1.0, 0.01, 0.02, -0.01])
    options = dict(mu=0.5, contact_model=contact_model, torsion_mu=0.01, planar=planar)
    kernel = pg.batch_optimal_contact_forces(points, normals, wrench, **options)
    record = pg.batch_optimal_contact_forces(points, normals, wrench, solver="proxsuite", **options)
    active_set = pg.batch_optimal_contact_forces(points, normals, wrench, solver="daqp", **options)
    np.testing.assert_array_equal(kernel.feasible, record.feasible)
    np.testing.assert_array_equal(kernel.feasible, active_set.feasible)
    feasible = np.flatnonzero(kernel.feasible)
    assert len(feasible) > 10 and (kernel.solver_status[feasible] == "KERNEL_OPTIMAL").all()
    np.testing.assert_allclose(kernel.norm[feasible], active_set.norm[feasible], rtol=1e-7)
    np.testing.assert_allclose(kernel.norm[feasible], record.norm[feasible], rtol=1e-5)
    G = batch_grasp_map(points, normals, contact_model, planar=planar)
    for b in feasible[:40]:
        contacts = [
            pg.Contact.from_point_normal(p, v, contact_model, 0.5, 0.01)
            for p, v in zip(points[b], normals[b], strict=True)
        ]
        C = pg.analysis._force_qp.block_halfspaces(contacts, 8, planar)
        assert _kkt_holds(G[b], C, wrench, kernel.forces[b])
    infeasible = np.flatnonzero(~kernel.feasible)
    # Where no forces exist the certificate is the compiled projection onto the dual cone (an
    # NNLS): the certificate QP's own solution (unique: the QP is strongly convex). Checked against
    # scipy's NNLS of the same projection (exact, to rounding) and against proxsuite's QP, the
    # solver of record, to its accuracy (about 1e-6 on these degenerate active sets).
    assert (kernel.solver_status[infeasible] == "KERNEL_CERTIFICATE").mean() >= 0.9
    _, W = batch_primitive_wrenches(
        points, normals, mu=0.5, contact_model=contact_model, torsion_mu=0.01, planar=planar
    )
    for b in infeasible:
        centre, scale = conditioning(points[b])
        W_s = condition(W[b], centre, scale, planar)
        F_s = condition(wrench, centre, scale, planar)
        alpha, _ = scipy_nnls(W_s, -F_s, maxiter=10_000)
        u = condition_dual(F_s + W_s @ alpha, centre, scale, planar)
        np.testing.assert_allclose(kernel.certificate[b], u / np.linalg.norm(u), atol=1e-12)
        np.testing.assert_allclose(kernel.certificate[b], record.certificate[b], atol=1e-5)
        # What the forces leave unbalanced, |W alpha + F|: scipy's exactly, proxsuite's roughly.
        remainder = np.linalg.norm(W[b] @ alpha + wrench)
        assert kernel.residual[b] == pytest.approx(remainder, rel=1e-9)
        assert kernel.residual[b] == pytest.approx(record.residual[b], rel=1e-4)


def test_kernel_forces_near_the_closure_boundary_and_at_huge_scale():
    # Within 1e-6 of the tilt where the tripod stops being force closure the forces grow large but
    # stay exact; and a wrench of 1e200 N gets forces 1e200 times those of 1 N.
    mu = 0.5
    beta = brentq(lambda b: linprog_margin(pg.primitive_wrenches(tilted_tripod(b, mu))), 0.0, 1.5)
    F = np.array([0.0, 0.0, -1.0, 0.0, 0.0, 0.0])
    for tilt in (beta - 1e-6, beta - 1e-4):
        contacts = tilted_tripod(tilt, mu)
        fast = pg.optimal_contact_forces(contacts, F)
        slow = pg.optimal_contact_forces(contacts, F, solver="daqp")
        assert fast.solver_status == "KERNEL_OPTIMAL" and fast.feasible
        assert fast.norm == pytest.approx(slow.norm, rel=1e-6)
        C = pg.analysis._force_qp.block_halfspaces(contacts, 8, False)
        assert _kkt_holds(pg.grasp_map(contacts), C, F, fast.forces)
    huge = pg.optimal_contact_forces(tilted_tripod(0.2, mu), 1e200 * F)
    unit = pg.optimal_contact_forces(tilted_tripod(0.2, mu), F)
    np.testing.assert_allclose(huge.forces / 1e200, unit.forces, rtol=1e-12, atol=1e-15)


def test_batch_forces_is_a_sequence_of_force_results():
    points, normals = random_batch(3, 30, 7)
    batch = pg.batch_optimal_contact_forces(points, normals, [0, 0, -1.0, 0, 0, 0], mu=0.5)
    assert len(batch) == 30 and len(list(batch)) == 30
    last = batch[-1]
    assert isinstance(last, pg.ForceResult) and last.norm == batch.norm[29]
    np.testing.assert_array_equal(last.forces, batch.forces[29])
    assert [r.status for r in batch[2:5]] == list(batch.status[2:5])
    assert set(batch.status) <= {"feasible", "infeasible", "failed"}
    with pytest.raises(IndexError):
        batch[30]
    infeasible = np.flatnonzero(~batch.feasible)
    assert len(infeasible) > 0 and batch[int(infeasible[0])].certificate is not None


def test_the_parallel_dual_cone_projection_is_the_serial_one_bit_for_bit():
    from pingrasp.analysis import _nnls

    rng = np.random.default_rng(0)
    W = rng.normal(size=(_nnls.PARALLEL_FROM + 44, 6, 24))
    F = rng.normal(size=(len(W), 6))
    Wt = np.ascontiguousarray(np.swapaxes(W, 1, 2))
    serial = _nnls._projections(Wt, F, 500)
    parallel = _nnls._projections_parallel(Wt, F, 500, 16)
    np.testing.assert_array_equal(parallel[0], serial[0])
    np.testing.assert_array_equal(parallel[1], serial[1])
    assert (serial[0] >= 0).all() and (serial[1] >= 0).all()
    # The projection's optimality: the residual -F - W a is orthogonal to W's active columns.
    residual = F + np.einsum("bdk,bk->bd", W, serial[1])
    active = serial[1] > 0
    np.testing.assert_allclose(np.einsum("bdk,bd->bk", W, residual)[active], 0.0, atol=1e-9)


def test_the_parallel_force_kernel_is_the_serial_one_bit_for_bit():
    """Chunks of grasps with a scratch each (the parallel batch) give the serial loop's forces
    and statuses exactly, for any number of chunks, including more chunks than grasps."""
    from pingrasp.analysis import _nnls
    from pingrasp.analysis._force_qp import block_halfspaces
    from pingrasp.analysis.batch import batch_primitive_wrenches

    rng = np.random.default_rng(1)
    B, n = 60, 4
    points = rng.normal(size=(B, n, 3))
    points *= 0.05 / np.linalg.norm(points, axis=2, keepdims=True)
    normals = -points / 0.05 + 0.3 * rng.normal(size=points.shape)
    normals /= np.linalg.norm(normals, axis=2, keepdims=True)
    G, _ = batch_primitive_wrenches(points, normals, mu=0.5, cone_edges=8)
    contacts = [
        pg.Contact.from_point_normal(p, m, "point_friction", 0.5)
        for p, m in zip(points[0], normals[0], strict=True)
    ]
    C = block_halfspaces(contacts, 8, False)[None]
    cols, vals = _nnls.sparse_rows(np.ascontiguousarray(C))
    args = (
        np.ascontiguousarray(G),
        np.zeros((B, 3)),
        np.full(B, 10.0),
        cols,
        vals,
        np.zeros(B, dtype=np.int64),
        rng.normal(size=(B, 6)),
        200,
    )
    serial = _nnls._forces_serial(*args)
    assert set(np.unique(serial[0])) <= {_nnls.SOLVED, _nnls.INFEASIBLE}
    assert (serial[0] == _nnls.SOLVED).any() and (serial[0] == _nnls.INFEASIBLE).any()
    for chunks in (1, 7, 16, 200):
        parallel = _nnls._forces_parallel(*args, chunks)
        np.testing.assert_array_equal(parallel[0], serial[0])
        np.testing.assert_array_equal(parallel[1], serial[1])


def test_every_kernel_family_has_codes_of_its_own():
    """A status code read by the wrong kernel family never passes for one of its own (they used to
    share 0: the simplex's SOLVED was the closure pass's UNDECIDED)."""
    from pingrasp.analysis import _closure_kernel, _cone_gauge, _epa, _nnls, _simplex

    families = {
        _simplex: ("SOLVED", "PIVOT_LIMIT", "INFEASIBLE", "REDUNDANT"),
        _closure_kernel: ("UNDECIDED", "CLOSURE", "NOT_CLOSURE", "BOUNDARY", "RANK_DOUBTFUL"),
        _nnls: ("SOLVED", "PIVOT_LIMIT", "INFEASIBLE", "RANK_DEFICIENT"),
        _cone_gauge: ("OK", "NOT_CONVERGED", "SINGULAR"),
        _epa: ("OK", "NOT_INSIDE", "DEGENERATE", "LIMIT"),
    }
    seen: dict[int, str] = {}
    for module, names in families.items():
        codes = [getattr(module, name) for name in names]
        assert len(set(codes)) == len(codes), module.__name__
        for name, code in zip(names, codes, strict=True):
            assert code not in seen, (module.__name__, name, seen.get(code))
            seen[code] = f"{module.__name__}.{name}"
