"""Object sets: finding the objects, planning them with one hand, resumable and loss-free, on Dask.

Second methods: each table row's epsilon recomputed from the object's grasp file by
``pingrasp.ferrari_canny``; the Dask run compared with the in-process run, row by row; a run
killed with SIGKILL and rerun, every record parsed; worker processes looked up by psutil.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import psutil
import pytest

import pingrasp as pg
from pingrasp.cli import main
from pingrasp.grasp_file import load_grasp_file

from .hostile.test_models import cube, stl
from .test_objects import urdf

BASE = [sys.executable, "-m", "pingrasp.cli"]
QUICK = {"hand": "panda_gripper", "n_samples": 8, "refine": 0, "grasps_per_object": 3}


TIMINGS = ("object_seconds", "close_seconds", "score_seconds")


def plain(rows: list[dict]) -> list[dict]:
    """The rows without their timings (the rest is reproducible from the seed)."""
    return [{k: v for k, v in r.items() if k not in TIMINGS} for r in rows]


def object_set(folder, count: int = 3):
    """``count`` cubes of different sizes as placeholder-inertia URDFs (as random_urdfs' are),
    each in its own folder with its mesh, and one broken URDF."""
    folder.mkdir()
    for k in range(count):
        sub = folder / f"{k:03d}"
        sub.mkdir()
        (sub / f"{k:03d}.stl").write_text(stl(cube(0.5)))
        size = 0.03 + 0.005 * k
        mesh = f'<geometry><mesh filename="{k:03d}.stl" scale="{size} {size} {size}"/></geometry>'
        urdf(sub, f"{k:03d}", [mesh])
    broken = folder / "zzz"
    broken.mkdir()
    (broken / "zzz.urdf").write_text("<robot name='zzz'><link name='a'>")  # cut short
    return folder


def test_find_objects(tmp_path):
    folder = object_set(tmp_path / "set")
    found = pg.find_objects(folder)
    assert [i for i, _ in found] == ["000", "001", "002", "zzz"]  # URDFs, not their meshes
    meshes = tmp_path / "meshes"
    meshes.mkdir()
    for name in ("b", "a"):
        (meshes / f"{name}.stl").write_text(stl(cube(0.02)))
    assert [i for i, _ in pg.find_objects(meshes)] == ["a", "b"]  # no URDF: the meshes
    listing = tmp_path / "list.txt"
    listing.write_text("# two objects\nset/001/001.urdf\n\nsphere\n")
    assert [i for i, _ in pg.find_objects(listing)] == ["001", "sphere"]
    assert len(pg.find_objects(str(folder / "*" / "*.urdf"))) == 4
    (meshes / "sub").mkdir()
    (meshes / "sub" / "a.stl").write_text(stl(cube(0.02)))
    ids = [i for i, _ in pg.find_objects([meshes / "a.stl", meshes / "sub" / "a.stl"])]
    assert ids == ["a", "sub__a"]  # stems repeat: paths relative to the common folder
    with pytest.raises(pg.InvalidInputError, match="more than once"):
        pg.find_objects([meshes / "a.stl", meshes / "a.stl"])
    with pytest.raises(pg.InvalidInputError, match="not a shipped object"):
        pg.find_objects(tmp_path / "nowhere")
    with pytest.raises(pg.InvalidInputError, match="no objects"):
        pg.find_objects(str(tmp_path / "*.urdf"))
    with pytest.raises(pg.InvalidTypeError):
        pg.find_objects(42)


def test_plan_dataset_records_every_object_and_resumes(tmp_path):
    folder = object_set(tmp_path / "set")
    out = tmp_path / "out"
    seen = []
    run = pg.plan_dataset(
        folder, out=out, inertia="geometry", progress=lambda d, t: seen.append((d, t)), **QUICK
    )
    assert run.planned == ("000", "001", "002", "zzz") and run.already_done == ()
    assert set(run.failed) == {"zzz"} and "ModelError" in run.failed["zzz"]  # and the run went on
    assert seen[0] == (0, 4) and seen[-1] == (4, 4)
    rows = pg.read_table(run.table)
    assert len(rows) == run.rows
    assert {r["object"] for r in rows} == {"000", "001", "002", "zzz"}
    fc = [r for r in rows if r["status"] == "done" and r["rank"] != -1]
    assert fc, "the gripper grasps a cube in force closure"
    for row in fc:  # each row's epsilon, recomputed from the object's grasp file
        grasps = load_grasp_file(out / "grasps" / f"{row['object']}.json")
        k = int(row["rank"])
        contacts = [
            pg.Contact.from_point_normal(p, n, "point_friction", 0.5)
            for p, n in zip(grasps.points[k], grasps.normals[k], strict=True)
        ]
        epsilon = pg.ferrari_canny(contacts, object_radius=grasps.object_radius).epsilon
        assert float(row["epsilon"]) == pytest.approx(epsilon, rel=1e-6, abs=1e-9)
    record = json.loads((out / "objects" / "zzz.json").read_text())
    assert record["status"] == "failed" and record["error"].startswith("ModelError")
    # A rerun skips everything done (failed ones too) and rebuilds the same table.
    again = pg.plan_dataset(folder, out=out, inertia="geometry", **QUICK)
    assert again.planned == () and set(again.already_done) == {"000", "001", "002", "zzz"}
    assert pg.read_table(again.table) == rows
    # Deleting a record plans that object again.
    (out / "objects" / "001.json").unlink()
    third = pg.plan_dataset(folder, out=out, inertia="geometry", **QUICK)
    assert third.planned == ("001",)
    assert plain(pg.read_table(third.table)) == plain(rows)
    with pytest.raises(pg.InvalidInputError, match=r"other settings.*n_samples"):
        pg.plan_dataset(folder, out=out, inertia="geometry", **{**QUICK, "n_samples": 9})
    with pytest.raises(pg.InvalidTypeError, match="submit"):
        pg.plan_dataset(folder, out=tmp_path / "x", executor=object(), **QUICK)
    # Bad settings are refused before any object is planned, not recorded as every object failing.
    bad_settings = [{"time_budget": -1.0}, {"scale": 0.0}, {"mass": 1.0, "density": 2.0}]
    bad_settings += [{"convex": "yes"}, {"inertia": "guess"}, {"hand": "octopus"}]
    for bad in bad_settings:
        with pytest.raises(pg.PingraspError):
            pg.plan_dataset(folder, out=tmp_path / "bad", **{**QUICK, **bad})
        assert not (tmp_path / "bad").exists()


def test_the_table_falls_back_to_csv_without_pyarrow(tmp_path, monkeypatch):
    import builtins

    real = builtins.__import__

    def no_pyarrow(name, *args, **kwargs):
        if name.startswith("pyarrow"):
            raise ImportError(name)
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pyarrow)
    run = pg.plan_dataset("box", out=tmp_path / "out", **QUICK)
    assert run.table.name == "grasps.csv"
    rows = pg.read_table(run.table)
    assert rows[0]["object"] == "box"
    assert isinstance(rows[0]["rank"], int) and isinstance(rows[0]["is_force_closure"], bool)


def test_pyarrow_writes_parquet(tmp_path):
    pytest.importorskip("pyarrow")
    run = pg.plan_dataset(["box", "cylinder"], out=tmp_path / "out", **QUICK)
    assert run.table.name == "grasps.parquet"
    rows = pg.read_table(run.table)
    assert {r["object"] for r in rows} == {"box", "cylinder"}
    assert all(isinstance(r["epsilon"], float) for r in rows if r["rank"] >= 0)


def test_dask_plans_the_same_grasps_as_one_process(tmp_path):
    distributed = pytest.importorskip("distributed")
    folder = object_set(tmp_path / "set", count=2)
    local = pg.plan_dataset(folder, out=tmp_path / "one", inertia="geometry", **QUICK)
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address="127.0.0.1:0"
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        dask = pg.plan_dataset(
            folder, out=tmp_path / "two", inertia="geometry", executor=client, **QUICK
        )
    assert sorted(dask.planned) == sorted(local.planned)
    assert plain(pg.read_table(dask.table)) == plain(pg.read_table(local.table))


def records_now(out) -> int:
    return len(list((out / "objects").glob("*.json"))) if (out / "objects").exists() else 0


@pytest.mark.subprocess
def test_a_killed_run_loses_only_the_objects_in_progress(tmp_path):
    folder = object_set(tmp_path / "set", count=4)
    out = tmp_path / "out"
    command = [*BASE, "plan-set", str(folder), "--hand", "panda_gripper", "-n", "8"]
    command += ["--per-object", "3", "--out", str(out), "--inertia", "geometry"]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while records_now(out) < 2 and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.02)
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=30)
    kept = records_now(out)
    assert kept >= 2
    for path in (out / "objects").glob("*.json"):  # every record complete
        assert json.loads(path.read_text())["status"] in ("done", "failed")
    done = subprocess.run([*command, "--json"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["already_done"] >= kept and summary["objects"] == 5
    assert summary["planned"] == 5 - summary["already_done"]
    rows = pg.read_table(summary["table"])
    assert sorted({r["object"] for r in rows}) == [f"{k:03d}" for k in range(4)] + ["zzz"]
    assert not list((out / "objects").glob(".*"))  # no staged file left behind


@pytest.mark.subprocess
def test_plan_set_workers_run_on_loopback_and_die_with_the_command(tmp_path):
    pytest.importorskip("distributed")
    folder = object_set(tmp_path / "set", count=6)
    out = tmp_path / "out"
    command = [*BASE, "plan-set", str(folder), "--hand", "panda_gripper", "-n", "60"]
    command += ["--out", str(out), "--inertia", "geometry", "--workers", "2"]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    parent = psutil.Process(process.pid)
    deadline = time.monotonic() + 120
    workers: list[psutil.Process] = []
    while len(workers) < 2 and time.monotonic() < deadline:
        workers = [p for p in parent.children(recursive=True) if "python" in p.name().lower()]
        time.sleep(0.1)
    assert len(workers) >= 2
    for proc in [parent, *workers]:
        try:
            sockets = proc.net_connections(kind="inet")
        except psutil.NoSuchProcess:
            continue
        listening = [c for c in sockets if c.status == psutil.CONN_LISTEN]
        assert all(c.laddr.ip in ("127.0.0.1", "::1") for c in listening), listening
    os.kill(process.pid, signal.SIGKILL)
    process.wait(timeout=30)
    _, alive = psutil.wait_procs(workers, timeout=20)
    assert not [p for p in alive if p.status() != psutil.STATUS_ZOMBIE], alive


def test_object_flags_on_every_subcommand(tmp_path, capsys):
    folder = object_set(tmp_path / "set", count=1)
    path = str(folder / "000" / "000.urdf")
    assert main(["analyze", "--object", path, "--hand", "panda_gripper"]) == 2
    assert "--inertia geometry" in capsys.readouterr().err
    command = ["analyze", "--object", path, "--hand", "panda_gripper", "--inertia", "geometry"]
    assert main([*command, "--mass", "0.3", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["contacts"]
    assert main(["plan", "--object", path, "--inertia", "guess"]) == 2
    assert "invalid choice: 'guess'" in capsys.readouterr().err
    for command in ("demo", "analyze", "plan", "view", "plan-set"):
        try:
            main([command, "--help"])
        except SystemExit as done:
            assert done.code == 0
        text = capsys.readouterr().out
        for flag in ("--scale", "--convex", "--inertia", "--mass", "--density"):
            assert flag in text, (command, flag)
    mm = tmp_path / "cube_mm.stl"
    mm.write_text(stl(cube(20.0)))  # a 4 cm cube written in millimetres
    out = tmp_path / "plan.json"
    command = ["plan", "--object", str(mm), "--scale", "0.001", "--hand", "panda_gripper"]
    status = main([*command, "-n", "8", "--out", str(out), "--json"])
    assert status == 0
    assert json.loads(capsys.readouterr().out)["distinct_force_closure"] >= 1
    plan = pg.plan_grasps(str(mm), hand="panda_gripper", scale=0.001, n_samples=8, refine=0)
    assert plan.scene.object_radius == pytest.approx(np.sqrt(3) * 0.02, rel=1e-6)
    scene = pg.load_scene("box", free_object=True)
    with pytest.raises(pg.InvalidInputError, match="already loaded"):
        pg.plan_grasps(scene, scale=0.001)
