"""Throughput of pingrasp's batch grasp scoring against the per-grasp loops other tools use.

Candidates: random 3- and 4-contact grasps with point contacts with friction (mu = 0.5, 8-edge
pyramids): points uniform on a sphere of radius 5 cm, inward normals tilted by Gaussian noise
(sigma 0.35 before normalisation), half with 3 contacts and half with 4. Every rate below is measured
in this run, on this machine.

- closure: ``score_grasps(..., margin=False, epsilon=False)`` (verdicts) and with ``margin=True``,
  against a loop of scipy ``linprog`` (HiGHS) on max t s.t. W a = 0, sum a = 1, a >= t, plus a
  rank check, per grasp.
- epsilon: ``score_grasps(..., epsilon=True)`` against a loop of scipy ``ConvexHull`` per grasp
  (QhullError read as epsilon = 0, the way existing tools do it).
- forces: ``batch_optimal_contact_forces`` against a loop of cold proxsuite solves of the same QP
  (one ``proxqp.dense.QP`` per grasp, default settings), on the force-closure grasps, holding 1 kg
  against gravity.

- exact-kernel keys (the issue's baselines, wrenches built vectorised with no Contact objects):
  ``closure_vs_highspy`` and ``margin_vs_highspy``: ``score_grasps`` against one reused
  ``highspy.Highs`` object solving the compact 6-variable dual per grasp (the margin comes with the
  verdict, so both use the same loop); ``forces_vs_daqp``: ``batch_optimal_contact_forces`` against
  a plain ``daqp.solve`` loop of the same QP; ``epsilon_vs_qhull``: pingrasp's epsilon against
  ``ConvexHull`` on the same force-closure grasps; ``us_per_grasp_closure``,
  ``us_per_grasp_forces``; ``us_single_force_closure`` (median latency of one call on a
  three-finger grasp, building its three ``Contact`` objects inside the call) and
  ``us_single_forces`` (one optimal_contact_forces call);
  ``peak_kb_per_grasp`` (tracemalloc's peak beyond inputs and outputs
  while scoring ``--memory`` grasps in chunks).

The baseline loops run on a subset (``--baseline``) to keep the run short; rates are per grasp.

    python benchmarks/bench_quality.py            # the table
    python benchmarks/bench_quality.py --json     # the table, then one JSON line
    python benchmarks/bench_quality.py --large 1000000 --json   # one million grasps (below)

``--large N`` (not in CI: minutes) scores N four-contact grasps with epsilon in one
``score_grasps`` call, ``cone="pyramid"`` (the compiled kernels), serially and then on a
``ProcessPoolExecutor`` of 2 workers, and reports the time, the process's peak resident memory
(``getrusage``, inputs included), tracemalloc's peak beyond inputs and outputs per grasp (on at
most 100,000 of them: tracemalloc slows every allocation), the executor's
speed-up, the verdicts' agreement, and the time the default exact cones would take, from a
2,000-grasp sample (``large_*`` keys).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np
from proxsuite import proxqp
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, QhullError

import pingrasp as pg
from pingrasp.analysis._force_qp import block_halfspaces
from pingrasp.analysis.batch import batch_primitive_wrenches
from pingrasp.core._wrench import condition, conditioning

MU, EDGES, RADIUS, TORQUE_SCALE = 0.5, 8, 0.05, 1.0 / 0.05


def candidates(num: int, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    points = rng.normal(size=(num, n, 3))
    points *= RADIUS / np.linalg.norm(points, axis=-1, keepdims=True)
    normals = -points / RADIUS + 0.35 * rng.normal(size=(num, n, 3))
    normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
    return points, normals


def linprog_closure(points: np.ndarray, normals: np.ndarray) -> bool:
    contacts = [
        pg.Contact.from_point_normal(p, n, "point_friction", MU)
        for p, n in zip(points, normals, strict=True)
    ]
    W = pg.primitive_wrenches(contacts, cone_edges=EDGES)
    d, k = W.shape
    if np.linalg.matrix_rank(W) < d:
        return False
    c = np.zeros(k + 1)
    c[k] = -1.0
    A_eq = np.vstack([np.hstack([W, np.zeros((d, 1))]), np.r_[np.ones(k), 0.0]])
    A_ub = np.hstack([-np.eye(k), np.ones((k, 1))])
    result = linprog(
        c,
        A_ub=A_ub,
        b_ub=np.zeros(k),
        A_eq=A_eq,
        b_eq=np.r_[np.zeros(d), 1.0],
        bounds=[(None, None)] * (k + 1),
        method="highs",
    )
    return result.status == 0 and -k * result.fun > 1e-6


def hull_epsilon(points: np.ndarray, normals: np.ndarray) -> float:
    contacts = [
        pg.Contact.from_point_normal(p, n, "point_friction", MU)
        for p, n in zip(points, normals, strict=True)
    ]
    W = pg.primitive_wrenches(contacts, cone_edges=EDGES)
    W[3:] *= TORQUE_SCALE
    try:
        offsets = -ConvexHull(W.T).equations[:, -1]
    except QhullError:
        return 0.0
    return float(offsets.min()) if (offsets > 0).all() else 0.0


def cold_proxsuite_forces(points: np.ndarray, normals: np.ndarray, wrench: np.ndarray) -> float:
    """Minimum force norm from one cold proxsuite solve (default settings); NaN if not solved."""
    contacts = [
        pg.Contact.from_point_normal(p, n, "point_friction", MU)
        for p, n in zip(points, normals, strict=True)
    ]
    G = pg.grasp_map(contacts)
    C = block_halfspaces(contacts, EDGES, False)
    m = G.shape[1]
    qp = proxqp.dense.QP(m, 6, C.shape[0])
    qp.settings.eps_abs = 1e-9
    qp.init(
        np.eye(m), np.zeros(m), G, -wrench, C, np.zeros(C.shape[0]), np.full(C.shape[0], np.inf)
    )
    qp.solve()
    solved = qp.results.info.status == proxqp.PROXQP_SOLVED
    return float(np.linalg.norm(qp.results.x)) if solved else float("nan")


def vectorised_wrenches(points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Primitive wrenches (B, 6, k), conditioned (torques about the centroid / spread), no Contact."""
    _, W = batch_primitive_wrenches(points, normals, mu=MU, cone_edges=EDGES)
    centre, scale = conditioning(points)
    return condition(W, centre, scale, False)


def highspy_margins(W: np.ndarray) -> np.ndarray:
    """The compact dual LP per grasp with one reused Highs object: margin = 1 + k c^T y."""
    import highspy

    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    out = np.empty(len(W))
    for b, w in enumerate(W):
        d, k = w.shape
        centroid = w.mean(axis=1)
        rows = (w - centroid[:, None]).T
        lp = highspy.HighsLp()
        lp.num_col_, lp.num_row_ = d, k
        lp.col_cost_ = centroid
        lp.col_lower_, lp.col_upper_ = np.full(d, -highspy.kHighsInf), np.full(d, highspy.kHighsInf)
        lp.row_lower_, lp.row_upper_ = np.full(k, -highspy.kHighsInf), np.full(k, 1.0 / k)
        lp.a_matrix_.format_ = highspy.MatrixFormat.kRowwise
        lp.a_matrix_.start_ = np.arange(0, d * k + 1, d)
        lp.a_matrix_.index_ = np.tile(np.arange(d), k)
        lp.a_matrix_.value_ = rows.ravel()
        h.passModel(lp)
        h.run()
        out[b] = 1.0 + k * float(centroid @ np.asarray(h.getSolution().col_value))
    return out


def daqp_loop(G: np.ndarray, C: np.ndarray, wrench: np.ndarray) -> np.ndarray:
    """Minimum-norm forces per grasp by a plain daqp.solve loop (G (B, 6, m), one C)."""
    import daqp

    m, rows = G.shape[2], C.shape[0]
    norms = np.empty(len(G))
    sense = np.r_[np.full(6, 5), np.zeros(rows)].astype(np.int32)
    upper = np.r_[-wrench, np.full(rows, 1e30)]
    lower = np.r_[-wrench, np.zeros(rows)]
    for b, g in enumerate(G):
        x, _, flag, _ = daqp.solve(np.eye(m), np.zeros(m), np.vstack([g, C]), upper, lower, sense)
        norms[b] = np.linalg.norm(x) if flag == 1 else np.nan
    return norms


def single_call_medians() -> dict:
    """Median latency [us] of one force_closure call on a 3-finger grasp with its three Contact
    objects built from points and normals inside the timed call (as the issue states the target),
    and of one optimal_contact_forces call on built contacts."""
    import timeit

    points = 0.05 * np.array([[1.0, 0, 0], [-0.5, 0.866, 0], [-0.5, -0.866, 0]])
    normals = -points / np.linalg.norm(points, axis=1, keepdims=True)
    gravity = np.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0])

    def contacts():
        return [
            pg.Contact.from_point_normal(p, n, "point_friction", MU)
            for p, n in zip(points, normals, strict=True)
        ]

    pg.force_closure(contacts(), cone="pyramid")
    pg.optimal_contact_forces(contacts(), gravity)
    closure = timeit.repeat(
        lambda: pg.force_closure(contacts(), cone="pyramid"), number=200, repeat=7
    )
    forces = timeit.repeat(
        lambda: pg.optimal_contact_forces(contacts(), gravity), number=200, repeat=7
    )
    return {
        "us_single_force_closure": 1e6 * float(np.median(closure)) / 200,
        "us_single_forces": 1e6 * float(np.median(forces)) / 200,
    }


def peak_kb_per_grasp(num: int, rng: np.random.Generator) -> float:
    """tracemalloc's peak while scoring ``num`` 4-contact grasps, beyond inputs and outputs, per grasp."""
    import tracemalloc

    points, normals = candidates(num, 4, rng)
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    scores = pg.score_grasps(
        points, normals, mu=MU, cone="pyramid", cone_edges=EDGES, epsilon=False
    )
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    outputs = sum(
        a.nbytes for a in (scores.is_force_closure, scores.margin, scores.epsilon, scores.status)
    )
    return (peak - base - outputs) / num / 1024


def rate(seconds: float, count: int) -> float:
    return count / seconds


def loop(function, points: np.ndarray, normals: np.ndarray, indices: np.ndarray, *extra) -> list:
    """The per-grasp baseline: ``function`` called on each grasp in turn."""
    return [function(points[b], normals[b], *extra) for b in indices]


def timed(function, *args, **kwargs):
    start = time.perf_counter()
    value = function(*args, **kwargs)
    return value, time.perf_counter() - start


#: Runs of each side of the kernel keys; the fastest counts (this shared VM's runs vary by up to 2x,
#: and a slow run says more about the neighbours than about the code).
REPEATS = 5


def best_of(repeats: int, function, *args, **kwargs):
    """``timed``, the fastest of ``repeats`` runs (as timeit does: this machine is a shared VM, and
    single runs vary by up to 50 %). Used on both sides of every kernel ratio."""
    runs = [timed(function, *args, **kwargs) for _ in range(repeats)]
    return runs[0][0], min(t for _, t in runs)


def large_run(num: int, seed: int) -> dict:
    """``--large``: ``num`` four-contact grasps scored at once (module docstring)."""
    import resource
    import tracemalloc

    from pingrasp._processes import worker_pool

    rng = np.random.default_rng(seed)
    points, normals = candidates(num, 4, rng)
    options = dict(mu=MU, cone="pyramid", cone_edges=EDGES, object_radius=RADIUS)
    pg.score_grasps(points[:4096], normals[:4096], **options)  # the kernels loaded
    serial, t_serial = timed(pg.score_grasps, points, normals, **options)
    rss_gb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # ru_maxrss is in KiB
    # tracemalloc slows every allocation, so it watches a run of its own (at most 100,000 grasps).
    few = slice(0, min(num, 100_000))
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    watched = pg.score_grasps(points[few], normals[few], **options)
    peak = tracemalloc.get_traced_memory()[1] - base
    tracemalloc.stop()
    outputs = sum(
        a.nbytes
        for a in (watched.is_force_closure, watched.margin, watched.epsilon, watched.status)
    )
    with worker_pool(2) as executor:
        pg.score_grasps(points[:8192], normals[:8192], executor=executor, **options)  # warm
        pooled, t_pool = timed(
            pg.score_grasps, points, normals, executor=executor, chunk_size=65536, **options
        )
    sample = slice(0, 2000)
    _, t_exact = timed(
        pg.score_grasps, points[sample], normals[sample], mu=MU, object_radius=RADIUS
    )
    return {
        "large_grasps": num,
        "large_s": t_serial,
        "large_us_per_grasp": 1e6 * t_serial / num,
        "large_force_closure_share": float(serial.is_force_closure.mean()),
        "large_peak_rss_gb": rss_gb,
        "large_traced_kb_per_grasp_beyond_io": (peak - outputs) / len(watched.epsilon) / 1024,
        "large_s_2_workers": t_pool,
        "large_speedup_2_workers": t_serial / t_pool,
        "large_agree": bool(
            np.array_equal(serial.is_force_closure, pooled.is_force_closure)
            and np.array_equal(serial.epsilon, pooled.epsilon, equal_nan=True)
        ),
        "large_exact_estimate_s": t_exact / 2000 * num,
    }


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grasps", type=int, default=10_000, help="candidates scored by pingrasp")
    parser.add_argument("--baseline", type=int, default=600, help="candidates per baseline loop")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--memory", type=int, default=200_000, help="grasps of the memory measure")
    parser.add_argument("--json", action="store_true", help="end with one JSON line of the ratios")
    parser.add_argument(
        "--large", type=int, default=0, metavar="N", help="only the N-grasp run (module docstring)"
    )
    args = parser.parse_args(argv)
    if args.large:
        result = large_run(args.large, args.seed)
        for key, value in result.items():
            print(f"{key}: {value:.4g}" if isinstance(value, float) else f"{key}: {value}")
        if args.json:
            print(json.dumps(result))
        return result
    if args.grasps < 2 or args.baseline < 2:
        parser.error("--grasps and --baseline must be at least 2")

    rng = np.random.default_rng(args.seed)
    groups = [
        candidates(args.grasps // 2, 3, rng),
        candidates(args.grasps - args.grasps // 2, 4, rng),
    ]
    gravity = np.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0])
    # Load the compiled kernels (numba's cache) and daqp before timing anything.
    warm_points, warm_normals = candidates(2000, 4, np.random.default_rng(args.seed + 1))
    warm = pg.score_grasps(
        warm_points, warm_normals, mu=MU, cone="pyramid", cone_edges=EDGES, epsilon=False
    )
    held = warm.is_force_closure  # (enough grasps for the kernels' parallel loops too)
    pg.batch_optimal_contact_forces(warm_points[held], warm_normals[held], gravity, mu=MU)
    pg.batch_optimal_contact_forces(warm_points[:4], warm_normals[:4], gravity, mu=MU)
    agreement = {"closure": True, "epsilon": True, "forces": True}
    baseline_failures = ours_failures = 0
    totals = {"verdict": 0.0, "margin": 0.0, "epsilon": 0.0, "forces": 0.0}
    base = {"linprog": 0.0, "hull": 0.0, "cold": 0.0}
    counts = {"verdict": 0, "forces": 0, "linprog": 0, "hull": 0, "cold": 0}
    for points, normals in groups:
        num = len(points)
        fast, t = timed(
            pg.score_grasps,
            points,
            normals,
            mu=MU,
            cone="pyramid",
            cone_edges=EDGES,
            margin=False,
            epsilon=False,
        )
        totals["verdict"] += t
        full, t = timed(
            pg.score_grasps, points, normals, mu=MU, cone="pyramid", cone_edges=EDGES, epsilon=False
        )
        totals["margin"] += t
        eps, t = timed(
            pg.score_grasps,
            points,
            normals,
            mu=MU,
            cone="pyramid",
            cone_edges=EDGES,
            torque_scale=TORQUE_SCALE,
            margin=False,
        )
        totals["epsilon"] += t
        counts["verdict"] += num
        closure = np.flatnonzero(fast.is_force_closure)
        forces, t = timed(
            pg.batch_optimal_contact_forces,
            points[closure],
            normals[closure],
            gravity,
            mu=MU,
            cone_edges=EDGES,
        )
        totals["forces"] += t
        counts["forces"] += len(closure)

        subset = np.arange(min(args.baseline // 2, num))
        verdicts, t = timed(loop, linprog_closure, points, normals, subset)
        base["linprog"] += t
        counts["linprog"] += len(subset)
        agreement["closure"] &= bool(np.array_equal(verdicts, fast.is_force_closure[subset]))
        agreement["closure"] &= bool(np.array_equal(fast.is_force_closure, full.is_force_closure))
        epsilons, t = timed(loop, hull_epsilon, points, normals, subset)
        base["hull"] += t
        counts["hull"] += len(subset)
        agreement["epsilon"] &= bool(
            np.allclose(epsilons, eps.epsilon[subset], rtol=1e-7, atol=1e-12)
        )
        few = closure[: max(1, args.baseline // 4)]
        norms, t = timed(loop, cold_proxsuite_forces, points, normals, few, gravity)
        base["cold"] += t
        counts["cold"] += len(few)
        # Every force-closure grasp can hold any wrench: pingrasp must find forces for all, and the
        # same smallest forces as the baseline wherever the baseline's solve succeeded.
        norms = np.array(norms)
        baseline_failures += int(np.isnan(norms).sum())
        ours_failures += sum(not f.feasible for f in forces)
        ours = np.array([forces[i].norm for i in range(len(few))])
        agreement["forces"] &= all(f.feasible for f in forces) and bool(
            np.allclose(ours[~np.isnan(norms)], norms[~np.isnan(norms)], rtol=1e-5)
        )

    # --- exact kernels against the baselines (same run, vectorised wrenches) -------------
    ours_closure = ours_forces = theirs_closure = theirs_forces = 0.0
    n_closure = n_forces = n_theirs = n_theirs_forces = 0
    eps_ours = eps_qhull = 0.0
    for points, normals in groups:
        scores, t = best_of(
            REPEATS,
            pg.score_grasps,
            points,
            normals,
            mu=MU,
            cone="pyramid",
            cone_edges=EDGES,
            epsilon=False,
        )
        ours_closure += t
        n_closure += len(points)
        subset = np.arange(min(args.baseline, len(points)))
        W = vectorised_wrenches(points[subset], normals[subset])
        margins, t = best_of(REPEATS, highspy_margins, W)
        theirs_closure += t
        n_theirs += len(subset)
        agreement["closure"] &= bool(
            np.array_equal(margins > 1e-6, scores.is_force_closure[subset])
        )
        closure = np.flatnonzero(scores.is_force_closure)
        forces, t = best_of(
            REPEATS,
            pg.batch_optimal_contact_forces,
            points[closure],
            normals[closure],
            gravity,
            mu=MU,
            cone_edges=EDGES,
        )
        ours_forces += t
        n_forces += len(closure)
        few = closure[: args.baseline]
        G, _ = batch_primitive_wrenches(points[few], normals[few], mu=MU, cone_edges=EDGES)
        C = block_halfspaces(
            [
                pg.Contact.from_point_normal(p, n, "point_friction", MU)
                for p, n in zip(points[0], normals[0], strict=True)
            ],
            EDGES,
            False,
        )
        norms, t = best_of(REPEATS, daqp_loop, G, C, gravity)
        theirs_forces += t
        n_theirs_forces += len(few)
        ok = ~np.isnan(norms)
        agreement["forces"] &= bool(
            np.allclose([forces[i].norm for i in range(len(few))], norms, rtol=1e-5, equal_nan=True)
            or ok.sum() == 0
        )
        fc = closure[: args.baseline]
        _, t = best_of(
            REPEATS,
            pg.score_grasps,
            points[fc],
            normals[fc],
            mu=MU,
            cone="pyramid",
            cone_edges=EDGES,
            torque_scale=TORQUE_SCALE,
        )
        eps_ours += t
        _, t = best_of(REPEATS, loop, hull_epsilon, points, normals, fc)
        eps_qhull += t
    kernel = {
        "closure_vs_highspy": (n_closure / ours_closure) / (n_theirs / theirs_closure),
        "margin_vs_highspy": (n_closure / ours_closure) / (n_theirs / theirs_closure),
        "forces_vs_daqp": (n_forces / ours_forces) / (n_theirs_forces / theirs_forces),
        "epsilon_vs_qhull": eps_qhull / eps_ours,
        "us_per_grasp_closure": 1e6 * ours_closure / n_closure,
        "us_per_grasp_forces": 1e6 * ours_forces / n_forces,
        "peak_kb_per_grasp": peak_kb_per_grasp(args.memory, rng),
        **single_call_medians(),
    }
    print(
        f"exact kernels: closure {kernel['us_per_grasp_closure']:.1f} us/grasp "
        f"({kernel['closure_vs_highspy']:.1f}x a reused highspy), forces "
        f"{kernel['us_per_grasp_forces']:.1f} us/grasp ({kernel['forces_vs_daqp']:.2f}x a daqp loop), "
        f"epsilon {kernel['epsilon_vs_qhull']:.2f}x qhull on the same grasps, peak "
        f"{kernel['peak_kb_per_grasp']:.3f} KB/grasp over {args.memory} grasps"
    )

    ratios = {
        "closure_speedup": rate(totals["verdict"], counts["verdict"])
        / rate(base["linprog"], counts["linprog"]),
        "margin_speedup": rate(totals["margin"], counts["verdict"])
        / rate(base["linprog"], counts["linprog"]),
        "epsilon_speedup": rate(totals["epsilon"], counts["verdict"])
        / rate(base["hull"], counts["hull"]),
        "forces_speedup": rate(totals["forces"], counts["forces"])
        / rate(base["cold"], counts["cold"]),
    }
    rows = [
        (
            "closure verdict",
            totals["verdict"],
            counts["verdict"],
            "linprog loop",
            base["linprog"],
            counts["linprog"],
        ),
        (
            "closure + margin",
            totals["margin"],
            counts["verdict"],
            "linprog loop",
            base["linprog"],
            counts["linprog"],
        ),
        (
            "closure + epsilon",
            totals["epsilon"],
            counts["verdict"],
            "ConvexHull loop",
            base["hull"],
            counts["hull"],
        ),
        (
            "optimal forces",
            totals["forces"],
            counts["forces"],
            "cold proxsuite loop",
            base["cold"],
            counts["cold"],
        ),
    ]
    print(
        f"{'task':<18} {'pingrasp [grasps/s]':>20} {'baseline':<20} {'[grasps/s]':>11} {'speed-up':>9}"
    )
    for (task, t, n, name, bt, bn), ratio in zip(rows, ratios.values(), strict=True):
        print(f"{task:<18} {rate(t, n):>20,.0f} {name:<20} {rate(bt, bn):>11,.0f} {ratio:>8.1f}x")
    agree = all(agreement.values())
    print(
        f"verdicts agree: {agree} {agreement}  ({counts['verdict']} candidates, baselines on "
        f"{counts['linprog']}; the cold proxsuite loop failed on {baseline_failures} of "
        f"{counts['cold']} force problems, pingrasp on {ours_failures} of {counts['forces']})"
    )
    summary = {
        **{k: round(v, 2) for k, v in ratios.items()},
        **{k: round(v, 3) for k, v in kernel.items()},
        "verdicts_agree": agree,
    }
    if args.json:
        print(json.dumps(summary))
    return summary


if __name__ == "__main__":
    # Time the compiled kernels, never their Python code (pingrasp.core._jit).
    os.environ.setdefault("PINGRASP_COMPILE", "always")
    main()
