"""The compiled exact simplex against proxsuite (the solver of record) and HiGHS, also within 1e-6
of the closure boundary."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

import pingrasp as pg
from pingrasp._kernels import OK, batch_gauge
from pingrasp.batch import batch_primitive_wrenches

from .grasps import random_grasp, tilted_tripod
from .test_closure import linprog_margin


def random_batch(n: int, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(count, n, 3))
    points *= 0.05 / np.linalg.norm(points, axis=2, keepdims=True)
    normals = -points / 0.05 + 0.4 * rng.normal(size=points.shape)
    return points, normals / np.linalg.norm(normals, axis=2, keepdims=True)


@pytest.mark.parametrize("n", [3, 4, 5])
def test_kernel_margins_equal_highs_and_its_separators_hold(n):
    points, normals = random_batch(n, 200, n)
    _, W = batch_primitive_wrenches(points, normals, mu=0.5)
    status, beta, y = batch_gauge(W)
    assert (status == OK).all()
    margin = 1.0 - beta.sum(axis=1)
    for b in range(200):
        assert margin[b] == pytest.approx(linprog_margin(W[b]), abs=1e-9)
        alpha = beta[b] + margin[b] / W.shape[2]
        np.testing.assert_allclose(W[b] @ alpha, 0.0, atol=1e-12)  # an internal force
        assert alpha.sum() == pytest.approx(1.0, abs=1e-12)
        if margin[b] < -1e-9:  # the dual's direction separates the origin from every wrench
            u = -y[b] / np.linalg.norm(y[b])
            assert (W[b].T @ u).min() > 0.0


@pytest.mark.parametrize("n", [3, 4])
def test_kernel_and_proxsuite_give_the_same_scores(n):
    points, normals = random_batch(n, 300, 10 + n)
    fast = pg.score_grasps(points, normals, mu=0.5, torque_scale=20.0)
    slow = pg.score_grasps(points, normals, mu=0.5, torque_scale=20.0, solver="proxsuite")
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
            result = pg.force_closure(contacts, solver=solver)
            assert result.status == "boundary" or result.is_force_closure == expected, (
                beta,
                solver,
            )
        assert pg.force_closure(contacts, tol=1e-9).is_force_closure == expected


def test_single_calls_use_the_kernel_and_agree_with_proxsuite():
    rng = np.random.default_rng(4)
    for _ in range(100):
        contacts = random_grasp(rng, 4, "point_friction")
        fast, slow = pg.force_closure(contacts), pg.force_closure(contacts, solver="proxsuite")
        assert fast.is_force_closure == slow.is_force_closure
        assert fast.margin == pytest.approx(slow.margin, abs=1e-6)
        assert fast.solver_status in ("KERNEL_OPTIMAL", "not run")
    with pytest.raises(pg.InvalidInputError, match="solver"):
        pg.force_closure(contacts, solver="gurobi")
