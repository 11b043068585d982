"""Grasp planning against plain random sampling at the same number of close_hand calls.

    python benchmarks/bench_plan.py [--samples 100] [--json]

For each shipped hand with fingers (three_finger, allegro) and each shipped object: the planner
(``--samples`` random approach poses, then as many annealing steps) and the baseline (2 x
``--samples`` random approach poses, no annealing), measured in the same run with the same seed.
Printed: distinct force-closure grasps, best and median epsilon, time, closed grasps per second and
where the time goes.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from pingrasp.planning.planner import plan_grasps
from pingrasp.scene.scene import SHIPPED_OBJECTS, load_scene

HANDS = ("three_finger", "allegro")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="end with one JSON line")
    args = parser.parse_args(argv)
    rows = []
    print(
        f"{'hand':>13} {'object':>9} {'distinct':>8} {'best eps':>9} {'median':>8} {'random best':>11} "
        f"{'ratio':>6} {'time [s]':>8} {'closed/s':>8}  time in close/score"
    )
    for hand in HANDS:
        for obj in SHIPPED_OBJECTS:
            scene = load_scene(obj, hand=hand, free_object=True)
            plan = plan_grasps(scene, n_samples=args.samples, refine=args.samples, seed=args.seed)
            baseline = plan_grasps(
                scene, n_samples=2 * args.samples, refine=0, seed=args.seed, random_only=True
            )
            eps = [g.epsilon for g in plan.grasps]
            best = eps[0] if eps else 0.0
            random_best = baseline.grasps[0].epsilon if baseline.grasps else 0.0
            row = {
                "hand": hand,
                "object": obj,
                "distinct_force_closure": len(plan.grasps),
                "best_epsilon": best,
                "median_epsilon": float(np.median(eps)) if eps else 0.0,
                "random_best_epsilon": random_best,
                "random_distinct_force_closure": len(baseline.grasps),
                "ratio": best / random_best if random_best else float("inf"),
                "seconds": plan.elapsed,
                "closed_per_second": plan.closed / plan.elapsed,
                "close_calls": plan.closed + plan.skipped,
                "baseline_close_calls": baseline.closed + baseline.skipped,
                "timings": plan.timings,
            }
            rows.append(row)
            t = plan.timings
            print(
                f"{hand:>13} {obj:>9} {row['distinct_force_closure']:8d} {best:9.4f} "
                f"{row['median_epsilon']:8.4f} {random_best:11.4f} {row['ratio']:6.2f} "
                f"{plan.elapsed:8.1f} {row['closed_per_second']:8.1f}  {t['close']:.1f}/{t['score']:.1f} s"
            )
    if args.json:
        print(json.dumps(rows))


if __name__ == "__main__":
    main()
