"""Batch scoring equals the one-grasp functions, grasp by grasp; the shortcuts are sound."""

from __future__ import annotations

import numpy as np
import pytest

import pingrasp as pg
from pingrasp.analysis._ladder import interior_certified, separated
from pingrasp.analysis.batch import batch_primitive_wrenches

from .test_closure import linprog_closure, linprog_margin


def candidates(seed: int, num: int, n: int, planar: bool = False):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(num, n, 3))
    if planar:
        points[..., 2] = 0.0
    points *= 0.05 / np.linalg.norm(points, axis=-1, keepdims=True)
    normals = -points / 0.05 + 0.35 * rng.normal(size=(num, n, 3))
    if planar:
        normals[..., 2] = 0.0
    normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
    return points, normals


def contacts_of(points, normals, contact_model, mu, torsion_mu=0.0):
    return [
        pg.Contact.from_point_normal(p, n, contact_model, mu, torsion_mu)
        for p, n in zip(points, normals, strict=True)
    ]


@pytest.mark.parametrize(
    ("contact_model", "n", "planar"),
    [
        ("point_friction", 3, False),
        ("point_friction", 4, False),
        ("soft_finger", 3, False),
        ("frictionless", 7, False),
        ("point_friction", 2, True),
        ("frictionless", 4, True),
    ],
)
@pytest.mark.parametrize("solver", ["kernel", "proxsuite"])
@pytest.mark.parametrize("cone", ["exact", "pyramid"])
def test_score_grasps_equals_single_grasp_functions(contact_model, n, planar, solver, cone):
    points, normals = candidates(n, 80, n, planar)
    scores = pg.score_grasps(
        points,
        normals,
        mu=0.5,
        contact_model=contact_model,
        cone=cone,
        torque_scale=20.0,
        torsion_mu=0.003,
        planar=planar,
        solver=solver,
    )
    settled = scores.settled_by_rank + scores.settled_by_certificate
    assert settled + scores.solved + scores.solved_by_kernel == 80
    for b in range(80):
        contacts = contacts_of(points[b], normals[b], contact_model, 0.5, 0.003)
        # The single function with the other solver: kernel and proxsuite checked one by the other.
        other = "proxsuite" if solver == "kernel" else "kernel"
        single = pg.force_closure(contacts, cone=cone, planar=planar, solver=other)
        assert scores.is_force_closure[b] == single.is_force_closure
        assert scores.status[b] == single.status
        assert scores.margin[b] == pytest.approx(single.margin, abs=1e-6)
        eps = pg.ferrari_canny(contacts, cone=cone, planar=planar, torque_scale=20.0).epsilon
        assert scores.epsilon[b] == pytest.approx(eps, rel=1e-9, abs=1e-12)
    assert scores.is_force_closure.any() and not scores.is_force_closure.all()


def test_the_exact_batch_is_the_one_grasp_functions_bit_for_bit_and_its_screen_is_sound():
    """The default batch (exact cones) gives each grasp the one-grasp functions' numbers exactly,
    in both modes; the pyramid screen settles most grasps without an exact solve, and every grasp
    it settles is settled the way the exact closure decides it."""
    points, normals = candidates(7, 120, 4)
    for margin in (True, False):
        scores = pg.score_grasps(points, normals, mu=0.5, object_radius=0.05, margin=margin)
        assert scores.settled_by_certificate + scores.solved == 120
        assert scores.settled_by_certificate > 40
        for b in range(120):
            contacts = contacts_of(points[b], normals[b], "point_friction", 0.5, 0.0)
            single = pg.force_closure(contacts)
            assert scores.is_force_closure[b] == single.is_force_closure
            assert scores.status[b] == single.status
            if margin or not single.is_force_closure:
                assert scores.margin[b] == single.margin
            else:  # the screen certified closure without the exact margin, or it was solved
                assert np.isnan(scores.margin[b]) or scores.margin[b] == single.margin
            assert scores.epsilon[b] == pg.ferrari_canny(contacts, object_radius=0.05).epsilon
    assert 0 < scores.is_force_closure.sum() < 120


def test_screening_mode_gives_the_same_verdicts():
    points, normals = candidates(1, 200, 4)
    full = pg.score_grasps(points, normals, mu=0.5, epsilon=False, solver="proxsuite")
    fast = pg.score_grasps(points, normals, mu=0.5, epsilon=False, margin=False, solver="proxsuite")
    np.testing.assert_array_equal(full.is_force_closure, fast.is_force_closure)
    assert fast.solved < full.solved
    known = ~np.isnan(fast.margin)
    np.testing.assert_allclose(fast.margin[known], full.margin[known], atol=1e-9)
    assert np.isnan(fast.margin[fast.is_force_closure]).any()
    assert np.isnan(full.epsilon).all()


def test_certificates_never_lie():
    """Every grasp the shortcuts settle is settled the way linprog decides it."""
    points, normals = candidates(2, 150, 4)
    _, W = batch_primitive_wrenches(points, normals, mu=0.5)
    outside = separated(W)
    inside = interior_certified(W)
    assert outside.any() and inside.any()
    assert not (outside & inside).any()
    for b in np.flatnonzero(outside | inside):
        assert linprog_closure(W[b]) == bool(inside[b])
        if inside[b]:
            assert linprog_margin(W[b]) > 1e-6


def test_batch_optimal_forces_equal_single():
    points, normals = candidates(3, 40, 3)
    gravity = np.array([0.0, 0.0, -2.0, 0.0, 0.0, 0.0])
    results = pg.batch_optimal_contact_forces(points, normals, gravity, mu=0.6)
    feasible = 0
    for b, result in enumerate(results):
        single = pg.optimal_contact_forces(
            contacts_of(points[b], normals[b], "point_friction", 0.6), gravity
        )
        assert result.feasible == single.feasible
        feasible += result.feasible
        if result.feasible:
            np.testing.assert_allclose(result.forces, single.forces, atol=1e-6)
        else:
            assert result.residual == pytest.approx(single.residual, rel=1e-5)
    assert 0 < feasible < len(results)
    per_grasp = np.tile(gravity, (40, 1))
    again = pg.batch_optimal_contact_forces(points, normals, per_grasp, mu=0.6)
    assert [r.feasible for r in again] == [r.feasible for r in results]


def test_batch_planar_forces_and_errors():
    points, normals = candidates(4, 10, 3, planar=True)
    results = pg.batch_optimal_contact_forces(
        points, normals, [0.0, -1.0, 0.0], mu=0.5, planar=True
    )
    for b, result in enumerate(results):
        single = pg.optimal_contact_forces(
            contacts_of(points[b], normals[b], "point_friction", 0.5), [0.0, -1.0, 0.0], planar=True
        )
        assert result.feasible == single.feasible
        if not single.feasible:  # the planar grasps' own edge matrices certify them
            np.testing.assert_allclose(result.certificate, single.certificate, atol=1e-9)
    assert not all(r.feasible for r in results)
    with pytest.raises(pg.ShapeError):
        pg.batch_optimal_contact_forces(points, normals, np.zeros((3, 3)), mu=0.5, planar=True)
    with pytest.raises(pg.InvalidFrictionError):
        pg.score_grasps(points, normals, mu=-1.0)
    with pytest.raises(pg.InvalidInputError):
        pg.score_grasps(points, normals, mu=0.5, norm="L7")
    with pytest.raises(pg.ShapeError):
        pg.score_grasps(points[0], normals[0], mu=0.5)
    bad = normals.copy()
    bad[0, 0] = 0.0
    with pytest.raises(pg.InvalidNormalError):
        pg.score_grasps(points, bad, mu=0.5)


def test_empty_batches_give_empty_results():
    empty = np.zeros((0, 3, 3))
    for planar in (False, True):
        scores = pg.score_grasps(empty, empty, mu=0.5, planar=planar)
        assert scores.is_force_closure.shape == scores.margin.shape == scores.epsilon.shape == (0,)
    forces = pg.batch_optimal_contact_forces(empty, empty, np.zeros(6), mu=0.5)
    assert len(forces) == 0 and list(forces) == [] and forces.forces.shape == (0, 9)


def test_a_forking_process_pool_is_refused_with_the_remedy(tmp_path):
    """A ProcessPoolExecutor that forks can hang its workers (pingrasp._processes): refused before
    any work is sent, with the context to pass instead; a spawning one is taken."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    points, normals = candidates(4, 8, 4)
    fork = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(max_workers=1, mp_context=fork) as executor:
        for call in (
            lambda: pg.score_grasps(points, normals, mu=0.5, executor=executor),
            lambda: pg.batch_optimal_contact_forces(
                points, normals, [0, 0, -1.0, 0, 0, 0], mu=0.5, executor=executor
            ),
            lambda: pg.plan_dataset(["sphere"], out=tmp_path / "run", executor=executor),
        ):
            with pytest.raises(pg.InvalidInputError, match="get_context\\('spawn'\\)"):
                call()
        assert not executor._processes  # nothing was forked
    assert not (tmp_path / "run").exists()  # refused before the out folder was made


def test_chunks_and_executors_give_the_same_scores_bit_for_bit():
    from pingrasp._processes import worker_pool

    points, normals = candidates(4, 300, 4)
    serial = pg.score_grasps(points, normals, mu=0.5, torque_scale=20.0)
    chunked = pg.score_grasps(points, normals, mu=0.5, torque_scale=20.0, chunk_size=37)
    with worker_pool(2) as executor:
        parallel = pg.score_grasps(
            points, normals, mu=0.5, torque_scale=20.0, executor=executor, chunk_size=64
        )
        forces = pg.batch_optimal_contact_forces(
            points, normals, [0, 0, -1.0, 0, 0, 0], mu=0.5, executor=executor, chunk_size=64
        )
    for other in (chunked, parallel):
        for field in ("is_force_closure", "margin", "epsilon", "status"):
            np.testing.assert_array_equal(getattr(other, field), getattr(serial, field))
    alone = pg.batch_optimal_contact_forces(points, normals, [0, 0, -1.0, 0, 0, 0], mu=0.5)
    assert [r.status for r in forces] == [r.status for r in alone]
    for a, b in zip(forces, alone, strict=True):
        np.testing.assert_array_equal(a.forces, b.forces)


def listening_addresses() -> list[tuple[str, int]]:
    """The (host, port) of every TCP socket this process and its children listen on."""
    import psutil

    me = psutil.Process()
    found = []
    for proc in [me, *me.children(recursive=True)]:
        for conn in proc.net_connections(kind="inet"):
            if conn.status == psutil.CONN_LISTEN:
                found.append((conn.laddr.ip, conn.laddr.port))
    return found


def test_a_dask_cluster_on_loopback_gives_the_same_scores():
    distributed = pytest.importorskip("distributed")
    points, normals = candidates(5, 200, 3)
    serial = pg.score_grasps(points, normals, mu=0.5, torque_scale=20.0)
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address="127.0.0.1:0",
    ) as cluster:
        with distributed.Client(cluster) as client:
            remote = pg.score_grasps(
                points, normals, mu=0.5, torque_scale=20.0, executor=client, chunk_size=50
            )
            listening = listening_addresses()
    # The scheduler, its HTTP server and the workers all listen on loopback only.
    assert listening and all(host == "127.0.0.1" for host, _ in listening), listening
    for field in ("is_force_closure", "margin", "epsilon", "status"):
        np.testing.assert_array_equal(getattr(remote, field), getattr(serial, field))


def test_linf_epsilon_of_a_batch_equals_the_single_grasp_function():
    """norm="Linf" builds the Minkowski sum of the cones' edges: the same epsilon as
    ferrari_canny(norm="Linf") grasp by grasp."""
    points, normals = candidates(4, 6, 3)
    scores = pg.score_grasps(points, normals, mu=0.5, norm="Linf", object_radius=0.05)
    for b in range(len(points)):
        single = pg.ferrari_canny(
            contacts_of(points[b], normals[b], "point_friction", 0.5),
            norm="Linf",
            object_radius=0.05,
        )
        assert scores.epsilon[b] == pytest.approx(single.epsilon, rel=1e-9, abs=1e-12)
        assert bool(scores.is_force_closure[b]) == (single.epsilon > 0)
    assert np.any(scores.epsilon > 0)


def test_batch_inputs_that_do_not_fit_are_refused():
    points, normals = candidates(5, 4, 3)
    with pytest.raises(pg.ShapeError, match="mu"):
        pg.score_grasps(points, normals, mu=np.full(3, 0.5))
    with pytest.raises(pg.ShapeError, match="inward_normals"):
        pg.score_grasps(points, normals[:, :2], mu=0.5)
    with pytest.raises(pg.InvalidInputError, match="needs mu"):
        pg.score_grasps(points, normals)
    with pytest.raises(pg.InvalidInputError, match="convention"):
        pg.score_grasps(points, normals, mu=0.5, convention="graspit2")
    with pytest.raises(pg.InvalidInputError, match="spatial L1 epsilon"):
        pg.score_grasps(points, normals, mu=0.5, convention="dexnet", norm="Linf")
    with pytest.raises(pg.ShapeError, match="external_wrenches"):
        pg.batch_optimal_contact_forces(points, normals, mu=0.5, external_wrenches=np.ones((3, 6)))
    with pytest.raises(pg.InvalidInputError, match="solver"):
        pg.batch_optimal_contact_forces(points, normals, np.zeros(6), mu=0.5, solver="cvxopt")


def test_scores_and_forces_are_frozen_to_the_arrays_but_leave_the_caller_s_alone():
    """A GraspScores or BatchForces is frozen and so are its arrays (a reader's edit cannot reach
    another reader), while the arrays it was built from, the caller's, stay writable."""
    points, normals = candidates(3, 6, 4)
    scales = np.full(6, 20.0)
    scores = pg.score_grasps(points, normals, mu=0.5, torque_scale=scales)
    forces = pg.batch_optimal_contact_forces(points, normals, [0, 0, -1.0, 0, 0, 0], mu=0.5)
    batch = pg.GraspBatch.from_arrays(list(points), list(normals), mu=0.5)
    grouped = pg.score_grasps(batch)
    for result in (scores, forces, grouped):
        for value in vars(result).values():
            if isinstance(value, np.ndarray):
                with pytest.raises(ValueError, match="read-only"):
                    value[...] = value
    assert scales.flags.writeable and points.flags.writeable
    margin = np.zeros(2)
    statuses = np.array(["a", "b"], dtype=object)
    built = pg.GraspScores(np.zeros(2, bool), margin, margin.copy(), statuses, margin, 0, 0, 0, 0)
    assert margin.flags.writeable and not built.margin.flags.writeable
