"""Do Pinocchio, MuJoCo and DexGraspBench's own code agree on which grasps hold?

    python benchmarks/bench_engines.py [--limit N] [--workers 2] [--json]
        [--torsion-mu M] [--mujoco-dt S] [--self-check | --robust]

The grasps are those of ``tests/data/peers/dexgraspbench_hold.json``: planned and random grasps
of every shipped hand and object (``scripts/peers/hold_grasps.py``), with the verdict of
DexGraspBench's own ``fcMocapEval`` on each (``scripts/peers/dexgraspbench_hold.py``, its commit
and MuJoCo version in the record). Each is rebuilt with :func:`pingrasp.grasp_from_qpos` and
simulated by :func:`pingrasp.simulate_hold` in both engines under DexGraspBench's protocol.
Printed: the verdict agreement of the engines with each other and with DexGraspBench, the
confusion matrix, the held rate per hand, each disagreement with the displacements, and each
engine's compute time per simulated second (measured in the same run, on the same grasps). With
``--json`` the last line is one JSON object (keys ``grasps``, ``agreement``,
``held_rate_pinocchio``, ``held_rate_mujoco``, ``s_per_sim_s_pinocchio``, ``s_per_sim_s_mujoco``,
``agreement_with_dexgraspbench``, ...). ``--self-check`` runs MuJoCo alone, again at half the
step and with the object moved 0.2 mm (how often MuJoCo agrees with itself); ``--robust`` runs
those beside both engines and adds the agreement on the grasps whose MuJoCo verdict survives both.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

import pingrasp as pg
from pingrasp._processes import worker_pool
from pingrasp.errors import SimulationError


def _simulate(scene, grasp, engine: str, settings: pg.HoldSettings) -> dict:
    start = time.perf_counter()
    try:
        result = pg.simulate_hold(scene, grasp, engine=engine, settings=settings)
    except SimulationError as exc:
        return {"verdict": None, "error": str(exc), "seconds": time.perf_counter() - start}
    seconds = time.perf_counter() - start
    return {
        "verdict": bool(result.held),
        "translation": result.max_translation,
        "rotation": result.max_rotation,
        "reason": result.reason,
        "start_penetration": result.pregrasp_penetration,
        "seconds": seconds,
        "simulated": result.steps * result.settings.dt,
    }


RECORD = Path(__file__).resolve().parents[1] / "tests/data/peers/dexgraspbench_hold.json"


#: The self-check's shift of the object [m]: far below any grasp's tolerance.
SHIFT = 2e-4
#: The self-check's MuJoCo runs: at half the step, and with the object moved by SHIFT.
PERTURBED = ("mujoco_half_dt", "mujoco_shifted")


def _grasp(scene, entry: dict, shift: float = 0.0):
    pose = np.array(entry["obj_pose"], dtype=float)
    pose[0] += shift
    stages = (entry[k] for k in ("pregrasp_qpos", "grasp_qpos", "squeeze_qpos"))
    return pg.grasp_from_qpos(scene, pose, *stages)


def evaluate(task: tuple[list[dict], float, bool, float | None]) -> list[dict]:
    """Simulate each recorded grasp (all of one hand and object) in both engines (MuJoCo with
    its own step when given); with the self check, in MuJoCo again at half the step and with the
    object moved by SHIFT along x."""
    entries, torsion_mu, (self_check, robust), mujoco_dt = task
    settings = pg.HoldSettings(torsion_mu=torsion_mu)
    per_engine = {
        "pinocchio": settings,
        "mujoco": settings if mujoco_dt is None else settings.replace(dt=mujoco_dt),
    }
    scene = pg.load_scene(entries[0]["object"], hand=entries[0]["hand"], free_object=True)
    rows = []
    for entry in entries:
        grasp = _grasp(scene, entry)
        row = {k: entry[k] for k in ("hand", "object", "source", "held", "delta_pos")}
        for engine in ("mujoco",) if self_check else pg.ENGINES:
            row[engine] = _simulate(scene, grasp, engine, per_engine[engine])
        if self_check or robust:
            half = settings.replace(dt=settings.dt / 2)
            row["mujoco_half_dt"] = _simulate(scene, grasp, "mujoco", half)
            row["mujoco_shifted"] = _simulate(
                scene, _grasp(scene, entry, SHIFT), "mujoco", settings
            )
        rows.append(row)
    return rows


def _self_check(rows: list[dict], as_json: bool, wall: float) -> None:
    """How often MuJoCo's verdict survives half the step, or the object moved by SHIFT."""
    out: dict[str, object] = {"grasps": len(rows), "shift_m": SHIFT, "wall_seconds": wall}
    for key in PERTURBED:
        kept = [
            r for r in rows if r[key]["verdict"] is not None and r["mujoco"]["verdict"] is not None
        ]
        changed = [r for r in kept if r[key]["verdict"] != r["mujoco"]["verdict"]]
        out[f"agreement_{key.removeprefix('mujoco_')}"] = 1.0 - len(changed) / max(len(kept), 1)
        print(
            f"MuJoCo against itself ({key.removeprefix('mujoco_').replace('_', ' ')}): "
            f"{len(kept) - len(changed)} of {len(kept)} verdicts the same"
        )
        for r in changed:
            print(
                f"  changed: {r['hand']} {r['object']} {r['source']}: "
                f"{r['mujoco']['verdict']} ({r['mujoco']['translation'] * 1e3:.1f} mm, "
                f"{r['mujoco']['rotation']:.1f} deg) -> {r[key]['verdict']} "
                f"({r[key]['translation'] * 1e3:.1f} mm, {r[key]['rotation']:.1f} deg)"
            )
    if as_json:
        print(json.dumps(out))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit", type=int, default=None, help="the first N grasps only")
    parser.add_argument(
        "--torsion-mu",
        type=float,
        default=pg.HoldSettings().torsion_mu,
        help="torsional friction [m] of both engines (DexGraspBench's 0.02; 0: point contacts)",
    )
    checks = parser.add_mutually_exclusive_group()
    checks.add_argument(
        "--self-check",
        action="store_true",
        help="also run MuJoCo at half the step and with the object moved 0.2 mm: how often "
        "MuJoCo agrees with itself bounds the agreement two engines can reach",
    )
    checks.add_argument(
        "--robust",
        action="store_true",
        help="run the self check's MuJoCo runs beside both engines, and give the agreement on "
        "the grasps whose MuJoCo verdict survives them",
    )
    parser.add_argument(
        "--mujoco-dt",
        type=float,
        default=None,
        help="MuJoCo's time step [s] (default: the protocol's 4 ms, as Pinocchio's)",
    )
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", action="store_true", help="end with one JSON line")
    args = parser.parse_args(argv)
    record = json.loads(RECORD.read_text())
    entries = record["grasps"][: args.limit]
    pairs: dict[tuple[str, str], list[dict]] = {}
    for entry in entries:
        pairs.setdefault((entry["hand"], entry["object"]), []).append(entry)
    # Many small tasks, so that the workers stay busy: at most 8 grasps each.
    tasks = [
        (group[i : i + 8], args.torsion_mu, (args.self_check, args.robust), args.mujoco_dt)
        for group in pairs.values()
        for i in range(0, len(group), 8)
    ]
    hands = sorted({e["hand"] for e in entries})
    start = time.perf_counter()
    if args.workers > 1:
        with worker_pool(args.workers) as pool:
            rows = [r for part in pool.map(evaluate, tasks) for r in part]
    else:
        rows = [r for t in tasks for r in evaluate(t)]
    wall = time.perf_counter() - start
    if args.self_check:
        _self_check(rows, args.json, wall)
        return
    failed = {e: sum(r[e]["verdict"] is None for r in rows) for e in pg.ENGINES}
    peer = np.array(
        [r["held"] for r in rows if all(r[e]["verdict"] is not None for e in pg.ENGINES)]
    )
    both = [r for r in rows if all(r[e]["verdict"] is not None for e in pg.ENGINES)]
    pin_held = np.array([r["pinocchio"]["verdict"] for r in both], dtype=bool)
    mj_held = np.array([r["mujoco"]["verdict"] for r in both], dtype=bool)
    agreement = float((pin_held == mj_held).mean()) if both else float("nan")
    # Grasps whose pregrasp does not penetrate (beyond the contact margin): the verdict is then
    # the grip's, not how fast an engine pushes a start penetration out.
    clean = np.array(
        [r["pinocchio"]["start_penetration"] <= pg.HoldSettings().margin for r in both], dtype=bool
    )
    agreement_clean = float((pin_held == mj_held)[clean].mean()) if clean.any() else float("nan")
    # Grasps whose MuJoCo verdict is the same at half the step and with the object moved SHIFT.
    steady = np.array(
        [
            args.robust and all(r[k]["verdict"] == r["mujoco"]["verdict"] for k in PERTURBED)
            for r in both
        ],
        dtype=bool,
    )
    agreement_steady = float((pin_held == mj_held)[steady].mean()) if steady.any() else float("nan")
    confusion = {
        "both_held": int((pin_held & mj_held).sum()),
        "pinocchio_only": int((pin_held & ~mj_held).sum()),
        "mujoco_only": int((~pin_held & mj_held).sum()),
        "neither": int((~pin_held & ~mj_held).sum()),
    }
    timing = {
        e: sum(r[e]["seconds"] for r in both) / max(sum(r[e]["simulated"] for r in both), 1e-12)
        for e in pg.ENGINES
    }
    with_peer = {
        "pinocchio": float((pin_held == peer).mean()) if both else float("nan"),
        "mujoco": float((mj_held == peer).mean()) if both else float("nan"),
    }
    print(
        f"{len(both)} grasps in both engines ({sum(r['source'] == 'planned' for r in both)} "
        f"planned), DexGraspBench's protocol; simulation errors (no verdict, left out): "
        f"pinocchio {failed['pinocchio']}, mujoco {failed['mujoco']}"
    )
    print(
        f"verdicts: the engines agree on {agreement:.1%}; with DexGraspBench's own run "
        f"({record['commit'][:7]}, MuJoCo {record['ran_with']['mujoco']}, {peer.mean():.1%} held): "
        f"pinocchio {with_peer['pinocchio']:.1%}, mujoco {with_peer['mujoco']:.1%}"
    )
    print(
        f"on the {int(clean.sum())} grasps whose pregrasp does not penetrate: {agreement_clean:.1%}"
    )
    if args.robust:
        print(
            f"on the {int(steady.sum())} grasps whose MuJoCo verdict survives half the step and "
            f"a {SHIFT * 1e3:g} mm shift: {agreement_steady:.1%}"
        )
    print(f"{'':>18} {'mujoco held':>12} {'mujoco not':>11}")
    print(f"{'pinocchio held':>18} {confusion['both_held']:12d} {confusion['pinocchio_only']:11d}")
    print(f"{'pinocchio not':>18} {confusion['mujoco_only']:12d} {confusion['neither']:11d}")
    per_hand = {}
    for hand in hands:
        mine = [r for r in both if r["hand"] == hand]
        planned = [r for r in mine if r["source"] == "planned"]
        per_hand[hand] = {
            "grasps": len(mine),
            "planned": len(planned),
            **{
                f"planned_held_{e}": float(np.mean([r[e]["verdict"] for r in planned]))
                if planned
                else float("nan")
                for e in pg.ENGINES
            },
            **{
                f"held_{e}": float(np.mean([r[e]["verdict"] for r in mine]))
                if mine
                else float("nan")
                for e in pg.ENGINES
            },
        }
        h = per_hand[hand]
        print(
            f"  {hand:>13}: {len(mine):3d} grasps, held pinocchio {h['held_pinocchio']:6.1%} "
            f"mujoco {h['held_mujoco']:6.1%}; planned ({len(planned)}) held pinocchio "
            f"{h['planned_held_pinocchio']:6.1%} mujoco {h['planned_held_mujoco']:6.1%}"
        )
    disagreements = []
    for r in both:
        if r["pinocchio"]["verdict"] != r["mujoco"]["verdict"]:
            entry = {
                "hand": r["hand"],
                "object": r["object"],
                "source": r["source"],
                **{
                    f"{e}_{k}": r[e][k]
                    for e in pg.ENGINES
                    for k in ("verdict", "translation", "rotation")
                },
            }
            disagreements.append(entry)
            print(
                f"  disagree: {r['hand']} {r['object']} {r['source']}: pinocchio "
                f"{r['pinocchio']['verdict']} ({r['pinocchio']['translation'] * 1e3:.1f} mm, "
                f"{r['pinocchio']['rotation']:.1f} deg), mujoco {r['mujoco']['verdict']} "
                f"({r['mujoco']['translation'] * 1e3:.1f} mm, {r['mujoco']['rotation']:.1f} deg), "
                f"DexGraspBench {r['held']} ({r['delta_pos'] * 1e3:.1f} mm)"
            )
    print(
        f"compute per simulated second: pinocchio {timing['pinocchio']:.3f} s, mujoco "
        f"{timing['mujoco']:.3f} s ({args.workers} workers; wall {wall:.0f} s; DexGraspBench's own "
        f"run: {record['seconds'] / max(len(record['grasps']), 1):.3f} s per grasp)"
    )
    if args.json:
        print(
            json.dumps(
                {
                    "grasps": len(both),
                    "protocol": "dexgraspbench",
                    "torsion_mu": args.torsion_mu,
                    "mujoco_dt": args.mujoco_dt or pg.HoldSettings().dt,
                    "agreement": agreement,
                    "agreement_without_start_penetration": agreement_clean,
                    "grasps_without_start_penetration": int(clean.sum()),
                    "agreement_mujoco_steady": agreement_steady,
                    "grasps_mujoco_steady": int(steady.sum()),
                    "agreement_with_dexgraspbench": with_peer,
                    "held_rate_dexgraspbench": float(peer.mean()) if both else float("nan"),
                    "confusion": confusion,
                    "held_rate_pinocchio": float(pin_held.mean()) if both else float("nan"),
                    "held_rate_mujoco": float(mj_held.mean()) if both else float("nan"),
                    "s_per_sim_s_pinocchio": timing["pinocchio"],
                    "s_per_sim_s_mujoco": timing["mujoco"],
                    "simulation_errors": failed,
                    "per_hand": per_hand,
                    "disagreements": disagreements,
                    "wall_seconds": wall,
                }
            )
        )


if __name__ == "__main__":
    # Time the compiled kernels, never their Python code (pingrasp.core._jit).
    os.environ.setdefault("PINGRASP_COMPILE", "always")
    main()
