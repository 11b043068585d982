"""One grasp never waits for numba's compiler (pingrasp.core._jit): the kernels' Python code gives
the compiled kernels' answers, a cold cache runs the demo's analysis without compiling, and work
beyond COMPILE_AFTER compiles."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import pingrasp as pg
from pingrasp.analysis import _closure_kernel, _epa, _nnls
from pingrasp.core import _jit
from pingrasp.errors import InvalidInputError


def _contacts(seed: int, n: int = 4) -> list[pg.Contact]:
    """n contacts on a 5 cm sphere, normals tilted from the inward ones."""
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(n, 3))
    points *= 0.05 / np.linalg.norm(points, axis=1, keepdims=True)
    normals = -points / 0.05 + 0.2 * rng.normal(size=(n, 3))
    return [
        pg.Contact.from_point_normal(p, m / np.linalg.norm(m), "point_friction", 0.6)
        for p, m in zip(points, normals, strict=True)
    ]


def test_the_python_code_of_a_kernel_calls_the_python_code_of_the_kernels_it_calls() -> None:
    python = _jit.python(_closure_kernel._closure_single)
    assert not isinstance(python, type(_closure_kernel._closure_single))
    called = python.__globals__["_closure_one"]
    assert called is _jit.python(_closure_kernel._closure_one)
    assert called.__globals__["condition_into"] is _jit.python(_closure_kernel.condition_into)
    assert _jit.python(_closure_kernel._closure_single) is python  # built once


@pytest.mark.parametrize("seed", range(6))
def test_python_and_compiled_kernels_agree(seed: int) -> None:
    """Closure, forces and the exact-cone polytope: the same codes, and numbers to 1e-12
    relative (numba's loops and NumPy's reductions may round differently)."""
    rng = np.random.default_rng(seed)
    W = rng.normal(size=(6, 12))
    centre, scale = rng.normal(size=3) * 0.01, 12.0
    compiled = _closure_kernel._closure_single(W, centre, scale, 1e-9, 500)
    python = _jit.python(_closure_kernel._closure_single)(W, centre, scale, 1e-9, 500)
    assert compiled[0] == python[0]
    for a, b in zip(compiled[1:], python[1:], strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    G, C = rng.normal(size=(6, 12)), np.kron(np.eye(4), rng.normal(size=(4, 3)))
    F = rng.normal(size=6)
    for kernel in (_nnls._forces_single,):
        a = kernel(G, centre, scale, C, F, 200)
        b = _jit.python(kernel)(G, centre, scale, C, F, 200)
        assert a[0] == b[0]
        np.testing.assert_allclose(a[1], b[1], rtol=1e-12, atol=1e-12)
    contacts = _contacts(seed)
    from pingrasp.analysis.cones import cone_table

    table = cone_table(contacts, scale=10.0)
    normal_a, normal_b = np.zeros(6), np.zeros(6)
    args = (table, np.zeros(1, np.int64), _epa.CONES, 6, np.zeros(6), False, 1e-9, True)
    a = _epa.expand(*args, normal_a)
    b = _jit.python(_epa.expand)(*args, normal_b)
    assert a[3] == b[3] and a[2] == b[2]  # status, facets
    np.testing.assert_allclose(a[:2], b[:2], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(normal_a, normal_b, rtol=1e-12, atol=1e-12)


def test_an_unknown_policy_is_refused_with_the_valid_ones(monkeypatch) -> None:
    monkeypatch.setenv("PINGRASP_COMPILE", "sometimes")
    with pytest.raises(InvalidInputError, match="auto, always"):
        _jit.policy()


COLD = textwrap.dedent(
    """
    import json, sys
    from numba.core import event
    compiled = []
    class Listener(event.Listener):
        def on_start(self, e):
            compiled.append(e.data["dispatcher"].py_func.__name__)
        def on_end(self, e):
            pass
    event.register("numba:compile", Listener())
    import pingrasp as pg
    from pingrasp.core import _compiled, _jit
    scene = pg.load_scene("cylinder")
    report = pg.analyze_grasp(scene, scene.close_hand(), cone=sys.argv[1])
    numbers = [report.epsilon.epsilon, report.closure.margin, *report.holding.forces.tolist()]
    before = list(compiled)
    points = [[[0.05, 0, 0], [-0.05, 0, 0], [0, 0.05, 0]]]
    normals = [[[-1.0, 0, 0], [1.0, 0, 0], [0, -1.0, 0]]]
    for _ in range(_jit.COMPILE_AFTER):  # single grasps' work adds up: then it compiles
        _compiled.tangent_grasp_maps(points, normals, (0, 1, 2))
    print(json.dumps({"numbers": numbers, "compiled": before, "then": compiled}))
    """
)


@pytest.mark.subprocess
def test_a_cold_cache_analyses_one_grasp_without_compiling(tmp_path) -> None:
    """In a fresh numba cache, the demo's analysis (closure, epsilon, forces) compiles nothing and
    gives the warm process's numbers; COMPILE_AFTER small calls then compile their kernel."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path), "PINGRASP_COMPILE": "auto"}
    out = subprocess.run(
        [sys.executable, "-c", COLD, "exact"], env=env, capture_output=True, text=True, check=True
    )
    cold = json.loads(out.stdout.splitlines()[-1])
    assert cold["compiled"] == []
    assert "_fill" in cold["then"]
    scene = pg.load_scene("cylinder")
    report = pg.analyze_grasp(scene, scene.close_hand(), cone="exact")
    warm = [report.epsilon.epsilon, report.closure.margin, *report.holding.forces.tolist()]
    np.testing.assert_allclose(cold["numbers"], warm, rtol=1e-9, atol=1e-12)


@pytest.mark.subprocess
def test_the_command_line_says_what_is_wrong_with_the_policy() -> None:
    """A bad PINGRASP_COMPILE is one line from the command, status 2, naming the valid ones."""
    env = {**os.environ, "PINGRASP_COMPILE": "bogus"}
    out = subprocess.run(
        [sys.executable, "-m", "pingrasp.cli", "demo", "--no-html", "--quiet"],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pingrasp: error: the environment variable")
    assert "auto, always" in lines[0] and "'bogus'" in lines[0]
