"""Planning over an object set: pybullet's ``random_urdfs``, one hand at a time, on Dask.

    python benchmarks/bench_dataset.py [--objects 100] [--hands three_finger allegro] [--json]

The objects are ``pybullet_data/random_urdfs/000`` to ``099`` (procedurally generated blobs
shipped in the ``pybullet`` wheel, with placeholder inertia: loaded with ``inertia="geometry"``;
``pybullet`` is a benchmark-only dependency). For each hand, :func:`pingrasp.plan_dataset` plans
every object in this process and reports the share of objects with at least one force-closure
grasp, the grasps per object, the seconds per object, the failures and the deepest penetration.

Then, on the first ``--speedup-objects`` objects with the last hand, in the same run: one process
(the loop a user writes), 2 Dask workers (a ``LocalCluster``), and the standard library's
``ProcessPoolExecutor`` with 2 processes (the skilled user's own parallel baseline), each into a
fresh folder, every process warmed first (pingrasp imported, its compiled kernels loaded: a
worker's first task pays that once); the speed-ups are over the one process. From the one-process time per object: the
hours that 1,000 objects x ``--per-object`` grasps take on 2 workers (the overnight estimate).

With ``--json`` the last line is one JSON object (keys ``objects``, ``fc_share_<hand>``,
``grasps_per_object_<hand>``, ``s_per_object_<hand>``, ``speedup_dask_2``,
``speedup_processes_2``, ``machine_ceiling_2``, ``hours_1000_objects``, ...). The machine's ceiling
is the throughput of 2 processes over 1 on a pure-Python loop, measured in the same run: on a VM
whose 2 cores share one physical core, no pool can pass it.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

import pingrasp as pg
from pingrasp._processes import worker_pool


def random_urdfs(count: int) -> list[str]:
    try:
        import pybullet_data
    except ImportError as exc:
        raise SystemExit(
            "bench_dataset needs pybullet's object set: pip install pybullet (benchmarks only)"
        ) from exc
    root = Path(pybullet_data.getDataPath()) / "random_urdfs"
    return [str(root / f"{k:03d}" / f"{k:03d}.urdf") for k in range(count)]


def warm(hand: str = "allegro") -> None:
    """Import pingrasp and load its compiled kernels in this process (a worker's first task)."""
    pg.plan_grasps("box", hand=hand, n_samples=2, refine=0)


def busy(_: int = 0) -> float:
    """Seconds for a fixed pure-Python loop: the machine's own scaling over processes."""
    start = time.perf_counter()
    total = 0
    for i in range(4_000_000):
        total += i * i
    return time.perf_counter() - start


def machine_ceiling() -> float:
    """Throughput of 2 processes over 1 on the same loop (2.0 on 2 free cores)."""
    with worker_pool(2) as pool:
        list(pool.map(busy, [0, 0]))  # started
        one = min(busy() for _ in range(2))
        start = time.perf_counter()
        list(pool.map(busy, [0, 0]))
        two = time.perf_counter() - start
    return 2.0 * one / two


def summary(run: pg.DatasetRun) -> dict:
    rows = pg.read_table(run.table)
    objects = sorted({r["object"] for r in rows})
    fc = {r["object"] for r in rows if r["rank"] >= 0 and r["is_force_closure"]}
    grasps = [r for r in rows if r["rank"] >= 0]
    seconds = {r["object"]: r["object_seconds"] for r in rows}
    depth = [r["penetration_mm"] for r in grasps]
    return {
        "objects": len(objects),
        "fc_share": len(fc) / len(objects),
        "grasps_per_object": len(grasps) / len(objects),
        "s_per_object": float(np.mean(list(seconds.values()))),
        "failed": len(run.failed),
        "max_penetration_mm": float(max(depth)) if depth else 0.0,
        "wall_s": run.seconds,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--objects", type=int, default=100, help="random_urdfs 000 to N-1")
    parser.add_argument("--hands", nargs="+", default=["three_finger", "allegro"])
    parser.add_argument("-n", type=int, default=20, help="random approach poses per object")
    parser.add_argument("--per-object", type=int, default=20, help="grasps kept per object")
    parser.add_argument("--speedup-objects", type=int, default=10)
    parser.add_argument("--speedup-only", action="store_true", help="skip the per-hand sets")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    objects = random_urdfs(args.objects)
    settings = {"grasps_per_object": args.per_object, "n_samples": args.n, "inertia": "geometry"}
    result: dict = {"objects": len(objects), "n_samples": args.n, "per_object": args.per_object}
    with tempfile.TemporaryDirectory() as folder:
        for hand in [] if args.speedup_only else args.hands:
            run = pg.plan_dataset(objects, hand=hand, out=Path(folder) / hand, **settings)
            s = summary(run)
            for key, value in s.items():
                result[f"{key}_{hand}"] = value
            print(
                f"{hand:>13}: {s['objects']} objects, {s['fc_share']:.1%} with a force-closure "
                f"grasp, {s['grasps_per_object']:.1f} grasps each, {s['s_per_object']:.2f} s per "
                f"object, {s['failed']} failed, deepest {s['max_penetration_mm']:.2f} mm",
                flush=True,
            )
        hand, subset = args.hands[-1], objects[: args.speedup_objects]
        wall = {}
        warm(hand)
        start = time.monotonic()
        pg.plan_dataset(subset, hand=hand, out=Path(folder) / "one", **settings)
        wall["one_process"] = time.monotonic() - start
        from distributed import Client, LocalCluster

        with (
            LocalCluster(
                n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address="127.0.0.1:0"
            ) as cluster,
            Client(cluster) as client,
        ):
            client.run(warm, hand)  # every worker imports and loads its kernels first
            start = time.monotonic()
            pg.plan_dataset(
                subset, hand=hand, out=Path(folder) / "dask", executor=client, **settings
            )
            wall["dask_2"] = time.monotonic() - start
        with worker_pool(2) as pool:
            list(pool.map(warm, [hand, hand]))
            start = time.monotonic()
            pg.plan_dataset(subset, hand=hand, out=Path(folder) / "pool", executor=pool, **settings)
            wall["processes_2"] = time.monotonic() - start
    result["cpus"] = os.cpu_count()
    result["machine_ceiling_2"] = machine_ceiling()
    result["speedup_hand"] = hand
    result["wall_s"] = wall
    result["speedup_dask_2"] = wall["one_process"] / wall["dask_2"]
    result["speedup_processes_2"] = wall["one_process"] / wall["processes_2"]
    per_object = wall["dask_2"] / len(subset)
    result["hours_1000_objects"] = 1000 * per_object / 3600
    print(
        f"{len(subset)} objects with the {hand}: one process {wall['one_process']:.1f} s, "
        f"2 Dask workers {wall['dask_2']:.1f} s ({result['speedup_dask_2']:.2f}x), "
        f"2 processes (concurrent.futures) {wall['processes_2']:.1f} s "
        f"({result['speedup_processes_2']:.2f}x); this machine's own 2-process ceiling "
        f"{result['machine_ceiling_2']:.2f}x (a pure-Python loop); 1,000 objects x {args.per_object} grasps on "
        f"2 Dask workers: {result['hours_1000_objects']:.1f} h"
    )
    if args.json:
        print(json.dumps(result))


if __name__ == "__main__":
    # Time the compiled kernels, never their Python code (pingrasp.core._jit).
    os.environ.setdefault("PINGRASP_COMPILE", "always")
    main()
