"""Do the grasps pingrasp plans hold, under DexGraspBench's protocol?

    python benchmarks/bench_success.py [--random-objects 20] [-n 40] [--json]

For the Allegro, the three-finger hand and the Panda gripper, on the shipped objects and the first
``--random-objects`` of pybullet's ``random_urdfs`` (through their convex hulls: MuJoCo collides
with a mesh through its hull, and these have no convex decomposition), each object is planned with
:func:`pingrasp.plan_grasps` (``-n`` random poses and as many annealing steps), then its top 10
grasps are simulated with :func:`pingrasp.simulate_hold` under ``protocol="dexgraspbench"`` in
MuJoCo, and its top 1 in Pinocchio too. Printed per hand: the share of objects whose top-1 grasp
holds, the share of the top-10 grasps that hold (MuJoCo), the top-1 share in Pinocchio, the top-1
share once ``plan_grasps(validate=10)`` has ranked held grasps first (``top1_validated_<hand>``),
the deepest penetration and the seconds per object. With ``--json`` the last line is one JSON object
(``top1_allegro``, ``top10_allegro``, ``top1_three_finger``, ``top1_panda_gripper``,
``top1_pinocchio_<hand>``, ``max_penetration_mm``, ``s_per_object``, ...).
"""

from __future__ import annotations

import argparse
import json
import os
import time
import warnings
from pathlib import Path

import numpy as np

import pingrasp as pg
from pingrasp._processes import worker_pool

HANDS = ("allegro", "three_finger", "panda_gripper")


def objects(count: int) -> list[tuple[str, bool]]:
    """(object, convex) pairs: the shipped ones as they are, random_urdfs through their hulls."""
    chosen = [(name, False) for name in pg.scene.scene.SHIPPED_OBJECTS]
    if count:
        try:
            import pybullet_data
        except ImportError as exc:
            raise SystemExit("pip install pybullet (benchmarks only) for random_urdfs") from exc
        root = Path(pybullet_data.getDataPath()) / "random_urdfs"
        chosen += [(str(root / f"{k:03d}" / f"{k:03d}.urdf"), True) for k in range(count)]
    return chosen


def evaluate(task: tuple[str, str, bool, int, int]) -> dict:
    hand, obj, convex, n, top = task
    warnings.simplefilter("ignore")
    start = time.perf_counter()
    row: dict = {"hand": hand, "object": Path(obj).stem, "held": [], "pinocchio_top1": None}
    try:
        scene = pg.load_scene(obj, hand=hand, free_object=True, convex=convex, inertia="geometry")
        plan = pg.plan_grasps(scene, n_samples=n, refine=n, seed=0)
    except pg.PingraspError as exc:
        row["error"] = str(exc).splitlines()[0]
        row["seconds"] = time.perf_counter() - start
        return row
    row["planned"] = len(plan.grasps)
    row["penetration_mm"] = max((g.penetration * 1e3 for g in plan.grasps), default=0.0)
    for k, grasp in enumerate(plan.grasps[:top]):
        try:
            row["held"].append(bool(pg.simulate_hold(scene, grasp, engine="mujoco").held))
        except pg.PingraspError:
            row["held"].append(False)
        if k == 0:
            try:
                row["pinocchio_top1"] = bool(pg.simulate_hold(scene, grasp).held)
            except pg.PingraspError:
                row["pinocchio_top1"] = False
    row["seconds"] = time.perf_counter() - start
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--random-objects", type=int, default=20)
    parser.add_argument("-n", type=int, default=40, help="random poses (and annealing steps)")
    parser.add_argument("--top", type=int, default=10)
    parser.add_argument("--hands", nargs="+", default=list(HANDS))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    tasks = [
        (hand, obj, convex, args.n, args.top)
        for hand in args.hands
        for obj, convex in objects(args.random_objects)
    ]
    start = time.perf_counter()
    with worker_pool(args.workers) as pool:
        rows = list(pool.map(evaluate, tasks))
    result: dict = {"objects": len(tasks) // len(args.hands), "n_samples": args.n, "top": args.top}
    for hand in args.hands:
        mine = [r for r in rows if r["hand"] == hand]
        top1 = [bool(r["held"] and r["held"][0]) for r in mine]
        all_top = [h for r in mine for h in r["held"]]
        pin_top1 = [bool(r["pinocchio_top1"]) for r in mine]
        result[f"top1_{hand}"] = float(np.mean(top1))
        result[f"top10_{hand}"] = float(np.mean(all_top)) if all_top else 0.0
        result[f"top1_pinocchio_{hand}"] = float(np.mean(pin_top1))
        # plan_grasps(validate=top) ranks a held grasp first when one of the top holds.
        result[f"top1_validated_{hand}"] = float(np.mean([any(r["held"]) for r in mine]))
        result[f"no_grasp_{hand}"] = sum(1 for r in mine if not r["held"])
        print(
            f"{hand:>13}: top-1 holds on {result[f'top1_{hand}']:.1%} of {len(mine)} objects "
            f"(Pinocchio {result[f'top1_pinocchio_{hand}']:.1%}), {result[f'top10_{hand}']:.1%} of "
            f"the top-{args.top} hold, top-1 after validate={args.top} "
            f"{result[f'top1_validated_{hand}']:.1%}, {result[f'no_grasp_{hand}']} objects without "
            "a grasp",
            flush=True,
        )
    result["max_penetration_mm"] = max((r.get("penetration_mm", 0.0) for r in rows), default=0.0)
    result["s_per_object"] = float(np.mean([r["seconds"] for r in rows]))
    result["wall_s"] = time.perf_counter() - start
    result["errors"] = [r["error"] for r in rows if "error" in r][:5]
    print(
        f"deepest penetration {result['max_penetration_mm']:.2f} mm, "
        f"{result['s_per_object']:.1f} s per object and hand ({args.workers} workers)"
    )
    if args.json:
        print(json.dumps(result))


if __name__ == "__main__":
    # Time the compiled kernels, never their Python code (pingrasp.core._jit).
    os.environ.setdefault("PINGRASP_COMPILE", "always")
    main()
