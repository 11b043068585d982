"""The package reads as the pipeline: every import points down the stages, never up."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import pingrasp

PACKAGE = Path(pingrasp.__file__).parent
#: The stages, lowest first; a module may import its own stage and those before it.
STAGES = {
    "errors": 0,
    "_validation": 0,
    "_qp": 0,
    "_files": 0,
    "_processes": 0,
    "_version": 0,
    "core": 1,
    "analysis": 2,
    "_kkt": 0,
    "tolerances": 0,
    "scene": 4,
    "planning": 5,
    "dynamics": 6,
    "viz": 7,
    "grasp_file": 8,
    "exchange": 8,
    "dataset": 8,
    "report": 8,
    "textbook": 8,
    "cli": 9,
    "__init__": 10,
}
#: Imports up the stages, each inside a function and kept on purpose.
LAZY_UPWARD = {
    ("scene", "viz"),  # Scene/HandGrasp._repr_html_ draw with the viewer in Jupyter
    ("planning", "exchange"),  # GraspPlan.save writes the field's format
    ("planning", "dynamics"),  # plan_grasps(validate=k) runs the hold test on its best grasps
}


def stage_of(parts: tuple[str, ...]) -> str:
    return parts[0] if len(parts) > 1 else parts[0].removesuffix(".py")


def imports(path: Path):
    """(imported module's stage, inside a function?) for each relative import, skipping those
    under ``if TYPE_CHECKING:``."""
    tree = ast.parse(path.read_text())
    here = path.relative_to(PACKAGE).parts
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and getattr(node.test, "id", "") == "TYPE_CHECKING":
            skip.update(id(n) for n in ast.walk(node))
    functions = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            functions.update(id(n) for n in ast.walk(node))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level and id(node) not in skip:
            base = list(here[:-1])[: len(here) - node.level]
            target = [*base, *(node.module.split(".") if node.module else [])]
            if not target:  # from . import x (in pingrasp/__init__.py)
                target = [node.names[0].name]
            yield target[0], id(node) in functions


def test_imports_point_down_the_pipeline():
    upward = []
    for path in PACKAGE.rglob("*.py"):
        mine = stage_of(path.relative_to(PACKAGE).parts)
        for target, lazy in imports(path):
            if STAGES[target] > STAGES[mine] and not (lazy and (mine, target) in LAZY_UPWARD):
                upward.append(f"{path.relative_to(PACKAGE)} imports {target}")
    assert not upward, upward


def test_every_module_declares_its_public_names():
    missing = [
        str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py") if "__all__" not in p.read_text()
    ]
    assert not missing, missing


def test_every_public_name_is_declared_and_every_helper_is_private():
    """A function or class defined in a public module is in its ``__all__`` or starts with "_"
    (helpers shared between modules live in private modules, such as ``analysis/_gauge.py``)."""
    undeclared = []
    for path in PACKAGE.rglob("*.py"):
        if path.name.startswith("_"):
            continue
        tree = ast.parse(path.read_text())
        declared: set[str] = set()
        for node in tree.body:
            if isinstance(node, ast.Assign) and any(
                getattr(t, "id", None) == "__all__" for t in node.targets
            ):
                declared = {e.value for e in node.value.elts}
        undeclared += [
            f"{path.relative_to(PACKAGE)}: {node.name}"
            for node in tree.body
            if isinstance(node, ast.FunctionDef | ast.ClassDef)
            and not node.name.startswith("_")
            and node.name not in declared
        ]
    assert not undeclared, undeclared


def test_every_public_function_annotates_its_parameters_and_its_result():
    """mypy checks only what is annotated: every public function and method of a public module
    (and ``__init__``) names the types of its parameters and (but ``__init__``) of its result."""
    unannotated = []

    def check(node: ast.FunctionDef, where: str) -> None:
        arguments = node.args
        names = [*arguments.posonlyargs, *arguments.args, *arguments.kwonlyargs]
        names += [a for a in (arguments.vararg, arguments.kwarg) if a is not None]
        missing = [a.arg for a in names if a.annotation is None and a.arg not in ("self", "cls")]
        if node.returns is None and node.name != "__init__":
            missing.append("return")
        if missing:
            unannotated.append(f"{where}{node.name}: {', '.join(missing)}")

    for path in PACKAGE.rglob("*.py"):
        if path.name.startswith("_") and path.name != "__init__.py":
            continue
        if any(part.startswith("_") for part in path.relative_to(PACKAGE).parts[:-1]):
            continue
        where = f"{path.relative_to(PACKAGE)}: "
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, ast.FunctionDef) and not node.name.startswith("_"):
                check(node, where)
            elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                for item in node.body:
                    if isinstance(item, ast.FunctionDef) and (
                        not item.name.startswith("_") or item.name == "__init__"
                    ):
                        check(item, f"{where}{node.name}.")
    assert not unannotated, unannotated


#: What ``import pingrasp`` must not load: each is imported by the function that needs it (numba
#: compiles nothing until a kernel runs, and a user who only reads a grasp file never waits for
#: scipy, proxsuite, MuJoCo, meshcat or Dask).
DEFERRED = (
    "numba",
    "scipy",
    "proxsuite",
    "mujoco",
    "meshcat",
    "distributed",
    "dask",
    "pandas",
    "pyarrow",
    "matplotlib",
)


@pytest.mark.subprocess
def test_import_pingrasp_defers_the_heavy_libraries():
    import subprocess
    import sys

    code = f"import sys, pingrasp; print(' '.join(m for m in {DEFERRED!r} if m in sys.modules))"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    assert out.stdout.split() == []
    # ... and the first call that needs them still finds them.
    code = (
        "import sys, pingrasp as pg; "
        "c = [pg.Contact.from_point_normal([x, 0, 0], [-x, 0, 0], 'point_friction', 0.5)"
        " for x in (1, -1)]; "
        "pg.force_closure(c); pg.optimal_contact_forces(c, [0, 0, -1, 0, 0, 0]); "
        "print(' '.join(m for m in ('numba', 'proxsuite', 'scipy') if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300
    )
    assert set(out.stdout.split()) >= {"proxsuite", "scipy"}


def test_every_subpackage_is_installed():
    """pyproject.toml lists the packages by name: a subpackage missing there is left out of a
    wheel (the editable install of a checkout would not notice)."""
    import tomllib

    config = tomllib.loads((PACKAGE.parent / "pyproject.toml").read_text())
    listed = set(config["tool"]["setuptools"]["packages"])
    found = {
        ".".join(path.parent.relative_to(PACKAGE.parent).parts)
        for path in PACKAGE.rglob("__init__.py")
    }
    assert found <= listed, sorted(found - listed)


def test_mypy_checks_every_function_but_the_compiled_kernels():
    """mypy refuses unannotated functions (so it checks every body), and only the numba kernels,
    which numba types when it compiles them, are exempt."""
    import tomllib

    config = tomllib.loads((PACKAGE.parent / "pyproject.toml").read_text())["tool"]["mypy"]
    assert config["disallow_untyped_defs"] and config["disallow_incomplete_defs"]
    for override in config.get("overrides", []):
        for module in override["module"]:
            path = PACKAGE.parent / (module.replace(".", "/") + ".py")
            assert "from numba import" in path.read_text(), f"{module} is exempt but not compiled"


#: Small float literals that are not tolerances, by file: (value, why).
NOT_TOLERANCES = {
    "analysis/_force_qp.py": {1e-300: "a floor against dividing by zero"},
    "analysis/_nnls.py": {2.2e-16: "machine epsilon in LAPACK's rank rule"},
    "analysis/conventions.py": {
        2.2e-16: "Dex-Net's own parallel-axis test",
        1e-12: "Dex-Net's own floor of a norm",
        1e-6: "Dex-Net's own term in its scale's denominator",
    },
    "analysis/manipulation.py": {1e-300: "floors against dividing by zero"},
    "analysis/robust.py": {1e-8: "the small-angle switch of the rotation series"},
    "dynamics/_mujoco.py": {
        1e-4: "MuJoCo's solimp width and rolling friction (physical parameters)",
        1e-6: "MuJoCo's least body mass",
        1e-9: "a regularising inertia for MuJoCo",
    },
    "planning/planner.py": {1e-9: "a floor of the annealing step's scale"},
    "scene/_objects.py": {1e-6: "the least mesh extent that loads [m] (a size)"},
    "scene/state.py": {1e-7: "the radius of the probe sphere [m] (a size)"},
    "textbook/surfaces.py": {
        1e-300: "floors against dividing by zero",
        1e-5: "the first-derivative finite-difference step",
        1e-4: "the second-derivative finite-difference step",
    },
    "viz/plots.py": {1e-9: "the least axis limit (a size)"},
    "viz/viewer.py": {
        1e-9: "the least arrow shaft (a size)",
        2e-4: "the least line width [m] (a size)",
        5e-4: "the least line width [m] (a size)",
    },
}


def test_every_tolerance_lives_in_the_tolerances_module():
    """No float literal below 1e-3 outside pingrasp/tolerances.py, except the ones listed above
    as what they are (sizes, physical parameters, steps, floors, the peers' own constants)."""
    found = []
    for path in PACKAGE.rglob("*.py"):
        name = str(path.relative_to(PACKAGE))
        if name == "tolerances.py":
            continue
        allowed = NOT_TOLERANCES.get(name, {})
        for node in ast.walk(ast.parse(path.read_text())):
            if (
                isinstance(node, ast.Constant)
                and isinstance(node.value, float)
                and 0.0 < abs(node.value) < 1e-3
                and node.value not in allowed
            ):
                found.append(f"{name}:{node.lineno}: {node.value!r}")
    assert not found, found
