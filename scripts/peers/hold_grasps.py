"""Write pingrasp's grasps in DexGraspBench's format, for DexGraspBench's own hold test.

For each shipped hand and object: the planner's grasps and random closed grasps, saved with
:func:`pingrasp.save_grasps` (``<out>/<hand>_<object>/graspdata/<i>.npy``, the object's folder and
``hand.xml``), and ``<out>/manifest.json``: per grasp its hand, object, source and the three
configurations as the files give them (``obj_pose``, ``pregrasp_qpos``, ``grasp_qpos``,
``squeeze_qpos``), so that the record replays without the ``.npy`` files
(:func:`pingrasp.grasp_from_qpos`). Then run
``dexgraspbench_hold.py`` on ``<out>`` with DexGraspBench's environment.

    python scripts/peers/hold_grasps.py --out /tmp/hold_grasps [--grasps 8]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import pingrasp as pg
from pingrasp.planning.planner import random_grasps
from pingrasp.scene.scene import SHIPPED_OBJECTS

HANDS = ("three_finger", "allegro", "parallel_jaw", "panda_gripper")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="an empty or new folder")
    parser.add_argument("--grasps", type=int, default=8, help="planner samples and random grasps")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    entries = []
    for hand in HANDS:
        for obj in SHIPPED_OBJECTS:
            try:
                scene = pg.load_scene(obj, hand=hand, free_object=True)
            except pg.ModelError as exc:  # the default placement is not clear of the palm
                print(f"{hand} {obj}: skipped ({exc})")
                continue
            try:
                planned = pg.plan_grasps(scene, n_samples=args.grasps, refine=0, seed=args.seed)
                grasps = [("planned", g) for g in planned.grasps]
            except pg.PingraspError:
                grasps = []
            randoms = random_grasps(scene, args.grasps, seed=args.seed + 1)
            grasps += [("random", g) for g in randoms]
            grasps = [
                (s, g)
                for s, g in grasps
                if scene.contacts(
                    g.scene_q if isinstance(g, pg.PlannedGrasp) else g.q, on_penetration="report"
                ).contacts
            ]
            if not grasps:
                continue
            folder = args.out / f"{hand}_{obj}"
            files = pg.save_grasps(folder, scene, [g for _, g in grasps])
            for (source, _), file in zip(grasps, files, strict=True):
                record = np.load(file, allow_pickle=True).item()  # the file we just wrote
                entries.append(
                    {
                        "file": str(file.relative_to(args.out)),
                        "hand_xml": str((folder / "hand.xml").relative_to(args.out)),
                        "hand": hand,
                        "object": obj,
                        "source": source,
                        **{
                            k: np.asarray(record[k]).tolist()
                            for k in ("obj_pose", "pregrasp_qpos", "grasp_qpos", "squeeze_qpos")
                        },
                    }
                )
            print(f"{hand} {obj}: {len(grasps)} grasps")
    (args.out / "manifest.json").write_text(json.dumps({"grasps": entries}, indent=1) + "\n")


if __name__ == "__main__":
    main()
