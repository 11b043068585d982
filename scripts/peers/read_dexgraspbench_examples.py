"""Read DexGraspBench's own example grasps with pingrasp's restricted reader, and compare them with
NumPy's unrestricted ``np.load(allow_pickle=True)``: the same keys, the same arrays, every file.

    git clone https://github.com/JYChen18/DexGraspBench /tmp/DexGraspBench
    python scripts/peers/read_dexgraspbench_examples.py --source /tmp/DexGraspBench/output
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from pingrasp.exchange import _read_npy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--source", type=Path, required=True, help="a folder of .npy grasps")
    args = parser.parse_args()
    files = sorted(args.source.rglob("*.npy"))
    differ = []
    for file in files:
        mine, numpy = _read_npy(file), np.load(file, allow_pickle=True).item()
        same = set(mine) == set(numpy) and all(
            mine[k] == numpy[k] if isinstance(mine[k], str) else np.array_equal(mine[k], numpy[k])
            for k in mine
        )
        if not same:
            differ.append(file)
    print(f"{len(files)} files read, {len(files) - len(differ)} identical to np.load's")
    for file in differ:
        print(f"  differs: {file}")
    raise SystemExit(1 if differ or not files else 0)


if __name__ == "__main__":
    main()
