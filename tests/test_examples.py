"""The example scripts run and print what the seed asks for.

Their output is checked in-process (each script's ``main(argv)``, output captured); bad arguments
are checked in a real subprocess, for the exit status and the one-line message a user sees.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def launch(name: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def run(name: str, *args: str) -> str:
    """The script's output, from its main(argv) run in this process."""
    import contextlib
    import io
    import runpy

    namespace = runpy.run_path(str(EXAMPLES / name), run_name="example")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        namespace["main"](list(args))
    return out.getvalue()


def errors_in(output: str, label: str) -> list[float]:
    """The numbers printed after ``label ... =``."""
    return [float(x) for x in re.findall(re.escape(label) + r"[^=]*=\s*([-+.\deE]+)", output)]


@pytest.mark.parametrize("seed", ["0", "7"])
def test_problem1_example(seed):
    out = run("01_wrench_transforms.py", "--seed", seed)
    residuals = errors_in(out, "|eq.(4) - Ad(g_ab^-1)^T|") + errors_in(out, "|(R p)^ - R p^ R^T|")
    assert len(residuals) == 2 and max(residuals) < 1e-12
    power = re.search(r"F_a \. V_a = (\S+),\s+F_b \. V_b = (\S+)", out)
    assert power and power.group(1) == power.group(2)


def test_problem2_example():
    out = run("02_rectangle_grasp_map.py", "--l", "0.1")
    assert "shape 6 x 9" in out
    assert "G has shape 6 x 12" in out
    assert out.count("Ad^T_g_oc") == 3
    assert "rank G = 6" in out


def test_problem3_example():
    out = run("03_circle_grasp_map.py", "--r", "0.05", "--thetas", "0", "1", "2.5", "4")
    residuals = errors_in(out, "|library - closed form|")
    assert len(residuals) == 4 and max(residuals) < 1e-12
    assert "shape 6 x 4" in out


@pytest.mark.parametrize(
    ("script", "args", "message"),
    [
        ("02_rectangle_grasp_map.py", ["--l", "abc"], "invalid float value"),
        ("02_rectangle_grasp_map.py", ["--l", "-1"], "l must be > 0 [m]"),
        ("03_circle_grasp_map.py", ["--r", "0"], "r must be > 0 [m]"),
    ],
)
def test_examples_reject_bad_arguments(script, args, message, capsys):
    with pytest.raises(SystemExit) as done:
        run(script, *args)
    assert done.value.code == 2
    stderr = capsys.readouterr().err
    assert message in stderr and "Traceback" not in stderr


@pytest.mark.subprocess
def test_an_example_refuses_bad_arguments_from_the_shell_too():
    result = launch("02_rectangle_grasp_map.py", "--l", "-1")  # a real process: the exit status
    assert result.returncode == 2
    assert "l must be > 0 [m]" in result.stderr and "Traceback" not in result.stderr


def test_problem4_example():
    out = run("04_force_closure.py", "--trials", "30")
    assert out.count("NOT force closure") == 4
    assert "rectangle, four offset fingers: force closure" in out
    assert "friction mu = 0.3: force closure" in out
    assert "G of shape 6 x 5" in out
    assert "that are force closure: 0 of 30" in out
    assert "box grasp: force closure = True" in out
    exact = re.findall(r"exact cones say (True|False)", out)
    assert exact == ["True", "False"]
    assert "holding 1 kg: feasible = True" in out


def test_hand_grasp_example(capsys):
    out = run("hand_grasp.py")
    for name in ("box", "cylinder", "sphere", "bottle"):
        assert f"== {name}: fingers touching f1, f2, thumb" in out
    assert out.count("force closure: True") == 4
    assert out.count("holding its") == 4
    with pytest.raises(SystemExit) as done:
        run("hand_grasp.py", "--objects", "teapot")
    assert done.value.code == 2 and "unknown object" in capsys.readouterr().err


def test_problem6_example():
    out = run("06_parabola_lagrange.py", "--duration", "2")
    table = out.split("|diff|", 1)[1].split("Simulation", 1)[0].split()
    rows = np.array(table, dtype=float).reshape(
        -1, 7
    )  # x, xdot, lambda, Gamma_x, Gamma_y, ref, diff
    assert rows.shape[0] == 5 and rows[:, 6].max() < 1e-9
    # Gamma = A^T lambda = lambda (-2x, 1), as printed.
    np.testing.assert_allclose(rows[:, 3], -2 * rows[:, 0] * rows[:, 2], atol=1e-4)
    drift = re.search(r"max constraint drift (\S+) m \(bound 1e-8\), max energy error (\S+) J", out)
    assert drift and float(drift.group(1)) < 1e-8 and float(drift.group(2)) < 1e-6


def test_hand_object_dynamics_example():
    out = run("hand_object_dynamics.py", "--trials", "2")
    rows = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit()]
    assert len(rows) == 2 and all(max(map(float, row[3:6])) < 1e-8 for row in rows)
    static = re.search(r"hand (\S+), object (\S+); \|f - f\*\| = (\S+) N", out)
    assert static and max(float(x.rstrip(",")) for x in static.groups()) < 1e-8


def test_problem5_example(tmp_path):
    html = tmp_path / "path.html"
    out = run("05_surface_kinematics.py", "--rho", "0.3", "--u", "0.5", "--html", str(html))
    assert "MeshCat" in html.read_text() and f"path drawn in {html}" in out
    assert "(orthogonal)" in out and "det 1.000" in out
    assert "closed form diag(rho, rho cos u) = diag(0.30000, 0.26327)" in out
    assert "closed form I / rho = 3.33333" in out
    fd = [
        float(line.split()[-1])
        for line in out.splitlines()
        if line.strip()[:4] in ("0.00", "0.50", "1.00", "1.50")
    ]
    assert len(fd) == 4 and max(fd) < 1e-8
    gap = re.search(r"gap between the contact points (\S+) m", out)
    assert gap and float(gap.group(1)) < 1e-5


def test_allegro_grasp_example(capsys):
    """In-process: every shipped object is held in force closure by the Allegro, whole-hand."""
    import runpy

    module = runpy.run_path(str(EXAMPLES / "allegro_grasp.py"))
    module["main"]([])
    out = capsys.readouterr().out
    assert out.count("force closure: yes") == 4
    assert "link_1.0, link_3.0_tip" in out  # a proximal phalanx and the fingertip of one finger


def test_hold_simulation_example():
    out = run("hold_simulation.py", "--object", "box", "--duration", "0.1", "--protocol", "gravity")
    rows = [
        line.split()
        for line in out.splitlines()
        if line.split()[:1] and line.split()[0] in ("gravity", "-x", "+x", "-y", "+y", "-z", "+z")
    ]
    assert [r[0] for r in rows] == ["gravity", "-x", "+x", "-y", "+y", "-z", "+z"]
    held = out.strip().splitlines()[-1]
    assert held.startswith("held: ") and (held.split()[1] == "True") == all(
        r[1] == "yes" for r in rows
    )
    assert all(float(r[2]) < 50 and float(r[3]) < 15 for r in rows if r[1] == "yes")


@pytest.mark.subprocess
def test_manipulation_example():
    out = run("manipulation.py")
    assert "null(G): 3 directions (rank G = 6)" in out
    assert max(errors_in(out, "|normal parts - 1/3|")) < 1e-9
    assert max(errors_in(out, "|ellipsoids - closed form|")) < 1e-9
    assert "three-finger hand on the cylinder: 3 contacts" in out and "manipulable:" in out
    bad = launch("manipulation.py", "--mu", "-1")
    assert bad.returncode == 2 and "must be > 0" in bad.stderr
