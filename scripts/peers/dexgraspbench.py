"""Run DexGraspBench's own Q1 metric (``calcu_q1_metric``) on the fixed grasps and record it.

Its ``src/task/eval_func/fc_metric/q1.py`` and ``base.py`` and ``src/util/rot_util.py`` are loaded
unmodified; ``rot_util`` imports torch and transforms3d at the top for other functions, so those
two get empty stand-ins (``np_normal_to_rot``, the one used, needs only NumPy).

Usage (the peer's code is never part of pingrasp; fetch it yourself)::

    git clone https://github.com/JYChen18/DexGraspBench /tmp/DexGraspBench
    python -m venv /tmp/peer && /tmp/peer/bin/pip install numpy scipy
    /tmp/peer/bin/python scripts/peers/dexgraspbench.py --source /tmp/DexGraspBench \\
        --out tests/data/peers/dexgraspbench.json
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import types
from pathlib import Path

import numpy as np
from grasps import EDGES, MU, commit_of, grasps, read_source, write_json

FILES = (
    "src/task/eval_func/fc_metric/q1.py",
    "src/task/eval_func/fc_metric/base.py",
    "src/util/rot_util.py",
)


def load_q1(source: Path):
    """DexGraspBench's calcu_q1_metric, from its files in a temporary tree."""

    class Anything(types.ModuleType):
        """Any attribute, any call: the functions that use torch are defined, never run."""

        def __getattr__(self, name):
            return Anything(name)

        def __call__(self, *args, **kwargs):
            return args[0] if len(args) == 1 and callable(args[0]) else Anything("result")

    sys.modules["torch"] = Anything("torch")
    transforms3d = types.ModuleType("transforms3d")
    transforms3d.quaternions = types.ModuleType("transforms3d.quaternions")
    sys.modules["transforms3d"] = transforms3d
    sys.modules["transforms3d.quaternions"] = transforms3d.quaternions
    tree = Path(tempfile.mkdtemp())
    for relative in FILES:
        target = tree / relative
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(read_source(source, relative))
    for folder in ("src/task", "src/task/eval_func", "src/task/eval_func/fc_metric"):
        (tree / folder / "__init__.py").touch()
    # base.py appends src/task/eval_func to sys.path and imports util.rot_util from there.
    (tree / "src/task/eval_func/util").mkdir()
    (tree / "src/task/eval_func/util/__init__.py").touch()
    (tree / "src/task/eval_func/util/rot_util.py").write_text(
        (tree / "src/util/rot_util.py").read_text()
    )
    sys.path.insert(0, str(tree / "src"))
    from task.eval_func.fc_metric.q1 import calcu_q1_metric

    return calcu_q1_metric


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--source", type=Path, required=True, help="a DexGraspBench checkout")
    parser.add_argument("--out", type=Path, required=True, help="the JSON file to write")
    args = parser.parse_args()
    q1 = load_q1(args.source)
    results = []
    for grasp in grasps():
        points = np.asarray(grasp["points"], dtype=float)
        normals = np.asarray(grasp["inward_normals"], dtype=float)
        reported = float(q1(points, normals, np.array([MU, 0.02]), num_friction_approx=EDGES))
        results.append(
            {
                "name": grasp["name"],
                "points": points.tolist(),
                "inward_normals": normals.tolist(),
                "reported": reported,
            }
        )
    data = {
        "peer": "JYChen18/DexGraspBench",
        "commit": commit_of(args.source),
        "files": list(FILES[:2]),
        "ran_with": {"numpy": np.__version__, "python": sys.version.split()[0]},
        "mu": MU,
        "cone_edges": EDGES,
        "grasps": results,
    }
    write_json(data, args.out)
    print(f"{len(results)} grasps -> {args.out}")


if __name__ == "__main__":
    main()
