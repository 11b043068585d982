"""Run DexGraspBench's own hold test (``fcMocapEval.run``) on grasps pingrasp wrote, and record it.

DexGraspBench's ``src/`` is loaded unmodified from a checkout (``src/task/eval_func``, ``src/util``);
the package ``task`` is entered without its ``__init__`` (which imports the format converters and
the USD viewer, not used here), and the modules it imports only for other functions get empty
stand-ins: ``torch`` (``rot_util``'s PyTorch3D helpers), ``imageio`` (debug GIFs) and ``qpsolvers``
(the analytic metrics, switched off here as in a simulation-only run). The configuration is
``config/task/eval.yaml`` with ``config/hand/allegro.yaml``'s ``mocap: True``, the hand's XML being
the ``hand.xml`` that ``pingrasp.save_grasps`` wrote beside each grasp.

With ``--examples shadow`` it runs instead on DexGraspBench's own example grasps
(``output/example_shadow/graspdata``: 400 Shadow-hand grasps of 5 objects at 4 scales) with
``config/hand/shadow.yaml``; its hand XML takes MuJoCo Menagerie's Shadow meshes from
``third_party/mujoco_menagerie/shadow_hand/assets`` of the checkout, which must be a work tree.

Usage (the peer's code is never part of pingrasp; DexGraspBench pins mujoco 3.3.2, numpy 1.26)::

    git clone https://github.com/JYChen18/DexGraspBench /tmp/DexGraspBench
    python -m venv /tmp/dgb && /tmp/dgb/bin/pip install numpy==1.26.4 "scipy>=1.14" \\
        mujoco==3.3.2 transforms3d trimesh pyyaml
    python scripts/peers/hold_grasps.py --out /tmp/hold_grasps
    /tmp/dgb/bin/python scripts/peers/dexgraspbench_hold.py --source /tmp/DexGraspBench \\
        --grasps /tmp/hold_grasps --out tests/data/peers/dexgraspbench_hold.json
    cd /tmp/DexGraspBench && /tmp/dgb/bin/python /path/to/scripts/peers/dexgraspbench_hold.py \
        --source . --examples shadow --out tests/data/peers/dexgraspbench_examples_hold.json
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import tempfile
import time
import types
from pathlib import Path

import numpy as np
import yaml
from grasps import commit_of, read_source, write_json


class Anything(types.ModuleType):
    """Any attribute, any call: functions that need it are defined, never run."""

    def __getattr__(self, name):
        return Anything(name)

    def __call__(self, *args, **kwargs):
        return args[0] if len(args) == 1 and callable(args[0]) else Anything("result")


def namespace(value):
    """A YAML mapping as attributes (what Hydra's config gives DexGraspBench)."""
    if isinstance(value, dict):
        return types.SimpleNamespace(**{k: namespace(v) for k, v in value.items()})
    return value


def load_peer(source: Path, in_place: bool = False):
    """DexGraspBench's fcMocapEval, from its files in a temporary tree (``in_place``: from the
    work tree itself, where its ``hand_util`` takes the checkout as its mesh folder)."""
    if in_place:
        return _enter(source / "src")
    tree = Path(tempfile.mkdtemp()) / "src"
    where = ["-C", str(source)] if (source / ".git").exists() else ["--git-dir", str(source)]
    names = subprocess.run(
        ["git", *where, "ls-tree", "-r", "--name-only", "HEAD", "src"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    for relative in names:
        if relative.endswith(".py"):
            target = tree.parent / relative
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(read_source(source, relative))
    return _enter(tree)


def _enter(tree: Path):
    for name in ("torch", "imageio", "qpsolvers"):
        sys.modules[name] = Anything(name)
    sys.modules["torch"].Tensor = type("Tensor", (), {})  # scipy asks "is this a tensor?"
    sys.path.insert(0, str(tree))
    task = types.ModuleType("task")
    task.__path__ = [str(tree / "task")]
    sys.modules["task"] = task
    from task.eval_func.fc_mocap import fcMocapEval

    return fcMocapEval


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--source", type=Path, required=True, help="a DexGraspBench checkout")
    parser.add_argument("--grasps", type=Path, help="hold_grasps.py's folder")
    parser.add_argument("--examples", choices=["shadow"], help="the checkout's example grasps")
    parser.add_argument("--out", type=Path, required=True, help="the JSON record to write")
    args = parser.parse_args()

    if args.examples:
        examples(args)
        return
    if args.grasps is None:
        parser.error("give --grasps (hold_grasps.py's folder) or --examples")
    fc_mocap_eval = load_peer(args.source)
    task = yaml.safe_load(read_source(args.source, "config/task/eval.yaml"))
    task["pene_contact_metrics"] = None  # a simulation-only run
    task["analytic_fc_metrics"] = None
    task["debug_dir"] = None
    hand = yaml.safe_load(read_source(args.source, "config/hand/allegro.yaml"))
    manifest = json.loads((args.grasps / "manifest.json").read_text())
    evaluated = Path(tempfile.mkdtemp())
    rows = []
    start = time.perf_counter()
    for entry in manifest["grasps"]:
        grasp_dir = args.grasps / Path(entry["file"]).parent
        configs = namespace(
            {
                "setting": "fc",
                "task": task,
                "hand": {**hand, "xml_path": str(args.grasps / entry["hand_xml"])},
                "grasp_dir": str(grasp_dir),
                "eval_dir": str(evaluated / Path(entry["file"]).parent),
                "succ_dir": str(evaluated / "succ" / Path(entry["file"]).parent),
            }
        )
        npy = args.grasps / entry["file"]
        fc_mocap_eval(str(npy), configs).run()
        result = np.load(
            str(evaluated / entry["file"]), allow_pickle=True
        ).item()  # the peer's own output
        rows.append(
            {
                **entry,
                "held": bool(result["succ_flag"]),
                "delta_pos": float(result["delta_pos"]),
                "delta_angle": float(result["delta_angle"]),
            }
        )
    ran = "src/task/eval_func/fc_mocap.py fcMocapEval(...).run(), config/task/eval.yaml"
    record(args.source, ran, {}, start, rows, args.out)


def record(source: Path, ran: str, extra: dict, start: float, rows: list, out: Path) -> None:
    """Write the peer's verdicts with its commit and the versions it ran with."""
    import mujoco

    write_json(
        {
            "peer": "JYChen18/DexGraspBench",
            "commit": commit_of(source),
            "ran": ran,
            **extra,
            "ran_with": {
                "mujoco": mujoco.__version__,
                "numpy": np.__version__,
                "python": platform.python_version(),
            },
            "seconds": time.perf_counter() - start,
            "grasps": rows,
        },
        out,
    )
    held = np.mean([r["held"] for r in rows])
    print(f"{len(rows)} grasps, {held:.1%} held in DexGraspBench's test -> {out}")


def examples(args: argparse.Namespace) -> None:
    """DexGraspBench's own example grasps in its own test (run from the checkout)."""

    source = args.source.resolve()
    meshes = source / "third_party/mujoco_menagerie/shadow_hand/assets"
    if not meshes.is_dir():
        raise SystemExit(f"{meshes}: missing (MuJoCo Menagerie's shadow_hand/assets)")
    fc_mocap_eval = load_peer(source, in_place=True)
    task = yaml.safe_load(read_source(source, "config/task/eval.yaml"))
    task["pene_contact_metrics"] = None  # a simulation-only run
    task["analytic_fc_metrics"] = None
    task["debug_dir"] = None
    hand = yaml.safe_load(read_source(source, f"config/hand/{args.examples}.yaml"))
    hand["xml_path"] = str(source / hand["xml_path"].strip())
    root = source / f"output/example_{args.examples}/graspdata"
    evaluated = Path(tempfile.mkdtemp())
    rows = []
    start = time.perf_counter()
    for npy in sorted(root.rglob("*.npy")):
        relative = npy.relative_to(root)
        configs = namespace(
            {
                "setting": "fc",
                "task": task,
                "hand": hand,
                "grasp_dir": str(npy.parent),
                "eval_dir": str(evaluated / relative.parent),
                "succ_dir": str(evaluated / "succ" / relative.parent),
            }
        )
        fc_mocap_eval(str(npy), configs).run()
        result = np.load(str(evaluated / relative), allow_pickle=True).item()
        rows.append(
            {
                "file": str(relative),
                "held": bool(result["succ_flag"]),
                "delta_pos": float(result["delta_pos"]),
                "delta_angle": float(result["delta_angle"]),
            }
        )
    ran = (
        "src/task/eval_func/fc_mocap.py fcMocapEval(...).run(), config/task/eval.yaml, "
        f"config/hand/{args.examples}.yaml, on output/example_{args.examples}/graspdata"
    )
    extra = {"menagerie_meshes": "shadow_hand/assets of MuJoCo Menagerie"}
    record(source, ran, extra, start, rows, args.out)


if __name__ == "__main__":
    main()
