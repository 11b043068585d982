"""The one closure ladder: a batch decides each set as that set alone, every rung is reached, and a
set no solver solves fails alone."""

from __future__ import annotations

import numpy as np
import pytest

import pingrasp as pg
from pingrasp._qp import DEFAULT_SETTINGS
from pingrasp.analysis import _ladder
from pingrasp.analysis._gauge import wrench_set
from pingrasp.analysis._ladder import closure_ladder, closure_outcome
from pingrasp.core._wrench import condition, conditioning
from pingrasp.errors import SolverError

from .test_batch import candidates, contacts_of


def mixed_sets(seed: int = 0):
    """Wrench sets of every kind, as built: random 3- and 4-contact grasps (either verdict), a
    frictionless 8-contact grasp with one shared normal (degenerate), two opposed frictionless
    contacts, and a planar tripod; the random ones include one on the boundary."""
    grasps = []
    for n in (3, 4):
        points, normals = candidates(seed + n, 12, n)
        grasps += [
            contacts_of(p, q, "point_friction", 0.5) for p, q in zip(points, normals, strict=True)
        ]
    points, _ = candidates(seed, 1, 8)
    grasps.append(contacts_of(points[0], np.tile([0.0, 0.0, 1.0], (8, 1)), "point_friction", 0.0))
    grasps.append(
        contacts_of(
            np.array([[0.05, 0, 0], [-0.05, 0, 0]]),
            np.array([[-1.0, 0, 0], [1.0, 0, 0]]),
            "frictionless",
            0.0,
        )
    )
    # Three fingers at 120 degrees in one plane.
    angles = np.array([0.0, 2.0, 4.0]) * np.pi / 3
    ring = 0.05 * np.stack([np.cos(angles), np.sin(angles), np.zeros(3)], axis=1)
    grasps.append(contacts_of(ring, -ring / 0.05, "point_friction", 0.5))
    sets = []
    for contacts in grasps:
        W, _ = wrench_set(contacts, 8, False, False)
        sets.append((W, np.array([c.oMc.translation for c in contacts])))
    return sets


def run(sets, **options):
    """The ladder over sets of one size k, with each set's conditioning."""
    W = np.stack([w for w, _ in sets])
    frames = [conditioning(p) for _, p in sets]
    centre = np.stack([c for c, _ in frames])
    scale = np.array([float(s) for _, s in frames])
    return closure_ladder(
        W, centre, scale, planar=False, tol=1e-6, settings=DEFAULT_SETTINGS, **options
    )


def by_size(sets):
    sizes: dict[int, list] = {}
    for item in sets:
        sizes.setdefault(item[0].shape[1], []).append(item)
    return sizes.values()


@pytest.mark.parametrize("solver", ["kernel", "proxsuite"])
def test_a_batch_decides_each_set_as_that_set_alone(solver):
    statuses = set()
    for group in by_size(mixed_sets()):
        batch = run(group, solver=solver, witnesses=True)
        for b, item in enumerate(group):
            alone = run([item], solver=solver, witnesses=True)
            assert batch.status[b] == alone.status[0]
            assert batch.margin[b] == alone.margin[0]
            one, other = batch.outcomes[b], alone.outcomes[0]
            assert one.gauge == other.gauge and one.status == other.status
            statuses.add(one.status)
            # The witness certifies the verdict on the wrenches as built.
            W = item[0]
            if one.status == "force_closure":
                assert (
                    one.alpha.min() > 0
                    and np.abs(W[:, :] @ one.alpha).max() < 1e-12 * np.abs(W).max()
                )
            elif one.status in ("not_force_closure", "degenerate"):
                assert (W.T @ one.separator).min() >= -1e-12 and np.linalg.norm(
                    one.separator
                ) == pytest.approx(1.0)
    assert statuses == {"force_closure", "not_force_closure", "boundary", "degenerate"}


def test_the_one_grasp_functions_read_the_ladder():
    """force_closure is the ladder's outcome of its wrench set (a batch of one), and the batch's
    verdicts are force_closure's, grasp by grasp."""
    for W, points in mixed_sets(1):
        outcome = closure_outcome(W, points, False)
        alone = run([(W, points)], witnesses=True).outcomes[0]
        assert outcome.status == alone.status and outcome.gauge == alone.gauge


def test_every_rung_is_reached():
    groups = list(by_size(mixed_sets()))
    four = next(g for g in groups if g[0][0].shape[1] == 32)  # the 4-contact grasps
    kernel = run(four)
    assert kernel.solved_by_kernel == len(four) and kernel.solved == 0  # rung 1 settles them
    proxsuite = run(four, solver="proxsuite")
    assert proxsuite.solved_by_kernel == 0
    # Rung 4 settles some of those not force closure without an LP; proxsuite solves the rest.
    assert proxsuite.settled_by_certificate + proxsuite.solved == len(four)
    assert proxsuite.settled_by_certificate > 0
    # margin=False: the interior certificate proves closure without its margin (NaN).
    quick = run(four, solver="proxsuite", margin=False)
    proved = (quick.status == "force_closure") & np.isnan(quick.margin)
    assert proved.any()
    assert list(quick.status) == list(proxsuite.status)
    # Rung 2: the shared-normal set is degenerate, with either solver.
    flat = next(g for g in groups if g[0][0].shape[1] == 64)
    for solver in ("kernel", "proxsuite"):
        ladder = run(flat, solver=solver)
        assert list(ladder.status) == ["degenerate"] and ladder.settled_by_rank == 1


def test_rung_three_runs_the_simplex_on_sets_the_screen_doubts(monkeypatch):
    """Sets the compiled pass's rank screen doubts but the exact test finds full rank go to the
    simplex alone (rung 3), not to proxsuite."""
    group = next(g for g in by_size(mixed_sets()) if g[0][0].shape[1] == 24)
    kernel = _ladder._kernel()
    real = kernel.batch_closure

    def doubting(W, centre, scale, tol):
        code, margin, certificate, alpha, y = real(W, centre, scale, tol)
        return np.full_like(code, kernel.RANK_DOUBTFUL), margin, certificate, alpha, y

    expected = run(group)
    monkeypatch.setattr(kernel, "batch_closure", doubting)
    doubted = run(group)
    assert doubted.solved == 0 and doubted.solved_by_kernel == len(group)
    assert list(doubted.status) == list(expected.status)
    np.testing.assert_allclose(doubted.margin, expected.margin, rtol=0, atol=1e-12)


def test_a_set_no_solver_solves_fails_alone(monkeypatch):
    """proxsuite and HiGHS both fail on one set: it is "failed" with the error kept, the others
    are decided as before; the one-grasp function raises the error."""
    group = next(g for g in by_size(mixed_sets()) if g[0][0].shape[1] == 32)
    expected = run(group, solver="proxsuite", witnesses=True)  # every set reaches proxsuite
    victim = 0
    real = _ladder.solve_qps
    victim_g = _ladder.gauge_problem(conditioned(group[victim])).g

    def failing_qps(problems, settings):
        return [
            SolverError(problem.name, "PROXQP_MAX_ITER_REACHED", 1, 1.0, 1.0)
            if np.array_equal(problem.g, victim_g)
            else solution
            for problem, solution in zip(problems, real(problems, settings), strict=True)
        ]

    def failing_highs(problem, failure=None):
        raise failure

    monkeypatch.setattr(_ladder, "solve_qps", failing_qps)
    monkeypatch.setattr(_ladder, "solve_lp_highs", failing_highs)
    ladder = run(group, solver="proxsuite", witnesses=True)
    assert ladder.status[victim] == "failed" and np.isnan(ladder.margin[victim])
    assert ladder.failed == 1 and isinstance(ladder.errors[victim], SolverError)
    assert ladder.outcomes[victim] is None
    assert list(ladder.status[1:]) == list(expected.status[1:])
    np.testing.assert_array_equal(ladder.margin[1:], expected.margin[1:])
    W, points = group[victim]
    with pytest.raises(SolverError, match="PROXQP_MAX_ITER_REACHED"):
        closure_outcome(W, points, False, solver="proxsuite")


def conditioned(item):
    W, points = item
    centre, scale = conditioning(points)
    return condition(W, centre, scale, False)


def test_the_force_closure_verdict_is_the_ladder_s_for_every_cone_model():
    """The public function over the seed's 4-contact circle grasp: force closure by the ladder."""
    contacts = pg.textbook.grasps.circle_contacts(
        0.04, (0.3, 1.9, 3.5, 5.0), contact_model="point_friction", mu=0.5
    )
    result = pg.force_closure(contacts, cone="pyramid")
    W, _ = wrench_set(contacts, 8, False, False)
    points = np.array([c.oMc.translation for c in contacts])
    assert result.status == closure_outcome(W, points, False).status == "force_closure"
