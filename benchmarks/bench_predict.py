"""How well does each analytic grasp metric predict that a grasp holds in simulation?

    python benchmarks/bench_predict.py [--grasps 90] [--engine mujoco] [--protocol dexgraspbench]
        [--duration 2.0] [--workers 2] [--json]

For each shipped hand with fingers (three_finger, allegro) and each shipped object: the planner's
distinct force-closure grasps (``plan_grasps``, ``--grasps`` samples and as many annealing steps)
and ``--grasps`` random closed grasps (``random_grasps``). Each grasp that touches the object is
simulated with :func:`pingrasp.simulate_hold` (by default DexGraspBench's protocol, as the field
reports it: no gravity, a 100 g object, mu 0.6, from the pregrasp to the grasp to the squeeze, then
a push of 10 m/s^2 times the mass in each of 6 directions, 5 cm and 15 degrees; each push
``--duration`` long, in ``--engine``), and scored by every metric pingrasp has, at the same
mu (closure, margin, epsilon in four conventions, robust quality, min-weight, the GWS volume, the
smallest singular value of G and its isotropy). Printed per metric: the ROC AUC of predicting
"held" (over all grasps, and over the force-closure ones only, where the verdict cannot help), and the hold rate of the metric's top
decile; then the time per simulated grasp and per simulated second. The last line with ``--json``
is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time

import numpy as np
from scipy.stats import rankdata

import pingrasp as pg
from pingrasp._processes import worker_pool
from pingrasp.errors import PingraspError, SimulationError
from pingrasp.planning.planner import random_grasps
from pingrasp.scene.scene import SHIPPED_OBJECTS, load_scene

HANDS = ("three_finger", "allegro")
MU = 0.6
METRICS = (
    "closure",
    "margin",
    "epsilon",
    "epsilon_dexnet",
    "epsilon_graspit",
    "epsilon_dexgraspbench",
    "robust_p_closure",
    "robust_epsilon_p5",
    "min_weight",
    "gws_volume",
    "min_singular_value",
    "isotropy",
)


def roc_auc(scores: np.ndarray, labels: np.ndarray) -> float:
    """The probability that a random positive scores above a random negative, ties counting one
    half (the Mann-Whitney U statistic over n+ n-); NaN without both classes."""
    scores, labels = np.asarray(scores, dtype=float), np.asarray(labels, dtype=bool)
    positives, negatives = int(labels.sum()), int((~labels).sum())
    if positives == 0 or negatives == 0:
        return float("nan")
    ranks = rankdata(scores)  # average ranks for ties
    u = ranks[labels].sum() - positives * (positives + 1) / 2
    return float(u / (positives * negatives))


def top_decile_hold_rate(scores: np.ndarray, held: np.ndarray) -> float:
    """The expected fraction held among the tenth of the grasps (at least one) with the highest
    scores, ties at the cut broken at random (so a yes/no verdict gets its tied grasps' mean)."""
    scores, held = np.asarray(scores, dtype=float), np.asarray(held, dtype=float)
    k = max(1, math.ceil(0.1 * len(scores)))
    cut = np.sort(scores)[::-1][k - 1]
    above, tied = scores > cut, scores == cut
    return float((held[above].sum() + (k - above.sum()) * held[tied].mean()) / k)


def metrics_of(scene: pg.Scene, contacts: list) -> dict[str, float]:
    """Every metric of one grasp (0 for fewer than two contacts: no closure possible), from its
    contacts as close_hand made them (point contacts with friction MU)."""
    if len(contacts) < 2:
        return dict.fromkeys(METRICS, 0.0)
    points = np.array([[c.point for c in contacts]])
    normals = np.array([[c.normal for c in contacts]])
    radius, extent = scene.object_radius, scene.object_extent
    row: dict[str, float] = {}
    ours = pg.score_grasps(points, normals, mu=MU, object_radius=radius)
    row["closure"] = float(ours.is_force_closure[0])
    row["margin"] = float(ours.margin[0])
    row["epsilon"] = float(ours.epsilon[0])
    for convention in ("dexnet", "graspit", "dexgraspbench"):
        peer = pg.score_grasps(
            points, normals, mu=MU, object_radius=radius, convention=convention, extent=extent
        )
        row[f"epsilon_{convention}"] = float(peer.epsilon[0])
    robust = pg.robust_quality(
        points, normals, mu=MU, object_radius=radius, seed=0, **pg.DEXNET_DEFAULTS
    )
    row["robust_p_closure"] = float(robust.p_force_closure[0])
    row["robust_epsilon_p5"] = float(robust.epsilon_p5[0])
    row["min_weight"] = float(
        pg.min_weight(points[0], normals[0], mu=MU, object_radius=radius).value
    )
    try:  # the hull's volume is 0 (qhull refuses) when the wrenches are not full dimensional
        row["gws_volume"] = pg.gws_volume(contacts, object_radius=radius)
    except pg.HullError:
        row["gws_volume"] = 0.0
    row["min_singular_value"] = pg.min_singular_value(contacts, object_radius=radius)
    row["isotropy"] = pg.isotropy(contacts, object_radius=radius)
    return {k: (0.0 if not np.isfinite(v) else v) for k, v in row.items()}


def evaluate(task: tuple[str, str, int, float, int, str, str]) -> dict:
    """Plan, sample, score and simulate the grasps of one hand and one object."""
    hand, obj, n, duration, seed, engine, protocol = task
    settings = pg.HoldSettings(push_duration=duration, check_interval=min(0.2, duration))
    scene = load_scene(obj, hand=hand, free_object=True)
    grasps: list[tuple[str, np.ndarray, list]] = []
    plan = pg.plan_grasps(scene, n_samples=n, refine=n, mu=MU, seed=seed)
    for g in plan.grasps:
        grasps.append(("planned", g.scene_q, g.contacts))
    for g in random_grasps(scene, n, seed=seed + 1, mu=MU):
        grasps.append(("random", g.q, g.contacts))
    rows, failed, untouched = [], 0, 0
    sim_seconds = simulated = 0.0
    for source, q, contacts in grasps:
        row = {"hand": hand, "object": obj, "source": source, **metrics_of(scene, contacts)}
        start = time.perf_counter()
        try:
            result = pg.simulate_hold(scene, q, protocol=protocol, engine=engine, settings=settings)
        except SimulationError:
            failed += 1  # the solver or the step failed: no verdict, the grasp is left out
            continue
        except PingraspError:
            untouched += 1  # nothing touches the object: nothing to simulate
            continue
        finally:
            sim_seconds += time.perf_counter() - start
        simulated += result.steps * settings.dt
        row["held"] = bool(result.held)
        rows.append(row)
    return {
        "rows": rows,
        "failed": failed,
        "untouched": untouched,
        "sim_seconds": sim_seconds,
        "simulated_seconds": simulated,
    }


def summarise(rows: list[dict]) -> dict[str, dict[str, float]]:
    held = np.array([r["held"] for r in rows], dtype=bool)
    closure = np.array([r["closure"] for r in rows]) > 0.5
    out: dict[str, dict[str, float]] = {}
    for metric in METRICS:
        scores = np.array([r[metric] for r in rows])
        out[metric] = {
            "auc": roc_auc(scores, held),
            "auc_force_closure": roc_auc(scores[closure], held[closure]),
            "top_decile_held": top_decile_hold_rate(scores, held),
        }
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--grasps",
        type=int,
        default=90,
        help="random grasps (and planner samples) per hand and object",
    )
    parser.add_argument("--duration", type=float, default=2.0, help="length of each push [s]")
    parser.add_argument("--engine", default="mujoco", choices=pg.ENGINES)
    parser.add_argument("--protocol", default="dexgraspbench", choices=pg.PROTOCOLS)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--objects", nargs="*", default=list(SHIPPED_OBJECTS))
    parser.add_argument("--hands", nargs="*", default=list(HANDS))
    parser.add_argument("--json", action="store_true", help="end with one JSON line")
    args = parser.parse_args(argv)
    tasks = [
        (h, o, args.grasps, args.duration, args.seed, args.engine, args.protocol)
        for h in args.hands
        for o in args.objects
    ]
    start = time.perf_counter()
    if args.workers > 1:
        with worker_pool(args.workers) as pool:
            parts = list(pool.map(evaluate, tasks))
    else:
        parts = [evaluate(t) for t in tasks]
    wall = time.perf_counter() - start
    rows = [r for p in parts for r in p["rows"]]
    sim_seconds = sum(p["sim_seconds"] for p in parts)
    simulated = sum(p["simulated_seconds"] for p in parts)
    held = np.array([r["held"] for r in rows], dtype=bool)
    print(
        f"{len(rows)} grasps simulated ({sum(r['source'] == 'planned' for r in rows)} planned), "
        f"{held.mean():.1%} held; {sum(p['failed'] for p in parts)} simulation failures, "
        f"{sum(p['untouched'] for p in parts)} grasps touching nothing left out"
    )
    for hand in args.hands:
        for obj in args.objects:
            mine = [r for r in rows if r["hand"] == hand and r["object"] == obj]
            if mine:
                rate = np.mean([r["held"] for r in mine])
                print(f"  {hand:>13} {obj:>9}: {len(mine):4d} grasps, {rate:6.1%} held")
    summary = summarise(rows)
    print(f"\n{'metric':>22} {'AUC':>6} {'AUC (FC only)':>13} {'top-decile held':>15}")
    for metric, s in summary.items():
        print(
            f"{metric:>22} {s['auc']:6.3f} {s['auc_force_closure']:13.3f} {s['top_decile_held']:15.1%}"
        )
    per_grasp = sim_seconds / max(len(rows), 1)
    per_second = sim_seconds / max(simulated, 1e-12)
    print(
        f"\nsimulation: {per_grasp:.3f} s per grasp, {per_second:.2f} s of compute per simulated "
        f"second (dt 4 ms, {args.workers} workers; wall {wall:.0f} s)"
    )
    if args.json:
        print(
            json.dumps(
                {
                    "grasps": len(rows),
                    "held_rate": float(held.mean()) if len(rows) else float("nan"),
                    "auc_epsilon": summary["epsilon"]["auc"],
                    "auc_closure": summary["closure"]["auc"],
                    "s_per_grasp": per_grasp,
                    "s_per_simulated_second": per_second,
                    "auc": {m: s["auc"] for m, s in summary.items()},
                    "auc_force_closure": {m: s["auc_force_closure"] for m, s in summary.items()},
                    "top_decile_held": {m: s["top_decile_held"] for m, s in summary.items()},
                    "wall_seconds": wall,
                }
            )
        )


if __name__ == "__main__":
    # Time the compiled kernels, never their Python code (pingrasp.core._jit).
    os.environ.setdefault("PINGRASP_COMPILE", "always")
    main()
