"""Does the holding margin predict DexGraspBench's own hold verdicts?

    python benchmarks/bench_margin.py [--json]

The grasps are the 306 of ``tests/data/peers/dexgraspbench_hold.json`` (planned and random grasps
of every shipped hand and object), each with the verdict of DexGraspBench's own ``fcMocapEval``
(its commit in the record). Each is rebuilt with :func:`pingrasp.grasp_from_qpos`; printed: the
ROC AUC, for that verdict, of :func:`pingrasp.hold_margin` (the LP over DexGraspBench's six
pushes with the hand's torques), of Ferrari-Canny epsilon, and per hand, with the seconds per
margin. With ``--json`` the last line is one JSON object (``auc_hold_margin``, ``auc_epsilon``,
``auc_<hand>``, ``s_per_margin``, ...).

``--split`` (needs ``pingrasp[mujoco]``; about a minute) asks why a margin cannot do better: each
grasp runs the hold test again in pingrasp's MuJoCo engine (98.7 % of DexGraspBench's verdicts)
with no push, which tells the grasps that fail in the approach and squeeze alone, where no push
margin can see the cause, from those that survive them. Added keys: ``fell_without_push``
(their share of the grasps that fell), ``auc_hold_margin_survivors`` (the AUC among the grasps
that survive the squeeze), and ``survivors_fell_with_margin_1`` (the share of those that then
fell under a push although the LP finds forces that resist every push: margin >= 1).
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

RECORD = Path(__file__).resolve().parents[1] / "tests/data/peers/dexgraspbench_hold.json"


def auc(held: list[bool], score: list[float]) -> float:
    """P(score of a held grasp > score of one that fell), ties counted half."""
    y, x = np.array(held, bool), np.array(score, float)
    pos, neg = x[y], x[~y]
    return float(np.mean(pos[:, None] > neg[None, :]) + 0.5 * np.mean(pos[:, None] == neg[None, :]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--deflection", type=float, default=0.05)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--split", action="store_true", help="the no-push MuJoCo check too")
    args = parser.parse_args()
    record = json.loads(RECORD.read_text())
    scenes: dict = {}
    rows = []
    seconds = 0.0
    warnings.simplefilter("ignore")
    for entry in record["grasps"]:
        key = (entry["hand"], entry["object"])
        if key not in scenes:
            scenes[key] = pg.load_scene(entry["object"], hand=entry["hand"], free_object=True)
        scene = scenes[key]
        grasp = pg.grasp_from_qpos(
            scene,
            entry["obj_pose"],
            entry["pregrasp_qpos"],
            entry["grasp_qpos"],
            entry["squeeze_qpos"],
        )
        start = time.perf_counter()
        try:
            margin = pg.hold_margin(scene, grasp, deflection=args.deflection).margin
        except pg.InvalidInputError:  # no contacts: nothing resists
            margin = 0.0
        seconds += time.perf_counter() - start
        epsilon = 0.0
        if len(grasp.contacts) > 1:
            epsilon = pg.ferrari_canny(grasp.contacts, object_radius=scene.object_radius).epsilon
        survived = None
        if args.split:  # the approach and the squeeze alone: the same test without a push
            quiet = pg.HoldSettings(push=0.0, push_duration=1.0)
            survived = pg.simulate_hold(scene, grasp, engine="mujoco", settings=quiet).held
        rows.append((entry["hand"], bool(entry["held"]), margin, epsilon, survived))
    held = [r[1] for r in rows]
    result = {
        "grasps": len(rows),
        "held_share": float(np.mean(held)),
        "dexgraspbench_commit": record.get("commit"),
        "auc_hold_margin": auc(held, [r[2] for r in rows]),
        "auc_epsilon": auc(held, [r[3] for r in rows]),
        "s_per_margin": seconds / len(rows),
    }
    print(
        f"{len(rows)} grasps, {result['held_share']:.1%} held by DexGraspBench's own test: AUC "
        f"hold_margin {result['auc_hold_margin']:.3f}, epsilon {result['auc_epsilon']:.3f}; "
        f"{result['s_per_margin'] * 1e3:.1f} ms per margin"
    )
    for hand in sorted({r[0] for r in rows}):
        mine = [r for r in rows if r[0] == hand]
        y = [r[1] for r in mine]
        result[f"auc_{hand}"] = auc(y, [r[2] for r in mine])
        result[f"auc_epsilon_{hand}"] = auc(y, [r[3] for r in mine])
        print(
            f"  {hand:>13}: {len(mine)} grasps, AUC hold_margin {result[f'auc_{hand}']:.3f}, "
            f"epsilon {result[f'auc_epsilon_{hand}']:.3f}"
        )
    if args.split:
        fell = [r for r in rows if not r[1]]
        survivors = [r for r in rows if r[4]]
        fell_after = [r for r in survivors if not r[1]]
        result["fell_without_push"] = float(np.mean([not r[4] for r in fell]))
        result["auc_hold_margin_survivors"] = auc(
            [r[1] for r in survivors], [r[2] for r in survivors]
        )
        result["survivors_fell_with_margin_1"] = float(np.mean([r[2] >= 1.0 for r in fell_after]))
        print(
            f"  {result['fell_without_push']:.0%} of the grasps that fell fall without a push (the "
            f"approach and squeeze alone); among the {len(survivors)} that survive them, AUC "
            f"hold_margin {result['auc_hold_margin_survivors']:.3f}, and "
            f"{result['survivors_fell_with_margin_1']:.0%} of those that then fell had margin >= 1"
        )
    if args.json:
        print(json.dumps(result))


if __name__ == "__main__":
    # Time the compiled kernels, never their Python code (pingrasp.core._jit).
    os.environ.setdefault("PINGRASP_COMPILE", "always")
    main()
