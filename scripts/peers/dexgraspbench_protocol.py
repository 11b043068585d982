"""Record the numbers of DexGraspBench's hold test from its own files, with the lines they are on.

Each number of :class:`pingrasp.HoldSettings` is read from the file that sets it (``eval.yaml``,
``fc_mocap.py``, ``hand_util.py``, the Allegro's MJCF), so that ``tests/test_hold.py`` checks the
defaults against the peer's source, not against our reading of it.

Usage (the peer's code is never part of pingrasp; fetch it yourself)::

    git clone https://github.com/JYChen18/DexGraspBench /tmp/DexGraspBench
    python scripts/peers/dexgraspbench_protocol.py --source /tmp/DexGraspBench \\
        --out tests/data/peers/dexgraspbench_protocol.json
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from grasps import commit_of, read_source, write_json

#: (setting, file, regular expression whose first group is the number, scale to pingrasp's unit)
SOURCES = (
    ("object_mass", "config/task/eval.yaml", r"^obj_mass:\s*([\d.]+)", 1.0),
    ("mu", "config/task/eval.yaml", r"^miu_coef:\s*\[([\d.]+),", 1.0),
    ("torsion_mu", "config/task/eval.yaml", r"^miu_coef:\s*\[[\d.]+,\s*([\d.]+)\]", 1.0),
    ("max_penetration", "config/task/eval.yaml", r"^\s*max_pene:\s*([\d.]+)", 1.0),
    ("max_translation", "config/task/eval.yaml", r"^\s*trans_thre:\s*([\d.]+)", 1.0),
    ("max_rotation", "config/task/eval.yaml", r"^\s*angle_thre:\s*([\d.]+)", 1.0),
    ("push", "src/task/eval_func/fc_mocap.py", r"(\d+) \* external_force_direction", 1.0),
    ("checks", "src/task/eval_func/fc_mocap.py", r"for _ in range\((\d+)\):", 1.0),
    (
        "check_steps",
        "src/task/eval_func/fc_mocap.py",
        r"control_hand_step\(step_inner=(\d+)\)",
        1.0,
    ),
    ("dt", "src/util/hand_util.py", r"option\.timestep = ([\d.]+)", 1.0),
    ("approach_points", "src/util/hand_util.py", r"step_outer=(\d+), step_inner=\d+", 1.0),
    ("approach_steps", "src/util/hand_util.py", r"step_outer=\d+, step_inner=(\d+)", 1.0),
    ("stiffness", "assets/hand/allegro/right_hand.xml", r'<position kp="([\d.]+)"', 1.0),
    (
        "damping",
        "assets/hand/allegro/right_hand.xml",
        r'<joint axis="0 1 0" damping="([\d.]+)"',
        1.0,
    ),
    ("impratio", "src/util/hand_util.py", r"option\.impratio = ([\d.]+)", 1.0),
    ("noslip_iterations", "src/util/hand_util.py", r"option\.noslip_iterations = (\d+)", 1.0),
    ("condim", "src/util/hand_util.py", r"g\.condim = (\d+)", 1.0),
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--source", type=Path, required=True, help="a DexGraspBench checkout")
    parser.add_argument("--out", type=Path, required=True, help="the JSON record to write")
    args = parser.parse_args()
    numbers, lines = {}, {}
    for name, relative, pattern, scale in SOURCES:
        text = read_source(args.source, relative)
        match = re.search(pattern, text, flags=re.MULTILINE)
        if match is None:
            raise SystemExit(f"{relative}: no match for {name} ({pattern})")
        numbers[name] = float(match.group(1)) * scale
        line = text.count("\n", 0, match.start()) + 1
        lines[name] = f"{relative}:{line}: {text.splitlines()[line - 1].strip()}"
    gravity_off = "mjDSBL_GRAVITY" in read_source(args.source, "src/util/hand_util.py")
    restart = "reset_pose_qpos" in read_source(args.source, "src/task/eval_func/fc_mocap.py")
    write_json(
        {
            "peer": "JYChen18/DexGraspBench",
            "commit": commit_of(args.source),
            "numbers": numbers,
            "gravity_disabled": gravity_off,
            "each_push_restarts_from_the_pregrasp": restart,
            "lines": lines,
        },
        args.out,
    )


if __name__ == "__main__":
    main()
