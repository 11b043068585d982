"""The ``pingrasp`` command, run as a user runs it: in a subprocess, from a temporary folder."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import time
from argparse import SUPPRESS

import psutil
import pytest

from pingrasp.cli import main

COMMAND = shutil.which("pingrasp")
BASE = [COMMAND] if COMMAND else [sys.executable, "-m", "pingrasp.cli"]


def read_line(process: subprocess.Popen, timeout: float = 60.0) -> str:
    """``process.stdout.readline()`` that fails the test instead of hanging when nothing comes."""
    import select

    ready, _, _ = select.select([process.stdout], [], [], timeout)
    if not ready:
        process.kill()
        pytest.fail(f"the process printed nothing within {timeout} s")
    return process.stdout.readline()


def pingrasp(*args: str, cwd, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*BASE, *args], capture_output=True, text=True, timeout=timeout, cwd=cwd, check=False
    )


@pytest.mark.subprocess
def test_help_on_every_subcommand(tmp_path, capsys):
    result = pingrasp("--help", cwd=tmp_path)  # the installed console script, in a real process
    assert result.returncode == 0
    for sub in ("demo", "analyze", "score", "view"):
        assert sub in result.stdout
        with pytest.raises(SystemExit) as done:
            main([sub, "--help"])
        assert done.value.code == 0 and "usage: pingrasp " + sub in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["score", "--help"])
    assert '"grasps"' in capsys.readouterr().out  # the file format


@pytest.mark.subprocess
def test_demo_reports_and_writes_html_from_any_folder(tmp_path):
    result = pingrasp("demo", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert "force closure: yes" in out and "grasp map G: 6 x 9, rank 6" in out
    assert "holding forces against gravity" in out and "dynamics check" in out
    # The headline is epsilon (with its norm and torque scale); the margin follows as a depth.
    assert out.index("epsilon (L1, exact cones, torque scale") < out.index("force closure: yes")
    assert "depth of closure" in out and "margin" not in out
    assert "[6/6]" in result.stderr  # progress lines go to stderr
    html = (tmp_path / "pingrasp_demo.html").read_text()
    assert "MeshCat" in html and len(html) > 100_000


def test_analyze_json(capsys):
    assert main(["analyze", "--object", "box", "--mu", "0.4", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["object"] == "box" and report["mu"] == 0.4
    assert report["force_closure"] is True and len(report["contacts"]) == 3
    assert report["static_check"]["max_acceleration"] < 1e-8


def test_score_file(tmp_path, capsys):
    ring = [
        {"point": [0.05, 0, 0], "normal": [-1, 0, 0]},
        {"point": [-0.025, 0.0433, 0], "normal": [0.5, -0.866025403784, 0]},
        {"point": [-0.025, -0.0433, 0], "normal": [0.5, 0.866025403784, 0]},
    ]
    document = {
        "mu": 0.5,
        "grasps": [{"contacts": ring}, {"contacts": ring[:2]}, {"contacts": ring}],
    }
    path = tmp_path / "grasps.json"
    path.write_text(json.dumps(document))
    assert main(["score", str(path), "--json"]) == 0
    scores = json.loads(capsys.readouterr().out)
    assert [s["force_closure"] for s in scores] == [True, False, True]
    assert scores[0]["epsilon"] > 0 and scores[1]["epsilon"] == 0.0
    single = tmp_path / "one.json"
    single.write_text(json.dumps({"contacts": ring, "model": "soft_finger", "torsion_mu": 0.001}))
    assert main(["score", str(single)]) == 0
    assert "yes" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("{", "malformed JSON"),
        ('{"mu": "high", "contacts": []}', 'mu: must be a number, got "high"'),
        ('{"contacts": [{"point": [0, 0, 0], "normal": [0, 0, 0]}]}', "is the zero vector"),
        (
            '{"contacts": [{"point": [0, 0], "normal": [0, 0, 1]}]}',
            "contacts[0].point: must be a list of 3 numbers",
        ),
        ('{"contacts": [{"point": [0, 0, 1], "normal": [0, 0, 2]}]}', "has norm 2, not 1"),
        (
            '{"mu": -1, "contacts": [{"point": [0, 0, 1], "normal": [0, 0, 1]}]}',
            "mu: must be >= 0 (Coulomb friction coefficient [-])",
        ),
        ('{"grasps": []}', "grasps: must have at least 1 item(s)"),
        ("[1, 2]", "JSON object at the top level"),
    ],
)
def test_bad_grasp_files_end_in_one_line(tmp_path, content, message, capsys):
    # In-process (cli.main, as the console script calls it); the exit status and the one-line
    # message through a real process are checked by test_bad_arguments_end_in_one_line below.
    path = tmp_path / "bad.json"
    path.write_text(content)
    assert main(["score", str(path)]) == 2
    stderr = capsys.readouterr().err
    assert message in stderr
    assert "Traceback" not in stderr
    assert stderr.strip().count("\n") == 0 and stderr.startswith("pingrasp: error:")


@pytest.mark.subprocess
def test_bad_arguments_end_in_one_line_and_status_2_from_the_console_script(tmp_path):
    result = pingrasp("score", "missing.json", cwd=tmp_path)
    assert result.returncode == 2 and "no such file" in result.stderr
    assert "Traceback" not in result.stderr
    assert [line for line in result.stderr.splitlines() if line.startswith("pingrasp: error:")]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("analyze", "--object", "teapot"), "unknown object 'teapot'"),
        (("demo", "--object", "nowhere.urdf"), "unknown object"),
        (("analyze", "--object", "box", "--contact-model", "glue"), "unknown contact model"),
        (("analyze", "--object", "box", "--mu", "-0.5"), "friction coefficient from 0 to 100"),
    ],
)
def test_bad_arguments_end_in_one_line(args, message, capsys):
    try:
        status = main(list(args))
    except SystemExit as done:  # argparse's own refusals
        status = done.code
    assert status == 2
    stderr = capsys.readouterr().err
    assert message in stderr and "Traceback" not in stderr
    assert [line for line in stderr.splitlines() if line.startswith("pingrasp: error:")]


def listening(process: psutil.Process) -> list:
    sockets = []
    for proc in [process, *process.children(recursive=True)]:
        try:
            sockets += [
                c for c in proc.net_connections(kind="inet") if c.status == psutil.CONN_LISTEN
            ]
        except psutil.NoSuchProcess:
            pass
    return sockets


@pytest.mark.subprocess
def test_view_serves_on_loopback_only_and_stops(tmp_path):
    process = subprocess.Popen(
        [*BASE, "view", "--object", "sphere", "--seconds", "60"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        cwd=tmp_path,
    )
    try:
        line = read_line(process)
        assert "meshcat viewer at http://127.0.0.1:" in line
        parent = psutil.Process(process.pid)
        servers = parent.children(recursive=True)
        assert servers, "the meshcat server runs as a child process"
        deadline = time.monotonic() + 10
        sockets = listening(parent)
        while len(sockets) < 2 and time.monotonic() < deadline:
            time.sleep(0.1)
            sockets = listening(parent)
        assert len(sockets) >= 2  # HTTP and ZeroMQ
        assert all(s.laddr.ip in ("127.0.0.1", "::1") for s in sockets), sockets
    finally:
        process.send_signal(2)  # Ctrl-C
        process.wait(timeout=20)
        process.stdout.close()
    assert process.returncode == 0
    for server in servers:
        assert not server.is_running() or server.status() == psutil.STATUS_ZOMBIE


def test_installed_console_script_exists():
    """pip install . puts the pingrasp command on the PATH (the tests above may fall back on -m)."""
    assert COMMAND is not None, "install the package: python3 -m pip install '.[test]'"


def test_analyze_options_in_process(tmp_path, capsys):
    """--torsion-mu reaches the contacts, forces come labelled per contact, --html writes the scene."""
    from pingrasp.cli import main

    def report(*args):
        assert main(["analyze", "--object", "box", "--json", *args]) == 0
        return json.loads(capsys.readouterr().out)

    point = report()
    soft = report("--contact-model", "soft_finger", "--torsion-mu", "0.005")
    # A soft finger's torsion adds wrenches: the grasp wrench space grows, and so does epsilon.
    assert soft["torsion_mu"] == 0.005 and soft["epsilon"] > point["epsilon"]
    labelled = soft["contact_forces"]
    assert [c["finger"] for c in labelled] == [c["finger"] for c in soft["contacts"]]
    assert sum(len(c["force"]) for c in labelled) == len(soft["forces"]) == 4 * len(labelled)
    html = tmp_path / "scene.html"
    assert main(["analyze", "--object", "box", "--html", str(html)]) == 0
    assert "MeshCat" in html.read_text()
    assert main(["demo", "--mu", "0.3", "--no-html", "--quiet"]) == 0
    assert "mu = 0.3" in capsys.readouterr().out


def test_score_and_the_api_give_the_same_numbers_under_one_rule(tmp_path, monkeypatch, capsys):
    # Grasps of different sizes: under the default rule each is measured at 1 / max |p| of its own
    # contacts, in ONE score_grasps call (no split by scale), and the CLI gives the API's numbers.
    import numpy as np

    import pingrasp as pg
    from pingrasp import cli
    from pingrasp.grasp_file import grasp_document

    rng = np.random.default_rng(5)
    points = rng.normal(size=(12, 4, 3))
    points *= rng.uniform(0.02, 0.2, size=(12, 1, 1)) / np.linalg.norm(
        points, axis=2, keepdims=True
    )
    normals = -points / np.linalg.norm(points, axis=2, keepdims=True)
    normals += 0.3 * rng.normal(size=normals.shape)
    normals /= np.linalg.norm(normals, axis=2, keepdims=True)
    document = grasp_document(list(points), list(normals), mu=0.6)
    path = tmp_path / "grasps.json"
    path.write_text(json.dumps(document))
    calls = []
    original = cli.score_grasps
    monkeypatch.setattr(cli, "score_grasps", lambda *a, **k: calls.append(1) or original(*a, **k))
    assert cli.main(["score", str(path), "--json"]) == 0
    assert len(calls) == 1
    api = pg.score_grasps(points, normals, mu=0.6)
    np.testing.assert_allclose(api.torque_scale, 1.0 / np.linalg.norm(points, axis=2).max(axis=1))
    assert len(set(np.round(api.torque_scale, 6))) == 12  # twelve different scales
    capsys.readouterr()
    assert cli.main(["score", str(path), "--json"]) == 0
    scores = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose([s["torque_scale"] for s in scores], api.torque_scale, rtol=1e-15)
    np.testing.assert_allclose([s["epsilon"] for s in scores], api.epsilon, rtol=1e-12)
    for b in range(12):  # ... and the one-grasp function agrees at the same (default) rule
        contacts = [
            pg.Contact.from_point_normal(p, n, "point_friction", 0.6)
            for p, n in zip(points[b], normals[b], strict=True)
        ]
        single = pg.ferrari_canny(contacts)
        assert single.torque_scale == pytest.approx(api.torque_scale[b], rel=1e-15)
        assert single.epsilon == pytest.approx(api.epsilon[b], rel=1e-9, abs=1e-12)
    # With the object's radius in the file, every grasp is measured at 1 / radius.
    document["object_radius"] = 0.25
    path.write_text(json.dumps(document))
    assert cli.main(["score", str(path), "--json"]) == 0
    scores = json.loads(capsys.readouterr().out)
    assert {s["torque_scale"] for s in scores} == {4.0}
    same = pg.score_grasps(points, normals, mu=0.6, object_radius=0.25)
    np.testing.assert_allclose([s["epsilon"] for s in scores], same.epsilon, rtol=1e-12)


def test_long_scores_show_progress_on_stderr_also_with_json(tmp_path, capsys):
    import numpy as np

    from pingrasp.grasp_file import grasp_document

    rng = np.random.default_rng(8)
    points = rng.normal(size=(1100, 3, 3))
    points *= 0.05 / np.linalg.norm(points, axis=2, keepdims=True)
    normals = -points / 0.05
    path = tmp_path / "many.json"
    path.write_text(json.dumps(grasp_document(list(points), list(normals), mu=0.5)))
    assert main(["score", str(path), "--json"]) == 0
    out, err = capsys.readouterr()
    assert len(json.loads(out)) == 1100  # stdout stays pure JSON
    assert "1100/1100 grasps" in err and "512/1100" in err


SUBCOMMANDS = ("demo", "analyze", "score", "plan", "plan-set", "view")


def _options(sub: str):
    from pingrasp.cli import build_parser

    parser = build_parser()
    action = next(a for a in parser._actions if a.dest == "command")
    return action.choices[sub]


@pytest.mark.parametrize("sub", SUBCOMMANDS)
def test_every_subcommand_says_its_defaults_takes_quiet_and_reads_as_plain_text(sub, capsys):
    with pytest.raises(SystemExit):
        main([sub, "--help"])
    text = capsys.readouterr().out
    for markup in ("``", ":data:", ":func:", ":class:", ":mod:", "::\n"):
        assert markup not in text, markup
    assert "--quiet" in text
    # Every option with a default names it in its help.
    collapsed = " ".join(text.split())
    for action in _options(sub)._actions:
        default = action.default
        if action.option_strings and not any(default is v for v in (None, False, SUPPRESS)):
            assert f"(default: {default})" in collapsed, action.option_strings


def test_the_pose_means_one_frame_everywhere():
    helps = {
        _options(sub)._option_string_actions["--pose"].help for sub in ("demo", "analyze", "view")
    }
    assert len(helps) == 1 and "hand's root frame" in helps.pop()


def test_a_warning_is_one_line_naming_the_flag(tmp_path, capsys):
    from .hostile.test_models import cube, stl

    path = tmp_path / "millimetres.stl"
    path.write_text(stl(cube(25.0)))  # a 50 mm cube written in millimetres
    args = ["analyze", "--object", str(path), "--inertia", "geometry", "--density", "1000"]
    assert main([*args, "--quiet"]) == 0
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line]
    assert len(lines) == 1, err
    assert lines[0].startswith("pingrasp: warning: the mesh of 'millimetres' is 50 m across")
    assert "--scale 0.001" in lines[0] and "scale=" not in lines[0] and "UserWarning" not in err
    # --quiet silences the progress lines, and only them.
    assert main([*args, "--scale", "0.001", "--quiet"]) == 0
    assert capsys.readouterr().err == ""
    assert main([*args, "--scale", "0.001"]) == 0
    assert "[1/5] loading" in capsys.readouterr().err


def test_the_readmes_command_table_matches_the_parser():
    # Every subcommand has a row, and every flag a row names exists on that subcommand.
    import re
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    table = readme.split("## The `pingrasp` command", 1)[1].split("\n\n", 2)[1]
    rows = re.findall(r"^\| `pingrasp ([a-z-]+)([^`]*)` \|", table, flags=re.M)
    assert {sub for sub, _ in rows} == set(SUBCOMMANDS)
    for sub, usage in rows:
        known = set(_options(sub)._option_string_actions)
        for flag in re.findall(r"(?<![\w-])(--?[a-z][a-z-]*)", usage):
            assert flag in known, (sub, flag)


def test_the_cone_is_the_exact_one_unless_pyramids_are_asked_for(tmp_path, capsys):
    """analyze and score use the exact cones by default and say so; --cone pyramid and a file's
    "cone" (or an old file's bare "cone_edges") give the pyramids' numbers; and two files that
    differ only by float noise in one horizontal normal's z (the mug's -1.2e-15 against 0.0 of the
    issue) give the same epsilon under either cone."""
    import numpy as np

    import pingrasp as pg

    scene = pg.load_scene("box")
    contacts = scene.close_hand().contacts
    for cone, flags in (("exact", []), ("pyramid", ["--cone", "pyramid"])):
        assert main(["analyze", "--object", "box", "--json", "--quiet", *flags]) == 0
        report = json.loads(capsys.readouterr().out)
        expected = pg.ferrari_canny(contacts, cone=cone, object_radius=scene.object_radius)
        assert report["cone"] == cone and report["epsilon"] == expected.epsilon
    assert main(["analyze", "--object", "box", "--quiet"]) == 0
    assert "epsilon (L1, exact cones," in capsys.readouterr().out
    ring = [
        {"point": [0.05, 0, 0.01], "normal": [-1, 0, -1.2e-15]},
        {"point": [-0.025, 0.0433, 0], "normal": [0.5, -0.866025403784, 0]},
        {"point": [-0.025, -0.0433, -0.01], "normal": [0.5, 0.866025403784, 0]},
    ]
    noiseless = json.loads(json.dumps(ring))
    noiseless[0]["normal"][2] = 0.0
    numbers = {}
    for name, keys in (
        ("exact", {}),
        ("pyramid", {"cone": "pyramid"}),
        ("old file", {"cone_edges": 8}),
    ):
        for label, contacts_ in (("noisy", ring), ("clean", noiseless)):
            path = tmp_path / f"{name}-{label}.json"
            path.write_text(json.dumps({"mu": 0.5, "contacts": contacts_, **keys}))
            assert main(["score", str(path), "--json"]) == 0
            numbers[name, label] = json.loads(capsys.readouterr().out)[0]["epsilon"]
        # the exact epsilon's certified bracket is 1e-10 of the set's size; pyramids are exact
        gap = 1e-9 if name == "exact" else 1e-12
        assert numbers[name, "noisy"] == pytest.approx(numbers[name, "clean"], rel=gap)
    assert numbers["pyramid", "clean"] == numbers["old file", "clean"]
    assert numbers["exact", "clean"] > numbers["pyramid", "clean"]
    points = np.array([c["point"] for c in noiseless], dtype=float)[None]
    normals = np.array([c["normal"] for c in noiseless], dtype=float)[None]
    assert numbers["exact", "clean"] == pg.score_grasps(points, normals, mu=0.5).epsilon[0]
    path = tmp_path / "both.json"
    path.write_text(json.dumps({"cone": "exact", "cone_edges": 8, "contacts": ring}))
    assert main(["score", str(path)]) == 2
    assert '"cone": "pyramid"' in capsys.readouterr().err
