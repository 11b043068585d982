"""No file of the user's is overwritten or lost (pingrasp._files): outputs that name inputs or each
other, devices and folders, failed writes, suffixes, printed ids. Every case hashes the files it
touches before and after."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pingrasp import _files
from pingrasp.scene.scene import models_dir

from .cli import assert_error_line, digest, run
from .strategies import OFF_RING


@pytest.fixture
def grasps(tmp_path) -> Path:
    path = tmp_path / "in.json"
    path.write_text(json.dumps({"mu": 0.5, "grasps": [{"id": "ring", "contacts": OFF_RING}]}))
    return path


def test_score_never_writes_over_its_input(capsys, grasps):
    before = digest(grasps)
    for flag in ("--csv", "--plot"):
        status, _, err = run(capsys, "score", grasps, flag, grasps)
        assert_error_line(status, err, "is the input FILE")
        assert digest(grasps) == before


def test_score_through_a_link_to_its_input_is_refused(capsys, grasps, tmp_path):
    link = tmp_path / "link.csv"
    link.symlink_to(grasps)
    before = digest(grasps)
    status, _, err = run(capsys, "score", grasps, "--csv", link)
    assert_error_line(status, err, "is the input FILE")
    assert digest(grasps) == before


def test_analyze_never_writes_over_its_object(capsys, tmp_path):
    urdf = tmp_path / "box.urdf"
    shutil.copy(models_dir() / "objects" / "box.urdf", urdf)
    before = digest(urdf)
    status, _, err = run(capsys, "analyze", "--object", urdf, "--html", urdf)
    assert_error_line(status, err, "is the input --object")
    assert digest(urdf) == before


def test_plan_outputs_must_differ_and_are_checked_before_any_work(capsys, tmp_path):
    out = tmp_path / "X.json"
    out.write_text("the user's plan\n")
    before = digest(out)
    status, _, err = run(
        capsys, "plan", "--object", "sphere", "-n", "1", "--out", out, "--html", out
    )
    assert_error_line(status, err, "name the same file")
    # A device: refused before planning, so X is not replaced first (it used to be, then exit 2).
    status, _, err = run(
        capsys, "plan", "--object", "sphere", "-n", "1", "--out", out, "--html", "/dev/full"
    )
    assert_error_line(status, err, "not a regular file")
    assert digest(out) == before
    assert "[1/" not in err  # nothing ran


@pytest.mark.parametrize("target", ["/dev/full", "/dev/null", "folder"])
def test_plots_go_to_files_only(capsys, grasps, tmp_path, target):
    if target == "folder":
        target = tmp_path / "folder"
        target.mkdir()
    status, _, err = run(capsys, "score", grasps, "--plot", target)
    assert_error_line(status, err, "--plot")
    assert not Path(f"{target}.png").exists()


def test_a_plot_name_without_suffix_gets_png_and_a_foreign_suffix_is_refused(capsys, grasps):
    folder = grasps.parent
    status, _, _ = run(capsys, "score", grasps, "--plot", folder / "scores")
    assert status == 0 and (folder / "scores.png").read_bytes().startswith(b"\x89PNG")
    status, _, err = run(capsys, "score", grasps, "--plot", folder / "scores.txt")
    assert_error_line(status, err, "cannot draw a .txt file")
    assert not (folder / "scores.txt").exists()


def test_a_failed_write_changes_no_file(capsys, grasps, monkeypatch):
    folder = grasps.parent
    csv, plot = folder / "old.csv", folder / "old.png"
    csv.write_text("old csv\n")
    plot.write_bytes(b"old png")
    hashes = {p: digest(p) for p in (csv, plot)}
    calls = []
    real = os.fsync

    def failing(fd):
        calls.append(fd)
        if len(calls) == 2:  # the second file fails: the first was staged, not yet renamed
            raise OSError(28, "No space left on device")
        real(fd)

    monkeypatch.setattr(_files.os, "fsync", failing)
    status, _, err = run(capsys, "score", grasps, "--csv", csv, "--plot", plot)
    assert_error_line(status, err, "no file was changed")
    assert {p: digest(p) for p in (csv, plot)} == hashes
    assert sorted(p.name for p in folder.iterdir()) == ["in.json", "old.csv", "old.png"]


def test_outputs_keep_the_mode_of_the_file_they_replace(capsys, grasps):
    csv = grasps.parent / "scores.csv"
    csv.write_text("old\n")
    csv.chmod(0o640)
    status, _, _ = run(capsys, "score", grasps, "--csv", csv)
    assert (
        status == 0 and csv.read_text().startswith("id,") and (csv.stat().st_mode & 0o777) == 0o640
    )


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.sampled_from(["same", "dot", "absolute", "link", "dotdot"]))
def test_any_spelling_of_the_input_as_an_output_is_refused(tmp_path, spelling):
    source = tmp_path / "sub" / "input.json"
    source.parent.mkdir(exist_ok=True)
    source.write_text("{}")
    link = tmp_path / "alias.json"
    if not link.exists():
        link.symlink_to(source)
    spelled = {
        "same": source,
        "dot": Path(os.path.relpath(source.parent, Path.cwd())) / "." / "input.json",
        "absolute": source.resolve(),
        "link": link,
        "dotdot": source.parent / ".." / "sub" / "input.json",
    }[spelling]
    with pytest.raises(_files.CommandError, match="never writes over its input"):
        _files.check_outputs({"--out": spelled}, {"FILE": source})
    assert source.read_text() == "{}"


@pytest.mark.parametrize("name", ["\x1b[31mred\x1b[0m", "\ud800", "tab\there"])
def test_ids_are_printed_escaped(capsys, tmp_path, name):
    path = tmp_path / "in.json"
    path.write_text(json.dumps({"mu": 0.5, "grasps": [{"id": name, "contacts": OFF_RING}]}))
    csv = tmp_path / "scores.csv"
    status, out, _ = run(capsys, "score", path, "--csv", csv)
    assert status == 0
    assert "\x1b" not in out and "\t" not in out.split("\n", 1)[1]
    assert _files.printable(name) in out
    assert csv.read_bytes().decode("utf-8")  # valid UTF-8 even for a lone surrogate


def test_workers_are_bounded(capsys, grasps):
    status, _, err = run(capsys, "score", grasps, "--workers", "100000")
    assert_error_line(status, err, "--workers must be from 1 to")


def test_plan_says_where_its_default_file_went(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, out, _ = run(capsys, "plan", "--object", "sphere", "-n", "3")
    assert status == 0
    if (tmp_path / "plan.json").exists():
        assert f"grasp file written: {tmp_path / 'plan.json'} (the default --out" in out
    else:
        assert "no file was written" in out
