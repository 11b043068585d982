"""The ``pingrasp`` command: ``demo``, ``analyze``, ``score`` and ``view``.

Every error a user can cause (an unknown object, a missing file, malformed JSON, a field of the wrong
type, a zero normal) ends with one line ``pingrasp: error: ...`` on stderr and exit status 2.

Grasp files (``pingrasp score FILE``) are JSON, described and validated in :mod:`pingrasp.grasp_file`
(schema: ``pingrasp/grasp_file.schema.json``). With ``--json``, an error is also printed on stdout as
one JSON object ``{"error": ..., "type": ..., "exit_status": 2}``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import signal
import sys
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import NoReturn, TextIO

import numpy as np
import pinocchio as pin

from . import grasp_file as grasp_file_module
from ._files import check_outputs, printable, write_all
from ._processes import Executor, worker_pool
from ._version import __version__
from .analysis.batch import STATUS_REASONS, score_grasps
from .analysis.closure import CONES
from .core.grasp_batch import GraspBatch
from .core.scaling import TORQUE_SCALE_RULE
from .errors import CommandError, PingraspError
from .grasp_file import GraspFile, load_grasp_file
from .planning.planner import METRICS
from .report import CONE_WORDS, GraspReport, analyze_grasp
from .scene.hands import SHIPPED_HANDS
from .scene.scene import INERTIA_SOURCES, SHIPPED_OBJECTS, load_scene

#: The most processes ``--workers`` starts: four per core (100,000 used to start them all at once).
MAX_WORKERS = 4 * (os.cpu_count() or 1)

__all__ = [
    "DEFAULT_OBJECT",
    "MAX_VIEW_SECONDS",
    "analyze",
    "build_parser",
    "main",
]

DEFAULT_OBJECT = "cylinder"


class _Parser(argparse.ArgumentParser):
    """argparse, with its usage errors in pingrasp's one-line form (status 2)."""

    def error(self, message: str) -> NoReturn:
        raise CommandError(f"{message} (see '{self.prog} --help')")


class _Help(argparse.RawDescriptionHelpFormatter):
    """Descriptions as written, and every option's default in its help (when it has one)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (
            "%(default)" not in text
            and action.option_strings
            and default is not None
            and default is not False
            and default is not argparse.SUPPRESS
        ):
            text += " (default: %(default)s)"
        return text


def _plain(text: str) -> str:
    """Docstring text for a terminal: Sphinx roles and literals as plain words."""
    text = re.sub(r":[a-z]+:`~?(?:[\w.]+\.)?([^`]+)`", r"\1", text)
    text = re.sub(r"``([^`]+)``", r"'\1'", text)
    return text.replace("::\n", ":\n")


#: Library keywords in warnings, as the flags that set them.
_FLAG_WORDS = (
    (re.compile(r"Pass scale= to load_scene"), "pass --scale"),
    (re.compile(r"\bscale=([0-9.e-]+)"), r"--scale \1"),
    (re.compile(r'load_scene\(\.\.\., inertia="geometry"\)'), "--inertia geometry"),
    (re.compile(r"\bconvex=True"), "--convex"),
)


def _warning_line(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: TextIO | None = None,
    line: str | None = None,
) -> None:
    """A warning as one line, ``pingrasp: warning: ...``, naming the flag instead of the keyword."""
    text = str(message).splitlines()[0]
    for pattern, flag in _FLAG_WORDS:
        text = pattern.sub(flag, text)
    print(f"pingrasp: warning: {text}", file=sys.stderr)


#: The longest a viewer may stay open with --seconds [s] (a year; without it, until Ctrl-C).
MAX_VIEW_SECONDS = 365 * 86400.0


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and 0.0 < value <= MAX_VIEW_SECONDS):
        raise argparse.ArgumentTypeError(
            f"must be a number of seconds in (0, {MAX_VIEW_SECONDS:.0f}], got {text!r}"
        )
    return value


def _progress(enabled: bool, step: int, total: int, what: str) -> None:
    if enabled:
        print(f"[{step}/{total}] {what}", file=sys.stderr, flush=True)


#: The largest ``--pose`` angle accepted [rad] (two turns; 1e300 used to be taken as an angle).
MAX_POSE_ANGLE = 4 * math.pi
#: The largest ``--pose`` coordinate accepted [m].
MAX_POSE_COORDINATE = 1e3


def _pose(values: list[float] | None) -> pin.SE3 | None:
    if values is None:
        return None
    if not all(math.isfinite(v) for v in values):
        raise CommandError(f"--pose must be six finite numbers, got {values}")
    x, y, z, roll, pitch, yaw = values
    if max(abs(x), abs(y), abs(z)) > MAX_POSE_COORDINATE:
        raise CommandError(
            f"--pose X Y Z must be within {MAX_POSE_COORDINATE:g} m of the hand, got {[x, y, z]}"
        )
    if max(abs(roll), abs(pitch), abs(yaw)) > MAX_POSE_ANGLE:
        raise CommandError(
            f"--pose ROLL PITCH YAW must be within +-4 pi rad (two turns), got {[roll, pitch, yaw]}"
        )
    return pin.SE3(pin.rpy.rpyToMatrix(roll, pitch, yaw), np.array([x, y, z]))


def analyze(
    obj: str,
    *,
    pose: pin.SE3 | None = None,
    mu: float = 0.5,
    contact_model: str = "point_friction",
    progress: bool = False,
    total: int = 5,
    hand: str = "three_finger",
    convex: bool = False,
    scale: float = 1.0,
    torsion_mu: float = 0.0,
    inertia: str = "file",
    mass: float | None = None,
    density: float | None = None,
    cone: str = "exact",
) -> GraspReport:
    """Load the scene, close the hand and :func:`~pingrasp.analyze_grasp` it, saying each stage
    on stderr when ``progress``."""
    _progress(progress, 1, total, f"loading the {printable(hand)} hand and {printable(obj)}")
    scene = load_scene(
        obj,
        hand=hand,
        object_pose=pose,
        free_object=True,
        convex=convex,
        scale=scale,
        inertia=inertia,
        mass=mass,
        density=density,
    )
    _progress(progress, 2, total, "closing the hand (coal distance queries)")
    grasp = scene.close_hand(mu=mu, contact_model=contact_model, torsion_mu=torsion_mu)
    stages = iter(range(3, total + 1))
    return analyze_grasp(
        scene,
        grasp,
        mu=mu,
        contact_model=contact_model,
        torsion_mu=torsion_mu,
        cone=cone,
        progress=lambda what: _progress(progress, next(stages), total, what),
    )


def _print_report(report: dict) -> None:
    print(
        f"pingrasp {__version__}: {report['hand']} hand on the {report['object']} ({report['object_geometry']})"
    )
    torsion = f", torsion_mu = {report['torsion_mu']} m" if report["model"] == "soft_finger" else ""
    print(f"  contact model {report['model']}, mu = {report['mu']}{torsion}")
    print(f"  {'finger':>6}  {'link':>14}  {'point [m]':>28}  {'inward normal':>28}")
    for c in report["contacts"]:
        point = np.array2string(np.array(c["point"]), precision=4, suppress_small=True)
        normal = np.array2string(np.array(c["normal"]), precision=3, suppress_small=True)
        print(f"  {c['finger']:>6}  {c['link']:>14}  {point:>28}  {normal:>28}")
    for key in ("missed", "blocked"):
        if report[key]:
            print(f"  {key}: {', '.join(report[key])}")
    if "grasp_map_shape" not in report:
        print("  no link of the hand touches the object")
        return
    rows, cols = report["grasp_map_shape"]
    print(f"  grasp map G: {rows} x {cols}, rank {report['grasp_map_rank']}")
    # The headline: epsilon with its norm and torque scale, then the forces that hold the weight;
    # the verdict and the depth of closure (the margin) after them.
    print(
        f"  epsilon (L1, {CONE_WORDS[report['cone']]}, torque scale "
        f"{report['torque_scale']:.1f} 1/m = 1 / object radius): {report['epsilon']:.4f} N"
    )
    mass = report["object_mass"] * 1e3
    if report["holds_weight"]:
        norm = float(np.linalg.norm(report["forces"]))
        print(f"  holding forces against gravity ({mass:.0f} g): |f| = {norm:.3f} N")
    else:
        print(f"  no forces in the cones hold the object's weight ({mass:.0f} g)")
    verdict = "yes" if report["force_closure"] else "no"
    print(
        f"  force closure: {verdict} ({report['status']}), depth of closure "
        f"{report['margin']:.4f} (invariant under linear maps of wrench space; not a quality)"
    )
    if report["unresisted_wrench"] is not None:
        print(f"  unresisted wrench: {np.round(report['unresisted_wrench'], 4).tolist()}")
    if "skipped" in report.get("static_check", {}):
        print(f"  dynamics check skipped: {report['static_check']['skipped']}")
    elif "static_check" in report:
        check = report["static_check"]
        print(
            f"  dynamics check (Pinocchio constraintDynamics with tau = C + J_h^T f*): max acceleration "
            f"{check['max_acceleration']:.1e}, force difference {check['max_force_difference']:.1e} N"
        )


def _scene_html(full: GraspReport, path: Path, progress: bool) -> bytes:
    """The report's scene as one HTML page (written by the caller, through _files.write_all)."""
    _progress(progress, 6, 6, f"drawing the scene (meshcat on 127.0.0.1) into {path}")
    return full.to_html().encode("utf-8")


def _cmd_demo(args: argparse.Namespace) -> int:
    outputs = check_outputs(
        {"--html": None if args.no_html else args.html},
        {"--object": args.object, "--hand": args.hand},
    )
    report = analyze(
        args.object,
        pose=_pose(args.pose),
        mu=args.mu,
        progress=not args.quiet,
        total=5 if args.no_html else 6,
        hand=args.hand,
        cone=args.cone,
        **_object_options(args),
    )
    _print_report(report.to_dict())
    if "--html" in outputs:
        path = outputs["--html"]
        write_all([(path, _scene_html(report, path, not args.quiet))])
        print(f"  scene written to {path.resolve()} (open it in a browser)")
    return 0


def _cmd_analyze(args: argparse.Namespace) -> int:
    outputs = check_outputs({"--html": args.html}, {"--object": args.object, "--hand": args.hand})
    report = analyze(
        args.object,
        pose=_pose(args.pose),
        mu=args.mu,
        contact_model=args.contact_model,
        progress=not (args.json or args.quiet),
        hand=args.hand,
        torsion_mu=args.torsion_mu,
        total=6 if args.html else 5,
        cone=args.cone,
        **_object_options(args),
    )
    if args.json:
        print(json.dumps(report.to_dict()))
    else:
        _print_report(report.to_dict())
    if "--html" in outputs:
        path = outputs["--html"]
        write_all([(path, _scene_html(report, path, not args.json))])
    return 0


def _cmd_score(args: argparse.Namespace) -> int:
    if not 1 <= args.workers <= MAX_WORKERS:
        raise CommandError(f"--workers must be from 1 to {MAX_WORKERS}, got {args.workers}")
    plot = None if args.plot is None else _plot_path(args.plot)
    outputs = check_outputs({"--csv": args.csv, "--plot": plot}, {"FILE": args.file})
    if "--plot" in outputs:
        _check_plot_format(outputs["--plot"])
    grasp_file = load_grasp_file(args.file)
    if args.workers == 1:
        return _score(args, grasp_file, None, outputs)
    with worker_pool(args.workers) as executor:
        return _score(args, grasp_file, executor, outputs)


def _score(
    args: argparse.Namespace,
    grasp_file: GraspFile,
    executor: Executor | None,
    outputs: dict[str, Path],
) -> int:
    num = len(grasp_file.points)
    results: list[dict | None] = [None] * num
    # The file's torque scale, else the rule of pingrasp.core.scaling (1 / object_radius when the file
    # gives it, else 1 / max |p| per grasp): one array of scales per call, never a split by scale.
    rule = TORQUE_SCALE_RULE if grasp_file.torque_scale is None else grasp_file.torque_scale
    # Chunks of 512 pyramid grasps (about 1 ms a grasp with epsilon, 4 contacts) or 64 exact ones
    # (about 2-15 ms) keep the progress bar (on stderr, also with --json) moving about once a second.
    pyramid = grasp_file.cone == "pyramid"
    done, chunk = 0, 512 if pyramid else 64 * args.workers
    show = num > chunk and not args.quiet
    for start in range(0, num, chunk):
        part = range(start, min(start + chunk, num))
        batch = GraspBatch.from_arrays(
            grasp_file.points[part.start : part.stop],
            grasp_file.normals[part.start : part.stop],
            mu=grasp_file.mu,
            contact_model=grasp_file.contact_model,
            torsion_mu=grasp_file.torsion_mu,
        )
        scores = score_grasps(
            batch,
            cone=grasp_file.cone,
            cone_edges=grasp_file.cone_edges,
            torque_scale=rule,
            object_radius=grasp_file.object_radius,
            executor=executor,
            chunk_size=max(64 if pyramid else 16, -(-len(part) // (2 * args.workers))),
        )
        for k, j in enumerate(part):
            results[j] = {
                "index": j,
                "id": grasp_file.ids[j],
                "contacts": int(batch.counts[k]),
                "force_closure": bool(scores.is_force_closure[k]),
                "status": str(scores.status[k]),
                "epsilon": _number(scores.epsilon[k]),
                "torque_scale": float(scores.torque_scale[k]),
                "margin": _number(scores.margin[k]),
                "why": STATUS_REASONS[str(scores.status[k])],
            }
        done += len(part)
        if show:
            width = 30
            filled = int(width * done / num)
            print(
                f"\r  [{'#' * filled}{'.' * (width - filled)}] {done}/{num} grasps",
                end="",
                file=sys.stderr,
                flush=True,
            )
    if show:
        print(file=sys.stderr)
    rows = [r for r in results if r is not None]
    files = []
    if "--csv" in outputs:
        files.append((outputs["--csv"], _csv_bytes(rows)))
    if "--plot" in outputs:
        path = outputs["--plot"]
        files.append((path, _score_plot_bytes(path, rows, args.file)))
    write_all(files)
    if args.json:
        print(json.dumps(results))
    else:
        # Epsilon (L1) leads, with the torque scale it was measured at; the margin is printed as
        # the depth of closure, a verdict's robustness (it does not grow with mu), not a quality.
        print(
            f"{'grasp':>8} {'contacts':>8} {'closure':>8} {'epsilon L1 [N]':>14} "
            f"{'at [1/m]':>9} {'depth':>7}  status"
        )
        for r in results:
            if r is None:  # pragma: no cover - every grasp was scored above
                continue
            depth = "-" if r["margin"] is None else f"{r['margin']:.4f}"
            eps = "-" if r["epsilon"] is None else f"{r['epsilon']:.5f}"
            print(
                f"{printable(r['id']):>8} {r['contacts']:>8} {'yes' if r['force_closure'] else 'no':>8} "
                f"{eps:>14} {r['torque_scale']:>9.2f} {depth:>7}  {r['status']}"
            )
    return 0


#: Columns of ``pingrasp score --csv``.
CSV_COLUMNS = (
    "id",
    "index",
    "contacts",
    "force_closure",
    "status",
    "epsilon",
    "torque_scale",
    "margin",
    "why",
)


def _csv_bytes(rows: list[dict]) -> bytes:
    import csv
    import io

    stream = io.StringIO(newline="")
    writer = csv.DictWriter(stream, fieldnames=CSV_COLUMNS, extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: "" if row[k] is None else row[k] for k in CSV_COLUMNS})
    # An id read from the file may be a lone surrogate ("\ud800"), which UTF-8 cannot hold.
    return stream.getvalue().encode("utf-8", "backslashreplace")


#: Picture formats of ``pingrasp score --plot`` (matplotlib's raster and vector ones).
PLOT_FORMATS = ("png", "pdf", "svg", "jpg", "jpeg", "eps", "ps", "tif", "tiff", "webp")


def _plot_path(value: str) -> Path:
    """The ``--plot`` file: ``.png`` added when the name has no suffix (never to a folder or a
    device, which check_outputs refuses)."""
    if "\0" in value:
        raise CommandError(f"--plot {value!r} has a NUL byte; give a file path")
    path = Path(value)
    if (path.exists() and not path.is_file()) or path.suffix:
        return path
    return path.with_suffix(".png")


def _check_plot_format(path: Path) -> None:
    """A suffix matplotlib cannot write is refused before any work."""
    if path.suffix.lower().lstrip(".") not in PLOT_FORMATS:
        raise CommandError(
            f"--plot {path}: cannot draw a {path.suffix} file; use one of "
            + ", ".join(f".{f}" for f in PLOT_FORMATS)
        )


def _score_plot_bytes(path: Path, rows: list[dict], source: str) -> bytes:
    import io

    from .analysis.batch import GraspScores
    from .viz.plots import plot_scores

    def column(key: str) -> np.ndarray:
        return np.array([np.nan if r[key] is None else r[key] for r in rows], dtype=float)

    scores = GraspScores(
        is_force_closure=np.array([r["force_closure"] for r in rows], dtype=bool),
        margin=column("margin"),
        epsilon=column("epsilon"),
        status=np.array([r["status"] for r in rows]),
        torque_scale=column("torque_scale"),
        settled_by_rank=0,
        settled_by_certificate=0,
        solved=0,
        failed=0,
    )
    buffer = io.BytesIO()
    figure = plot_scores(scores, title=f"pingrasp score {printable(Path(source).name)}")
    figure.savefig(buffer, format=path.suffix.lower().lstrip("."))
    return buffer.getvalue()


def _number(value: float) -> float | None:
    """A float for JSON: NaN (not computed, or failed) becomes null."""
    return None if np.isnan(value) else float(value)


def _bar(stream_enabled: bool, what: str = "candidates") -> Callable[[int, int], None]:
    """A progress bar on stderr, redrawn at most every 0.2 s (and at the end)."""
    last = [0.0]

    def draw(done: int, total: int) -> None:
        now = time.monotonic()
        if not stream_enabled or (now - last[0] < 0.2 and done < total):
            return
        last[0] = now
        width = 30
        filled = int(width * done / max(total, 1))
        print(
            f"\r  [{'#' * filled}{'.' * (width - filled)}] {done}/{total} {what}",
            end="",
            file=sys.stderr,
            flush=True,
        )

    return draw


def _cmd_plan(args: argparse.Namespace) -> int:
    from .grasp_file import grasp_document
    from .planning.planner import plan_grasps

    if args.n <= 0:
        raise CommandError(f"-n must be >= 1, got {args.n}")
    out = "plan.json" if args.out is None else args.out
    outputs = check_outputs(
        {"--out": out, "--html": args.html}, {"--object": args.object, "--hand": args.hand}
    )
    if not 0 <= args.validate <= 10_000:
        raise CommandError(
            f"--validate must be from 0 to 10000 (grasps hold-tested), got {args.validate}"
        )
    if not 1 <= args.top <= 10_000:
        raise CommandError(
            f"--top must be from 1 to 10000 (grasps reported and written), got {args.top}"
        )
    scene = load_scene(args.object, hand=args.hand, free_object=True, **_object_options(args))
    plan = plan_grasps(
        scene,
        n_samples=args.n,
        seed=args.seed,
        time_budget=args.time_budget,
        mu=args.mu,
        progress=_bar(not args.quiet),
        validate=args.validate,
        cone=args.cone,
        metric=args.metric,
    )
    if not args.quiet:
        print(file=sys.stderr)
    top = plan.grasps[: args.top]
    ids: list[str | int] = [f"plan-{k}" for k in range(len(top))]
    document = grasp_document(
        [np.array([c.point for c in g.contacts]) for g in top],
        [np.array([c.normal for c in g.contacts]) for g in top],
        mu=args.mu,
        cone=args.cone,
        object_radius=scene.object_radius,
        ids=ids,
    )
    files = []
    if top:
        files.append((outputs["--out"], json.dumps(document, indent=1).encode("utf-8")))
        if "--html" in outputs:
            from .viz.viewer import grid_html

            html = grid_html(scene, top)
            files.append((outputs["--html"], html.encode("utf-8")))
    write_all(files)  # both or neither
    rows = [
        {
            "id": ids[k],
            "epsilon": g.epsilon,
            "margin": g.margin,
            "contacts": len(g.contacts),
            "torque_scale": g.torque_scale,
            "holding_force_norm": None
            if g.holding is None or not g.holding.feasible
            else g.holding.norm,
            "palm_position": g.palm_pose.translation.tolist(),
            "palm_quaternion": pin.SE3ToXYZQUAT(g.palm_pose)[3:].tolist(),
            "q": g.q.tolist(),
            "fingers": g.finger_status,
            "held": g.held,
            "hold_margin": g.hold_margin,
        }
        for k, g in enumerate(top)
    ]
    summary = {
        "object": scene.object_name,
        "hand": scene.hand.name,
        "closed": plan.closed,
        "skipped": plan.skipped,
        "distinct_force_closure": len(plan.grasps),
        "elapsed": plan.elapsed,
        "timings": plan.timings,
        "reason": plan.reason,
        "grasp_file": str(outputs["--out"].resolve()) if top else None,
        "grasps": rows,
    }
    if args.json:
        print(json.dumps(summary))
    else:
        print(
            f"pingrasp plan: {scene.hand.name} hand on the {scene.object_name}: {plan.closed} "
            f"candidates closed ({plan.skipped} skipped) in {plan.elapsed:.1f} s, "
            f"{len(plan.grasps)} distinct force-closure grasps"
        )
        if plan.reason:
            print(f"  {plan.reason}")
        for row in rows:
            holding = (
                "-" if row["holding_force_norm"] is None else f"{row['holding_force_norm']:.3f}"
            )
            print(
                f"  {row['id']:>8}  epsilon {row['epsilon']:.4f} N (L1, torque scale "
                f"{row['torque_scale']:.1f} 1/m)  holding |f| {holding} N  "
                f"{row['contacts']:>2} contacts  depth {row['margin']:.3f}"
            )
        if top:
            where = outputs["--out"].resolve()
            default = " (the default --out, in the current folder)" if args.out is None else ""
            print(f"  grasp file written: {where}{default} (pingrasp score {where})")
            if "--html" in outputs:
                print(f"  grid written: {outputs['--html'].resolve()}")
        else:
            print("  no grasp to write: no file was written")
    return 0


def _cmd_plan_set(args: argparse.Namespace) -> int:
    from .dataset import plan_dataset

    if (args.workers != 1) and args.scheduler:
        raise CommandError("give --workers (a local cluster) or --scheduler (an existing one)")
    if not 1 <= args.workers <= MAX_WORKERS:
        raise CommandError(f"--workers must be from 1 to {MAX_WORKERS}, got {args.workers}")
    if args.n <= 0:
        raise CommandError(f"-n must be >= 1, got {args.n}")
    settings = {
        "hand": args.hand,
        "grasps_per_object": args.per_object,
        "out": Path(args.out),  # plan_dataset refuses one that is not a folder
        "n_samples": args.n,
        "seed": args.seed,
        "mu": args.mu,
        "time_budget": args.time_budget,
        "progress": None if args.json or args.quiet else _bar(True, "objects"),
        **_object_options(args),
    }
    if args.workers == 1 and not args.scheduler:
        run = plan_dataset(args.paths, **settings)
    else:
        try:
            from distributed import Client, LocalCluster
        except ImportError as exc:
            raise CommandError(
                'plan-set --workers/--scheduler runs on Dask: pip install "pingrasp[cluster]"'
            ) from exc
        import logging

        if args.scheduler:
            with Client(args.scheduler) as client:
                run = plan_dataset(args.paths, executor=client, **settings)
        else:
            with (
                LocalCluster(
                    n_workers=args.workers,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address="127.0.0.1:0",
                    silence_logs=logging.ERROR,
                ) as cluster,
                Client(cluster) as client,
            ):
                run = plan_dataset(args.paths, executor=client, **settings)
    if not (args.json or args.quiet):
        print(file=sys.stderr)
    summary = {
        "out": str(run.out.resolve()),
        "table": str(run.table.resolve()),
        "objects": len(run.planned) + len(run.already_done),
        "planned": len(run.planned),
        "already_done": len(run.already_done),
        "failed": run.failed,
        "rows": run.rows,
        "seconds": run.seconds,
    }
    if args.json:
        print(json.dumps(summary))
    else:
        print(
            f"pingrasp plan-set: {summary['objects']} objects ({len(run.planned)} "
            f"planned in {run.seconds:.1f} s, {len(run.already_done)} already done, "
            f"{len(run.failed)} failed); table written: {summary['table']}"
        )
        for object_id, error in list(run.failed.items())[:10]:
            print(f"  {printable(object_id)}: {printable(error)}")
    return 0


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _cmd_view(args: argparse.Namespace) -> int:
    from .viz.viewer import GraspViewer

    report = analyze(
        args.object,
        pose=_pose(args.pose),
        mu=args.mu,
        progress=not args.quiet,
        hand=args.hand,
        cone=args.cone,
        **_object_options(args),
    )
    # SIGTERM and SIGHUP stop the viewer as Ctrl-C does (the server also ends by itself when this
    # process dies of anything, SIGKILL included: see pingrasp.viz._meshcat_server).
    for signum in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, _interrupt)
    with GraspViewer(report.scene) as viewer:
        viewer.show(report.grasp.q, report.grasp.contacts, report.holding_forces)
        print(f"meshcat viewer at {viewer.url} (127.0.0.1 only); Ctrl-C to stop", flush=True)
        try:
            if args.seconds is None:
                while True:
                    time.sleep(1.0)
            else:
                time.sleep(args.seconds)
        except KeyboardInterrupt:
            pass
    return 0


def _object_parser() -> _Parser:
    """The options of every subcommand that loads an object (see :func:`~pingrasp.load_scene`)."""
    parent = _Parser(add_help=False)
    group = parent.add_argument_group("object")
    group.add_argument(
        "--scale",
        type=float,
        default=1.0,
        help="multiply a mesh's coordinates by this (0.001 for millimetres), on top of a URDF's",
    )
    group.add_argument("--convex", action="store_true", help="use a mesh through its convex hull")
    group.add_argument(
        "--inertia",
        choices=INERTIA_SOURCES,
        default="file",
        help="the URDF's <inertial> (checked), or computed from the collision geometry",
    )
    group.add_argument(
        "--mass", type=float, default=None, help="the object's mass [kg] (scales the inertia)"
    )
    group.add_argument(
        "--density",
        type=float,
        default=None,
        help="the object's density [kg/m^3] (with --inertia geometry or a bare mesh)",
    )
    return parent


def _object_options(args: argparse.Namespace) -> dict:
    """The :func:`~pingrasp.load_scene` keywords the object options give."""
    return {
        "convex": args.convex,
        "scale": args.scale,
        "inertia": args.inertia,
        "mass": args.mass,
        "density": args.density,
    }


def _quiet_parser() -> _Parser:
    """--quiet, on every subcommand: no progress lines or bars on stderr."""
    parent = _Parser(add_help=False)
    parent.add_argument("--quiet", action="store_true", help="no progress lines or bars")
    return parent


def _pose_parser() -> _Parser:
    """--pose, on every subcommand that places the object itself."""
    parent = _Parser(add_help=False)
    parent.add_argument(
        "--pose",
        type=float,
        nargs=6,
        metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
        help="object pose in the hand's root frame [m, rad] (default: the hand's own)",
    )
    return parent


def _grasping_parser() -> _Parser:
    """--hand and --mu, on every subcommand that closes a hand on an object."""
    parent = _Parser(add_help=False)
    hands = f"a shipped hand ({', '.join(SHIPPED_HANDS)}) or a hand URDF path"
    parent.add_argument("--hand", default="three_finger", help=hands)
    parent.add_argument("--mu", type=float, default=0.5, help="friction coefficient [-]")
    return parent


def _cone_parser() -> _Parser:
    """--cone, on every subcommand that decides closure and measures epsilon."""
    parent = _Parser(add_help=False)
    parent.add_argument(
        "--cone",
        choices=CONES,
        default="exact",
        help="friction cones of closure and epsilon: the Coulomb cones themselves (exact) or the "
        "inscribed 8-edge pyramids",
    )
    return parent


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="pingrasp", description="Grasp analysis on Pinocchio.")
    quiet = _quiet_parser()
    grasping = _grasping_parser()
    loads = [_object_parser(), quiet, grasping]
    cones = _cone_parser()
    placed = [*loads, _pose_parser(), cones]
    parser.add_argument("--version", action="version", version=f"pingrasp {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    objects = f"a shipped object ({', '.join(SHIPPED_OBJECTS)}) or a URDF/mesh path"

    demo = sub.add_parser(
        "demo",
        help="close the hand on an object, report, write an HTML view",
        parents=placed,
        formatter_class=_Help,
    )
    demo.add_argument("--object", default=DEFAULT_OBJECT, help=objects)
    demo.add_argument("--html", default="pingrasp_demo.html", help="where to write the scene")
    demo.add_argument("--no-html", action="store_true", help="do not write the HTML file")
    demo.set_defaults(run=_cmd_demo)

    an = sub.add_parser(
        "analyze",
        help="analyse the hand's grasp of an object",
        parents=placed,
        formatter_class=_Help,
    )
    an.add_argument("--object", required=True, help=objects)
    an.add_argument(
        "--torsion-mu",
        type=float,
        default=0.0,
        help="soft-finger torsional friction coefficient [m] (with --contact-model soft_finger)",
    )
    an.add_argument("--html", default=None, help="also write the scene as one HTML file")
    an.add_argument(
        "--contact-model",
        default="point_friction",
        help="frictionless, point_friction or soft_finger",
    )
    an.add_argument("--json", action="store_true", help="machine-readable output")
    an.set_defaults(run=_cmd_analyze)

    score = sub.add_parser(
        "score",
        help="score grasps from a JSON file (see 'pingrasp score --help')",
        description="Score grasps given as contact points and inward normals.\n\n"
        + _plain(grasp_file_module.__doc__.split("\n\n", 1)[1]),
        parents=[quiet],
        formatter_class=_Help,
    )
    score.add_argument("file", help="the JSON grasp file")
    score.add_argument("--json", action="store_true", help="machine-readable output")
    score.add_argument(
        "--workers",
        type=int,
        default=1,
        help="score in this many processes (results are the same, bit for bit)",
    )
    score.add_argument(
        "--csv", metavar="FILE", help="also write the scores as CSV, one row per grasp, with its id"
    )
    score.add_argument(
        "--plot",
        metavar="FILE",
        help='also draw the epsilon distribution and closure rate (PNG; needs "pingrasp[plot]")',
    )
    score.set_defaults(run=_cmd_score)

    plan = sub.add_parser(
        "plan",
        help="find good grasps of an object with a hand, ranked",
        parents=[*loads, cones],
        formatter_class=_Help,
    )
    plan.add_argument("--object", required=True, help=objects)
    plan.add_argument(
        "-n",
        type=int,
        default=200,
        help="random approach poses to close (then as many annealing steps)",
    )
    plan.add_argument("--seed", type=int, default=0, help="random seed (same seed, same plan)")
    plan.add_argument("--top", type=int, default=10, help="how many grasps to report and write")
    plan.add_argument("--time-budget", type=_seconds, default=None, help="stop after this long [s]")
    plan.add_argument(
        "--metric",
        choices=METRICS,
        default="epsilon",
        help="what ranks the grasps: epsilon, the closure margin, or the holding margin against "
        "DexGraspBench's pushes (an LP per push and force-closure candidate)",
    )
    plan.add_argument(
        "--validate",
        type=int,
        default=0,
        help="run the hold test (DexGraspBench's protocol, Pinocchio) on this many best grasps "
        "and rank the held ones first",
    )
    plan.add_argument(
        "--out",
        default=None,
        help="the grasp file written (pingrasp score reads it); default plan.json in the current "
        "folder",
    )
    plan.add_argument("--json", action="store_true", help="machine-readable output")
    plan.add_argument(
        "--html", default=None, help="write the top grasps as one HTML scene (a grid)"
    )
    plan.set_defaults(run=_cmd_plan)

    plan_set = sub.add_parser(
        "plan-set",
        parents=loads,
        help="plan grasps of every object of a set (a folder, glob or list), resumable",
        formatter_class=_Help,
    )
    plan_set.add_argument(
        "paths", nargs="+", metavar="PATH", help="folders, globs, list files (.txt) or objects"
    )
    plan_set.add_argument(
        "--per-object", type=int, default=20, help="best distinct grasps kept per object"
    )
    plan_set.add_argument(
        "--out", required=True, help="the output folder (a rerun resumes it, skipping objects done)"
    )
    plan_set.add_argument("-n", type=int, default=100, help="random approach poses per object")
    plan_set.add_argument("--seed", type=int, default=0, help="random seed (same seed, same plan)")
    plan_set.add_argument(
        "--time-budget", type=_seconds, default=None, help="stop each object after this long [s]"
    )
    plan_set.add_argument(
        "--workers", type=int, default=1, help="plan on a local Dask cluster of this many processes"
    )
    plan_set.add_argument(
        "--scheduler", default=None, help="plan on an existing Dask scheduler (tcp://host:port)"
    )
    plan_set.add_argument("--json", action="store_true", help="machine-readable summary")
    plan_set.set_defaults(run=_cmd_plan_set)

    view = sub.add_parser(
        "view",
        help="open the live meshcat viewer on a grasp (127.0.0.1)",
        parents=placed,
        formatter_class=_Help,
    )
    view.add_argument("--object", default=DEFAULT_OBJECT, help=objects)
    view.add_argument(
        "--seconds", type=_seconds, default=None, help="stop after this long [s] (default: Ctrl-C)"
    )
    view.set_defaults(run=_cmd_view)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = None
    try:
        args = parser.parse_args(argv)
        with warnings.catch_warnings():
            warnings.showwarning = _warning_line
            return args.run(args)
    except PingraspError as exc:
        message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"pingrasp: error: {message}", file=sys.stderr)
        if getattr(args, "json", False):
            print(json.dumps({"error": message, "type": type(exc).__name__, "exit_status": 2}))
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
