"""Start-up: what a user waits for before the first number, beside what the dependencies cost.

    python benchmarks/bench_startup.py [--runs 5] [--cold] [--json]

Each measurement is a fresh interpreter (``subprocess``), the median of ``--runs``:

* ``import_s``: ``python -c "import pingrasp"``, beside ``import_floor_s``, the import of
  numpy, pinocchio and coal that pingrasp cannot do without (pinocchio loads coal itself);
* ``demo_s``: ``pingrasp demo --no-html --quiet`` with the numba kernels cached;
* ``first_run_s`` (``--cold``, one run): the same demo with numba's cache sent to an empty
  folder (``NUMBA_CACHE_DIR``), so every kernel it needs compiles, as in a fresh environment.
  The installed cache is left alone.

The issue's targets are ``import_s`` <= 0.5, ``demo_s`` <= 1.5 and ``first_run_s`` <= 8.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time


def timed_run(command: list[str], env: dict[str, str] | None = None) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True, env=env, timeout=900)
    return time.perf_counter() - start


def median_of(runs: int, command: list[str], env: dict[str, str] | None = None) -> float:
    timed_run(command, env)  # the file system's caches warm, as after any first use
    return statistics.median(timed_run(command, env) for _ in range(runs))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="runs per median")
    parser.add_argument("--cold", action="store_true", help="also the first run, cold cache")
    parser.add_argument("--json", action="store_true", help="print the numbers as a JSON line")
    args = parser.parse_args()
    python = sys.executable
    demo = [python, "-m", "pingrasp.cli", "demo", "--no-html", "--quiet"]
    numbers = {
        "import_s": median_of(args.runs, [python, "-c", "import pingrasp"]),
        "import_floor_s": median_of(args.runs, [python, "-c", "import numpy, pinocchio, coal"]),
        "demo_s": median_of(max(1, args.runs // 2), demo),
    }
    if args.cold:
        with tempfile.TemporaryDirectory() as cache:
            numbers["first_run_s"] = timed_run(demo, {**os.environ, "NUMBA_CACHE_DIR": cache})
    for key, value in numbers.items():
        print(f"{key:16s} {value:7.2f} s")
    if args.json:
        print(json.dumps({k: round(v, 3) for k, v in numbers.items()}))


if __name__ == "__main__":
    main()
