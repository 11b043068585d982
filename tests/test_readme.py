"""The README's code runs as written, so the docs cannot drift from the code."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import pingrasp as pg

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_readme_tour_runs_and_balances():
    blocks = python_blocks()
    assert blocks, "the README has no python example"
    namespace: dict = {}
    exec(compile(blocks[0], str(README), "exec"), namespace)
    # The tour's claim: equal normal forces at 120 degrees cancel.
    np.testing.assert_allclose(namespace["F_o"], np.zeros(6), atol=1e-15)
    assert namespace["G"].shape == (6, 9)
    assert namespace["closure"].is_force_closure and namespace["eps"] > 0
    assert namespace["hold"].feasible


def test_readme_scene_example_runs():
    namespace: dict = {}
    exec(compile(python_blocks()[1], str(README), "exec"), namespace)
    grasp = namespace["grasp"]
    assert set(grasp.finger_status.values()) == {"touched"}  # as the comment in the README says
    assert len(grasp.contacts) > 4  # whole hand: phalanges and fingertips
    assert namespace["J_h"].shape == (3 * len(grasp.contacts), namespace["scene"].model.nv)
    report = namespace["report"]
    assert report.closure.status == pg.force_closure(grasp.contacts).status
    assert report.to_dict()["epsilon"] == report.epsilon.epsilon


def test_readme_quick_start_has_two_commands():
    quick = README.read_text().split("## Quick start", 1)[1].split("##", 1)[0]
    commands = re.findall(r"```bash\n(.*?)```", quick, flags=re.S)[0].strip().splitlines()
    assert len(commands) == 2
    assert "pytest" in commands[1]
    # CI runs the README's test command verbatim.
    ci = (Path(__file__).resolve().parents[1] / ".ci" / "run").read_text().splitlines()
    assert commands[1] in ci


def test_readme_grasp_file_is_valid(tmp_path, capsys):
    from pingrasp.cli import main

    block = re.findall(r"```json\n(.*?)```", README.read_text(), flags=re.S)[0]
    path = tmp_path / "grasps.json"
    path.write_text(block)
    assert main(["score", str(path), "--json"]) == 0
    scores = json.loads(capsys.readouterr().out)
    assert len(scores) == 1 and scores[0]["force_closure"] is True


def test_readme_planning_example_runs():
    namespace: dict = {}
    exec(compile(python_blocks()[2], str(README), "exec"), namespace)
    assert namespace["best"].is_force_closure and len(namespace["plan"].grasps) >= 10
    assert namespace["points"].shape[1:] == (2, 3)


@pytest.mark.subprocess
def test_readme_demo_output_is_the_real_output():
    import subprocess
    import sys

    block = README.read_text().split("```text\n", 1)[1].split("```", 1)[0]
    result = subprocess.run(
        [sys.executable, "-m", "pingrasp.cli", "demo", "--no-html", "--quiet"],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )

    def masked(text: str) -> list[str]:  # rounding-level numbers (1e-13) vary across machines
        return [
            re.sub(r"\d\.\de-\d\d", "<tiny>", line).rstrip() for line in text.strip().splitlines()
        ]

    assert masked(result.stdout) == masked(block)


def test_readme_simulation_example_prints_what_it_says(capsys):
    block = next(b for b in python_blocks() if "simulate_hold" in b)
    exec(compile(block, str(README), "exec"), {})
    printed = capsys.readouterr().out.strip()
    claimed = re.search(r"^# (True .*? deg)", block, flags=re.M).group(1)
    assert printed == claimed


def test_readme_grasp_batch_example_prints_what_it_says(capsys):
    block = next(b for b in python_blocks() if "GraspBatch" in b)
    namespace: dict = {}
    exec(compile(block, str(README), "exec"), namespace)
    printed = capsys.readouterr().out.strip()
    claimed = re.search(r"# (\[.*\])$", block, flags=re.M).group(1)
    assert printed == claimed
    three = namespace["three"]  # the batch answers for each grasp as the one-grasp functions
    eps = pg.ferrari_canny(three, torque_scale=float(namespace["scores"].torque_scale[1]))
    assert namespace["scores"].epsilon[1] == pytest.approx(eps.epsilon, rel=1e-12)


def test_readme_field_format_example_runs(tmp_path, monkeypatch):
    block = next(b for b in python_blocks() if 'format="dexgraspbench"' in b)
    monkeypatch.chdir(tmp_path)
    scene = pg.load_scene("box", free_object=True)
    namespace = {"pg": pg, "scene": scene}
    exec(compile(block, str(README), "exec"), namespace)
    assert len(namespace["grasps"]) == len(namespace["plan"].grasps) > 0


def test_readme_object_set_example_runs(tmp_path, monkeypatch):
    from tests.hostile.test_models import cube, stl

    block = next(b for b in python_blocks() if "plan_dataset" in b)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "objects").mkdir()
    (tmp_path / "objects" / "cube.stl").write_text(stl(cube(0.025)))
    namespace: dict = {}
    exec(compile(block, str(README), "exec"), namespace)
    rows = namespace["rows"]
    assert {r["object"] for r in rows} == {"cube"} and (tmp_path / "plans" / "run.json").exists()


def test_the_readme_pictures_were_drawn_by_the_code_as_it_is():
    # scripts/screenshots.py draws them and records the hash of every file that draws them; a
    # change to one of those files without drawing the pictures again fails here.
    from .scripts import load

    screenshots = load("scripts/screenshots.py")
    kept = json.loads((ROOT / "docs" / "screenshots.json").read_text())
    now = screenshots.record()
    stale = [name for name, digest in now["sources"].items() if kept["sources"].get(name) != digest]
    assert not stale, f"{stale} changed since the README's pictures: run scripts/screenshots.py"
    assert now["pictures"] == kept["pictures"], "a picture was replaced by hand"
    for name in screenshots.PICTURES:
        assert f"(docs/{name})" in README.read_text()
