"""Simulation speed: the Pinocchio engine beside MuJoCo on the same grasps, and where its time goes.

    python benchmarks/bench_sim.py [--push-duration 2.0] [--json]

Scenes: the three-finger hand closed on the shipped box, and the Allegro closed on the mug of
``benchmarks/bench_plan.py`` (a handle and a wall of 20 convex pieces). Each grasp runs through
:func:`pingrasp.simulate_hold` under DexGraspBench's protocol with every phase (``stop_early=False``),
in each engine, and the compute time per simulated second is the wall time over the steps
simulated times the time step. The Pinocchio run of each scene is then repeated under cProfile,
and the functions with the most time of their own are printed with their share of the run.
With ``--json`` the last line holds ``sim_s_per_simulated_s_<scene>_<engine>``,
``pinocchio_vs_mujoco_<scene>`` (the ratio: the issue's target is at most 3) and
``profile_<scene>`` (the top functions and their shares).
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import sys
import tempfile
import time
from pathlib import Path

import pingrasp as pg

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks.bench_plan import mug_urdf  # the planning benchmark's mug: one definition

TOP = 8  # functions printed per profile


SCENES = ("three_finger_box", "allegro_mug")


def load(name: str, folder: Path) -> tuple[pg.Scene, pg.HandGrasp]:
    """One of SCENES, with the hand closed at its default pose."""
    if name == "three_finger_box":
        loaded = pg.load_scene("box", hand="three_finger", free_object=True)
    else:
        urdf = mug_urdf(folder)
        loaded = pg.load_scene(urdf, hand="allegro", inertia="geometry", free_object=True)
    return loaded, loaded.close_hand()


def timed(scene: pg.Scene, grasp: pg.HandGrasp, engine: str, settings: pg.HoldSettings) -> float:
    """Compute seconds per simulated second of one full hold test."""
    start = time.perf_counter()
    result = pg.simulate_hold(scene, grasp, engine=engine, settings=settings, stop_early=False)
    return (time.perf_counter() - start) / (result.steps * settings.dt)


def profile(scene: pg.Scene, grasp: pg.HandGrasp, settings: pg.HoldSettings) -> list:
    """The TOP functions by own time in the Pinocchio engine, with their share of the run."""
    profiler = cProfile.Profile()
    profiler.enable()
    pg.simulate_hold(scene, grasp, settings=settings, stop_early=False)
    profiler.disable()
    stats = pstats.Stats(profiler)
    total = sum(row[2] for row in stats.stats.values())  # type: ignore[attr-defined]
    rows = sorted(stats.stats.items(), key=lambda item: -item[1][2])  # type: ignore[attr-defined]
    return [
        [f"{Path(file).name}:{line}({name})", round(own / total, 3)]
        for (file, line, name), (_, _, own, _, _) in rows[:TOP]
    ]


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--push-duration", type=float, default=2.0, help="seconds of each push [s] (protocol: 2)"
    )
    parser.add_argument(
        "--scenes", nargs="+", choices=SCENES, default=list(SCENES), help="the scenes to run"
    )
    parser.add_argument("--json", action="store_true", help="print the numbers as a JSON line")
    args = parser.parse_args(argv)
    settings = pg.HoldSettings().replace(push_duration=args.push_duration)
    summary: dict = {"push_duration": args.push_duration}
    with tempfile.TemporaryDirectory() as folder:
        for name in args.scenes:
            scene, grasp = load(name, Path(folder))
            warm = settings.replace(push_duration=settings.check_interval)
            pg.simulate_hold(scene, grasp, settings=warm)  # loads the engines first
            speeds = {engine: timed(scene, grasp, engine, settings) for engine in pg.ENGINES}
            for engine, value in speeds.items():
                summary[f"sim_s_per_simulated_s_{name}_{engine}"] = value
            summary[f"pinocchio_vs_mujoco_{name}"] = speeds["pinocchio"] / speeds["mujoco"]
            summary[f"profile_{name}"] = profile(scene, grasp, settings)
            print(
                f"{name}: pinocchio {speeds['pinocchio']:.3f} s, mujoco {speeds['mujoco']:.3f} s "
                f"per simulated second ({summary[f'pinocchio_vs_mujoco_{name}']:.1f}x)"
            )
            for function, share in summary[f"profile_{name}"]:
                print(f"    {100 * share:5.1f} %  {function}")
    if args.json:
        print(json.dumps(summary))
    return summary


if __name__ == "__main__":
    # Time the compiled kernels, never their Python code (pingrasp.core._jit).
    os.environ.setdefault("PINGRASP_COMPILE", "always")
    main()
