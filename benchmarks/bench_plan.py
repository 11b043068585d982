"""Grasp planning against plain random sampling at the same number of close_hand calls.

    python benchmarks/bench_plan.py [--samples 100] [--json] [--bound]

For each shipped hand with fingers (three_finger, allegro) and each shipped object: the planner
(``--samples`` random approach poses, then as many annealing steps) and the baseline (2 x
``--samples`` random approach poses, no annealing), measured in the same run with the same seed.
Printed: distinct force-closure grasps, best and median epsilon, time, closed grasps per second and
where the time goes.

``--bound`` adds how far any planner could go with the three-finger hand on the sphere: a rotation
of the sphere moves no contact (it only turns the pyramids about the normals), so the two finger
spreads and the standoff offset decide the grasp. Printed as multiples of random sampling's best:
the best over a grid of them (25 x 25 spreads over the joints' range, 5 offsets near the best),
the best over 300 object rotations at that grid point, and an upper bound for every rotation (the
pyramids circumscribed about the cones, at the 40 best grid points).
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from pingrasp.analysis.batch import score_grasps
from pingrasp.planning.planner import _Candidate, _Planner, plan_grasps
from pingrasp.scene.scene import SHIPPED_OBJECTS, load_scene

HANDS = ("three_finger", "allegro")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="end with one JSON line")
    parser.add_argument("--bound", action="store_true", help="the sphere's grid ceiling too")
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
    if args.bound:
        ceiling = sphere_ceiling()
        random_best = next(
            r["random_best_epsilon"]
            for r in rows
            if r["hand"] == "three_finger" and r["object"] == "sphere"
        )
        print(
            f"three_finger on the sphere, random sampling's best {random_best:.4f}: grid best "
            f"{ceiling['grid']:.4f} ({ceiling['grid'] / random_best:.2f}x), over object rotations "
            f"{ceiling['rotated']:.4f} ({ceiling['rotated'] / random_best:.2f}x), upper bound "
            f"{ceiling['bound']:.4f} ({ceiling['bound'] / random_best:.2f}x)"
        )
        rows.append({"sphere_ceiling": ceiling, "random_best_epsilon": random_best})
    if args.json:
        print(json.dumps(rows))


def sphere_ceiling(spreads: int = 25, rotations: int = 300) -> dict:
    """The best epsilon of the three-finger hand on the sphere: over a grid of finger spreads (each
    over its joint range) and standoff offsets, approaching along z with no roll; then over random
    object rotations at the best of them (a rotation of the sphere moves no contact but turns the
    pyramids about the normals); and an upper bound for any rotation, the epsilon with the
    pyramids circumscribed about the cones (mu / cos(pi / k)) at the 40 best grid points."""
    scene = load_scene("sphere", hand="three_finger", free_object=True)
    rng = np.random.default_rng(0)
    planner = _Planner(scene, 0.5, "epsilon", rng, math.inf)
    candidates = []
    low, high = planner.preshape_low, planner.preshape_high
    grid = [np.linspace(a, b, spreads) for a, b in zip(low, high, strict=True)]
    for offset in np.linspace(-0.04, 0.12, 5) * planner.radius:
        for pre in np.array(np.meshgrid(*grid)).reshape(len(grid), -1).T:
            candidate = _Candidate(np.array([0.0, 0.0, 1.0]), 0.0, float(offset), pre)
            planner.close(candidate)
            candidates.append(candidate)
    planner.score(candidates)
    ranked = sorted((c for c in candidates if np.isfinite(c.score)), key=lambda c: -c.score)
    best = ranked[0]
    turned = []
    for _ in range(rotations):
        direction = rng.normal(size=3)
        candidate = _Candidate(
            direction / np.linalg.norm(direction),
            float(rng.uniform(-np.pi, np.pi)),
            best.offset,
            best.preshape,
        )
        planner.close(candidate)
        turned.append(candidate)
    planner.score(turned)
    outer = 0.5 / math.cos(math.pi / 8)
    bound = 0.0
    for c in ranked[:40]:
        contacts = c.grasp.contacts if c.grasp is not None else []
        points = np.array([[k.point for k in contacts]])
        normals = np.array([[k.normal for k in contacts]])
        scores = score_grasps(points, normals, mu=outer, object_radius=planner.radius)
        bound = max(bound, float(scores.epsilon[0]))
    return {
        "grid": best.score,
        "rotated": max(c.score for c in turned if np.isfinite(c.score)),
        "bound": bound,
    }


if __name__ == "__main__":
    main()
