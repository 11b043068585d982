"""Planning grasps over an object set: many objects, one hand, on Dask, resumable and loss-free.

:func:`plan_dataset` plans every object of a set (a folder, a glob, a list file or a sequence of
paths) with :func:`~pingrasp.plan_grasps`, the object being the unit of work: the scene is built
where the work runs (in a Dask worker, or in this process), and what comes back is written here.

Layout of ``out``::

    run.json               the settings of the run (a rerun with other settings is refused)
    objects/<id>.json      one record per object: done or failed (with its error), its grasps
    grasps/<id>.json       the object's grasp file (``pingrasp score`` reads it), when it has grasps
    grasps.parquet         one row per grasp of every object (CSV when pyarrow is missing)

**Loss-free and resumable.** Every file is written to a temporary name beside it and renamed
(:func:`pingrasp._files.write_all`); an object's record is renamed last, so an object is done
exactly when its record exists. A rerun skips the objects done (failed ones too: delete a record
to retry it) and rebuilds the table from all the records, so a run killed at any moment loses at
most the objects in progress.

**Dask.** ``executor`` is a ``distributed.Client`` (a ``LocalCluster``'s, or one connected to any
Dask scheduler: Kubernetes, SLURM or PBS through ``dask-jobqueue``), or any
``concurrent.futures`` executor; None plans in this process. ``pingrasp plan-set --workers K``
starts a ``LocalCluster`` on 127.0.0.1 whose worker processes end with this one.
"""

from __future__ import annotations

import glob
import json
import os
import time
import warnings
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ._files import write_all
from ._processes import Executor, check_executor
from ._validation import (
    check_bool,
    check_choice,
    check_friction,
    check_int,
    check_positive,
    check_seed,
)
from .errors import InvalidInputError, InvalidTypeError
from .scene.scene import INERTIA_SOURCES, SHIPPED_OBJECTS

__all__ = ["TABLE_COLUMNS", "DatasetRun", "find_objects", "plan_dataset", "read_table"]

#: Object files found in a folder: URDFs first; a folder without any gives its meshes.
_URDF, _MESHES = (".urdf",), (".stl", ".obj", ".ply", ".dae")

#: The table's columns, one row per grasp (an object without grasps has one row, rank -1).
TABLE_COLUMNS = (
    "object",
    "hand",
    "status",
    "rank",
    "is_force_closure",
    "epsilon",
    "margin",
    "contacts",
    "holding_force_norm",
    "holding_max_force",
    "penetration_mm",
    "object_seconds",
    "close_seconds",
    "score_seconds",
    "closed",
    "skipped",
    "error",
)

#: The settings recorded in ``run.json``; a rerun must ask for the same.
_SETTINGS = ("hand", "grasps_per_object", "n_samples", "refine", "seed", "mu", "time_budget")


@dataclass(frozen=True)
class DatasetRun:
    """What :func:`plan_dataset` did.

    Attributes:
        out: the output folder.
        table: the table written (``grasps.parquet``, or ``grasps.csv`` without pyarrow).
        planned: ids of the objects planned in this run.
        already_done: ids skipped because an earlier run recorded them.
        failed: id -> error of the objects that failed (this run's and earlier ones').
        rows: rows in the table (all objects of the set).
        seconds: wall time of this run [s].
    """

    out: Path
    table: Path
    planned: tuple[str, ...]
    already_done: tuple[str, ...]
    failed: dict[str, str] = field(default_factory=dict)
    rows: int = 0
    seconds: float = 0.0


def _is_pattern(text: str) -> bool:
    return any(ch in text for ch in "*?[")


def find_objects(objects: object) -> list[tuple[str, str]]:
    """The objects of a set as ``(id, path)``: a folder (its URDFs, searched recursively, else its
    meshes), a glob (``"objs/*/*.urdf"``), a list file (``.txt``: one path per line, relative to
    the file, ``#`` comments), a single object, or a sequence of any of these. Ids are the file
    stems, or the paths relative to the set's common folder when stems repeat.

    Raises:
        InvalidInputError: nothing found, a path that does not exist, ids that still clash.
    """
    paths: list[str] = []
    items = [objects] if isinstance(objects, str | os.PathLike) else objects
    if not isinstance(items, Iterable) or isinstance(items, bytes):
        raise InvalidTypeError(
            "objects", "a folder, a glob, a list file or a list of paths", objects
        )
    for item in items:
        if not isinstance(item, str | os.PathLike):
            raise InvalidTypeError("objects", "paths (str or os.PathLike)", item)
        paths += _expand(os.fspath(item))
    if not paths:
        raise InvalidInputError(f"no objects found in {objects!r}")
    stems = [Path(p).stem for p in paths]
    if len(set(stems)) == len(stems):
        ids = stems
    else:
        files = [Path(p) for p in paths if p not in SHIPPED_OBJECTS]
        root = Path(os.path.commonpath([f.resolve().parent for f in files])) if files else Path()
        ids = [
            p if p in SHIPPED_OBJECTS else str(Path(p).resolve().relative_to(root).with_suffix(""))
            for p in paths
        ]
        ids = [i.replace(os.sep, "__") for i in ids]
    if len(set(ids)) != len(ids):
        clash = sorted({i for i in ids if ids.count(i) > 1})
        raise InvalidInputError(f"objects {clash[:3]} appear more than once in the set")
    return list(zip(ids, paths, strict=True))


def _expand(text: str) -> list[str]:
    path = Path(text)
    if text in SHIPPED_OBJECTS:
        return [text]
    if path.is_dir():
        files = sorted(str(p) for p in path.rglob("*"))  # one walk of the folder
        urdfs = [f for f in files if Path(f).suffix.lower() in _URDF]
        return urdfs or [f for f in files if Path(f).suffix.lower() in _MESHES]
    if path.is_file() and path.suffix.lower() in (".txt", ".lst"):
        lines = path.read_text(encoding="utf-8").splitlines()
        entries = [line.strip() for line in lines]
        return [
            e if e in SHIPPED_OBJECTS else str(path.parent / e)
            for e in entries
            if e and not e.startswith("#")
        ]
    if path.is_file():
        return [text]
    if _is_pattern(text):
        return sorted(glob.glob(text, recursive=True))
    raise InvalidInputError(
        f"{text!r} is not a shipped object ({', '.join(SHIPPED_OBJECTS)}), a file, a folder or a "
        "glob"
    )


def _plan_one(task: dict[str, Any]) -> dict[str, Any]:
    """Plan one object (run where the work runs: the scene is built here). Never raises for the
    object's sake: a failure is the record's ``error``."""
    from .grasp_file import grasp_document
    from .planning.planner import plan_grasps
    from .scene.scene import load_scene

    start = time.perf_counter()
    record: dict[str, Any] = {"object": task["id"], "path": task["path"], "hand": task["hand"]}
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            scene = load_scene(task["path"], hand=task["hand"], free_object=True, **task["loading"])
            plan = plan_grasps(
                scene,
                n_samples=task["n_samples"],
                refine=task["refine"],
                seed=task["seed"],
                mu=task["mu"],
                time_budget=task["time_budget"],
            )
        top = plan.grasps[: task["grasps_per_object"]]
        rows = []
        for rank, g in enumerate(top):
            holding = g.holding if g.holding is not None and g.holding.feasible else None
            rows.append(
                {
                    "rank": rank,
                    "is_force_closure": bool(g.is_force_closure),
                    "epsilon": float(g.epsilon),
                    "margin": float(g.margin),
                    "contacts": len(g.contacts),
                    "holding_force_norm": None if holding is None else float(holding.norm),
                    "holding_max_force": None
                    if holding is None
                    else _largest_force(holding.forces, len(g.contacts)),
                    "penetration_mm": float(g.penetration) * 1e3,
                    "palm_pose": pin.SE3ToXYZQUAT(g.palm_pose).tolist(),
                    "q": g.q.tolist(),
                }
            )
        document = None
        if top:
            document = grasp_document(
                [np.array([c.point for c in g.contacts]) for g in top],
                [np.array([c.normal for c in g.contacts]) for g in top],
                mu=task["mu"],
                object_radius=scene.object_radius,
                ids=[f"{task['id']}-{k}" for k in range(len(top))],
            )
        record.update(
            status="done",
            closed=plan.closed,
            skipped=plan.skipped,
            reason=plan.reason,
            timings=plan.timings,
            warnings=sorted({str(w.message).splitlines()[0] for w in caught}),
            grasps=rows,
            document=document,
        )
    except Exception as exc:  # one object never sinks the set: its error is its record
        message = str(exc).splitlines()[0] if str(exc) else ""
        record.update(status="failed", error=f"{type(exc).__name__}: {message}", grasps=[])
        record["document"] = None
    record["seconds"] = time.perf_counter() - start
    return record


def _largest_force(forces: np.ndarray, contacts: int) -> float:
    """The largest contact force's magnitude [N] (each contact's first three coordinates: its
    force in the contact frame; a soft finger's fourth is its torsion)."""
    return float(np.linalg.norm(np.reshape(forces, (contacts, -1))[:, :3], axis=1).max())


def _safe_id(object_id: str) -> str:
    if not object_id or object_id.startswith(".") or "/" in object_id or "\0" in object_id:
        raise InvalidInputError(f"object id {object_id!r} cannot name a file")
    return object_id


def _read_json(path: Path) -> dict[str, Any]:
    """A JSON object from a file, {} when it is missing, unreadable or not an object."""
    try:
        value = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return value if isinstance(value, dict) else {}


def _read_record(path: Path) -> dict[str, Any] | None:
    """An object's record, or None when there is none to trust (the object is planned again)."""
    record = _read_json(path)
    return record if "status" in record else None


def _rows(record: dict[str, Any]) -> list[dict[str, Any]]:
    timings = record.get("timings") or {}
    base = {
        "object": record["object"],
        "hand": record["hand"],
        "status": record["status"],
        "object_seconds": record.get("seconds"),
        "close_seconds": timings.get("close"),
        "score_seconds": timings.get("score"),
        "closed": record.get("closed"),
        "skipped": record.get("skipped"),
        "error": record.get("error") or (record.get("reason") if not record["grasps"] else None),
    }
    empty = dict.fromkeys(TABLE_COLUMNS)
    if not record["grasps"]:
        return [{**empty, **base, "rank": -1, "is_force_closure": False}]
    return [
        {**empty, **base, **{k: g[k] for k in TABLE_COLUMNS if k in g}} for g in record["grasps"]
    ]


def _table_bytes(rows: list[dict[str, Any]]) -> tuple[str, bytes]:
    """(file name, content): Parquet through pyarrow, else CSV."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        import csv
        import io

        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=TABLE_COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
        return "grasps.csv", buffer.getvalue().encode("utf-8")
    import io

    columns = {name: [row[name] for row in rows] for name in TABLE_COLUMNS}
    sink = io.BytesIO()
    pq.write_table(pa.table(columns), sink)
    return "grasps.parquet", sink.getvalue()


def read_table(path: str | os.PathLike) -> list[dict[str, Any]]:
    """The rows of a :func:`plan_dataset` table (Parquet or CSV), as dicts.

    Raises:
        InvalidInputError: not a table pingrasp wrote.
    """
    path = Path(path)
    if path.suffix == ".parquet":
        try:
            import pyarrow.parquet as pq
        except ImportError as exc:
            raise InvalidInputError(
                'reading Parquet needs pyarrow: pip install "pingrasp[data]"'
            ) from exc
        return pq.read_table(path).to_pylist()
    import csv

    with open(path, encoding="utf-8", newline="") as stream:
        rows = list(csv.DictReader(stream))
    if rows and set(rows[0]) != set(TABLE_COLUMNS):
        raise InvalidInputError(f"{path} is not a plan_dataset table (columns {sorted(rows[0])})")
    return [{k: _typed(k, v) for k, v in row.items()} for row in rows]


#: The table's integer and boolean columns (the other numbers are floats, the rest text).
_INTEGERS = {"rank", "contacts", "closed", "skipped"}
_TEXT = {"object", "hand", "status", "error"}


def _typed(column: str, text: str) -> Any:
    """A CSV cell as Parquet holds it: '' is None, then bool, int, float or str by column."""
    if text == "":
        return None
    if column == "is_force_closure":
        return text == "True"
    if column in _INTEGERS:
        return int(text)
    return text if column in _TEXT else float(text)


def _settings(task: dict[str, Any]) -> dict[str, Any]:
    return {**{k: task[k] for k in _SETTINGS}, **task["loading"]}


def _check_run(out: Path, settings: dict[str, Any]) -> None:
    run = out / "run.json"
    if run.exists():
        earlier = _read_json(run)
        if earlier != settings:
            differ = sorted(k for k in settings if earlier.get(k) != settings[k])
            raise InvalidInputError(
                f"{out} holds a run with other settings ({', '.join(differ) or 'unreadable'}: "
                f"{ {k: earlier.get(k) for k in differ} }); give another out folder, or the same "
                "settings to resume it"
            )
    else:
        write_all([(run, json.dumps(settings, indent=1).encode("utf-8"))])


def _completed(executor: Any, futures: list[Any]) -> Iterable[Any]:
    """The futures as they complete: Dask's as_completed for a Dask client, else concurrent's."""
    if type(executor).__module__.startswith("distributed"):
        from distributed import as_completed

        return as_completed(futures)
    from concurrent.futures import as_completed as concurrent_completed

    return concurrent_completed(futures)


def plan_dataset(
    objects: object,
    *,
    hand: str = "three_finger",
    grasps_per_object: int = 20,
    out: str | os.PathLike,
    executor: Executor | None = None,
    n_samples: int = 100,
    refine: int | None = None,
    seed: int = 0,
    mu: float = 0.5,
    time_budget: float | None = None,
    scale: float = 1.0,
    convex: bool = False,
    inertia: str = "file",
    mass: float | None = None,
    density: float | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> DatasetRun:
    """Plan grasps of every object of a set with one hand, writing one grasp file per object and
    one table of all grasps (see the module docstring for the layout and the guarantees).

    Args:
        objects: a folder, a glob, a list file, an object, or a sequence of them
            (:func:`find_objects`).
        hand: a shipped hand's name or a hand URDF's path (as the workers see it).
        grasps_per_object: the best distinct grasps kept per object.
        out: the output folder (created; a rerun resumes it).
        executor: None (this process), a ``distributed.Client``, or a ``concurrent.futures``
            executor.
        n_samples, refine, seed, mu, time_budget: :func:`~pingrasp.plan_grasps`' per object (the
            time budget too) [-, -, -, -, s].
        scale, convex, inertia, mass, density: how each object is loaded
            (:func:`~pingrasp.load_scene`'s).
        progress: called as ``progress(done, total)`` after each object (done ones included).

    Returns:
        A :class:`DatasetRun`.

    Raises:
        InvalidInputError: no objects, bad settings, an out folder holding another run.
    """
    if not isinstance(hand, str | os.PathLike):
        raise InvalidTypeError("hand", "a shipped hand's name or a URDF path", hand)
    # Settings are checked here, once, not by every object failing with the same error.
    from .scene.hands import load_hand

    load_hand(hand if isinstance(hand, str) else Path(hand))
    check_choice(inertia, "inertia", INERTIA_SOURCES)
    scale = check_positive(scale, "scale")
    convex = check_bool(convex, "convex")
    mass = None if mass is None else check_positive(mass, "mass", "[kg]")
    density = None if density is None else check_positive(density, "density", "[kg/m^3]")
    if mass is not None and density is not None:
        raise InvalidInputError("give mass= or density= (mass is volume times density), not both")
    if time_budget is not None:
        time_budget = check_positive(time_budget, "time_budget", "[s]")
    task_base: dict[str, Any] = {
        "hand": os.fspath(hand),
        "grasps_per_object": check_int(grasps_per_object, "grasps_per_object", 1, 10_000),
        "n_samples": check_int(n_samples, "n_samples", 1, 10_000_000),
        "refine": None if refine is None else check_int(refine, "refine", 0, 10_000_000),
        "seed": check_seed(seed),
        "mu": check_friction(mu, "mu"),
        "time_budget": time_budget,
        "loading": {
            "scale": scale,
            "convex": convex,
            "inertia": inertia,
            "mass": mass,
            "density": density,
        },
    }
    if executor is not None:  # submit(), and no forking pool: before the out folder is made
        check_executor(executor)
    found = find_objects(objects)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InvalidInputError(f"out {out} exists and is not a folder")
    for folder in ("objects", "grasps"):
        (out / folder).mkdir(parents=True, exist_ok=True)
        for stale in (out / folder).glob(".*.json.*"):  # staged by a run killed mid-write
            stale.unlink(missing_ok=True)
    _check_run(out, _settings(task_base))
    start = time.monotonic()
    records: dict[str, dict[str, Any]] = {}
    todo = []
    for object_id, path in found:
        record = _read_record(out / "objects" / f"{_safe_id(object_id)}.json")
        if record is not None:
            records[object_id] = record
        else:
            todo.append({**task_base, "id": object_id, "path": path})
    already = tuple(records)
    total, done = len(found), len(records)
    if progress is not None:
        progress(done, total)
    planned: list[str] = []

    def keep(record: dict[str, Any]) -> None:
        nonlocal done
        object_id = record["object"]
        document = record.pop("document", None)
        files = []
        if document is not None:
            grasp_file = out / "grasps" / f"{object_id}.json"
            files.append((grasp_file, json.dumps(document, indent=1).encode("utf-8")))
        files.append(
            (out / "objects" / f"{object_id}.json", json.dumps(record, indent=1).encode("utf-8"))
        )
        write_all(files)  # the record last: an object is done when its record exists
        records[object_id] = record
        planned.append(object_id)
        done += 1
        if progress is not None:
            progress(done, total)

    if executor is None:
        for task in todo:
            keep(_plan_one(task))
    else:
        futures = [executor.submit(_plan_one, task) for task in todo]
        for future in _completed(executor, futures):
            keep(future.result())
    rows = [row for object_id, _ in found for row in _rows(records[object_id])]
    name, content = _table_bytes(rows)
    write_all([(out / name, content)])
    failed = {i: str(r.get("error")) for i, r in records.items() if r["status"] == "failed"}
    return DatasetRun(
        out=out,
        table=out / name,
        planned=tuple(planned),
        already_done=already,
        failed=failed,
        rows=len(rows),
        seconds=time.monotonic() - start,
    )
