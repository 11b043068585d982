"""DexGraspBench's own example grasps in pingrasp, beside DexGraspBench's verdicts on them.

The record is ``dexgraspbench_hold.py --examples shadow``'s (DexGraspBench's ``fcMocapEval`` on
its ``output/example_shadow/graspdata``). Each grasp is read with ``pg.load_grasps`` for a scene of
DexGraspBench's Shadow hand (``assets/hand/shadow/right_hand.xml``, Menagerie's meshes) and the
object's convex pieces (``urdf/coacd.urdf`` at the file's ``obj_scale``, its inertia from the
geometry), then run through ``pg.simulate_hold`` (DexGraspBench's protocol, the palm moving from
the pregrasp's pose to the grasp's as DexGraspBench's mocap palm does) in each engine.

    python scripts/peers/replay_examples.py --source /tmp/DexGraspBench --json
"""

from __future__ import annotations

import argparse
import json
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pinocchio as pin

import pingrasp as pg

RECORD = Path(__file__).resolve().parents[2] / "tests/data/peers/dexgraspbench_examples_hold.json"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--source", type=Path, required=True, help="the DexGraspBench work tree")
    parser.add_argument("--record", type=Path, default=RECORD)
    parser.add_argument("--every", type=int, default=1, help="replay every k-th grasp")
    parser.add_argument("--engines", default="mujoco,pinocchio")
    parser.add_argument("--json", action="store_true", help="print one JSON line at the end")
    args = parser.parse_args()
    record = json.loads(args.record.read_text())
    rows = record["grasps"][:: args.every]
    root = args.source / "output/example_shadow/graspdata"
    hand = pg.load_hand(args.source / "assets/hand/shadow/right_hand.xml")
    scenes: dict[tuple[str, float], pg.Scene] = {}
    engines = args.engines.split(",")
    verdicts: dict[str, list] = {e: [] for e in engines}
    seconds = Counter()
    for row in rows:
        data = np.load(root / row["file"], allow_pickle=True).item()
        key = (str(data["obj_path"]), float(data["obj_scale"]))
        if key not in scenes:
            scenes[key] = pg.load_scene(
                args.source / key[0] / "urdf/coacd.urdf",
                hand=hand,
                free_object=True,
                scale=key[1],
                inertia="geometry",
            )
        scene = scenes[key]
        (grasp,) = pg.load_grasps(root / row["file"], scene)
        rotation = pin.XYZQUATToSE3(
            np.r_[data["obj_pose"][:3], data["obj_pose"][4:], data["obj_pose"][3]]
        ).rotation
        for engine in engines:
            start = time.perf_counter()
            try:
                held = pg.simulate_hold(scene, grasp, engine=engine, object_rotation=rotation).held
            except pg.SimulationError:
                held = None  # no verdict: the solver did not converge
            seconds[engine] += time.perf_counter() - start
            verdicts[engine].append(held)
    peer = [r["held"] for r in rows]
    out: dict = {"grasps": len(rows), "held_rate_dexgraspbench": float(np.mean(peer))}
    for engine in engines:
        mine = verdicts[engine]
        decided = [(m, p) for m, p in zip(mine, peer, strict=True) if m is not None]
        out[f"agreement_{engine}"] = float(np.mean([m == p for m, p in decided]))
        out[f"held_rate_{engine}"] = float(np.mean([m for m, _ in decided]))
        out[f"no_verdict_{engine}"] = sum(m is None for m in mine)
        out[f"confusion_{engine}"] = {
            "both_held": sum(m and p for m, p in decided),
            "pingrasp_only": sum(m and not p for m, p in decided),
            "dexgraspbench_only": sum(p and not m for m, p in decided),
            "neither": sum(not m and not p for m, p in decided),
        }
        out[f"s_per_grasp_{engine}"] = seconds[engine] / len(rows)
    if len(engines) == 2:
        a, b = (verdicts[e] for e in engines)
        both = [(x, y) for x, y in zip(a, b, strict=True) if x is not None and y is not None]
        out["agreement_engines"] = float(np.mean([x == y for x, y in both]))
    for key, value in out.items():
        print(f"{key}: {value}")
    if args.json:
        print(json.dumps(out))


if __name__ == "__main__":
    main()
