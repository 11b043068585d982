"""The layout rules ruff cannot check: the formatter formats everything, and no code line (as
opposed to a docstring, string or comment) is longer than the line length."""

from __future__ import annotations

import ast
import io
import subprocess
import tokenize
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LINE_LENGTH = 100
SKIPPED = {
    tokenize.STRING,
    tokenize.COMMENT,
    tokenize.NL,
    tokenize.NEWLINE,
    tokenize.INDENT,
    tokenize.DEDENT,
    tokenize.ENDMARKER,
    tokenize.OP,
}


def python_files() -> list[Path]:
    listed = subprocess.run(["git", "ls-files", "*.py"], cwd=ROOT, capture_output=True, text=True)
    if listed.returncode == 0 and listed.stdout.strip():
        return [ROOT / name for name in listed.stdout.split()]
    return sorted(
        p
        for d in ("pingrasp", "tests", "benchmarks", "examples", "scripts")
        for p in (ROOT / d).rglob("*.py")
    )


def long_code_lines(source: str) -> list[int]:
    """Lines over the length that hold a token other than strings, comments and punctuation."""
    code: set[int] = set()
    for token in tokenize.generate_tokens(io.StringIO(source).readline):
        if token.type not in SKIPPED:
            code.update(range(token.start[0], token.end[0] + 1))
    lines = source.splitlines()
    return [i for i in sorted(code) if len(lines[i - 1]) > LINE_LENGTH]


@pytest.mark.subprocess
def test_no_code_line_is_longer_than_the_line_length():
    offenders = [
        f"{path.relative_to(ROOT)}:{line}"
        for path in python_files()
        for line in long_code_lines(path.read_text())
    ]
    assert not offenders, offenders


def test_the_checker_sees_a_long_code_line():
    assert long_code_lines("x = " + " + ".join(["aaaa"] * 30) + "\n") == [1]
    assert long_code_lines('"""' + "word " * 40 + '"""\n') == []


@pytest.mark.subprocess
def test_nothing_opts_out_of_the_formatter():
    marker = "fmt: " + "skip"
    offenders = [
        str(path.relative_to(ROOT)) for path in python_files() if marker in path.read_text()
    ]
    assert not offenders, offenders


def unannotated_public_parameters() -> list[str]:
    """Every parameter of a public function or method (named in a module's ``__all__``) that has
    no type annotation, as ``module.function: parameter``."""
    import importlib
    import inspect
    import pkgutil

    import pingrasp

    found, seen = [], set()
    for info in pkgutil.walk_packages(pingrasp.__path__, "pingrasp."):
        if info.name.rsplit(".", 1)[-1].startswith("_"):
            continue
        module = importlib.import_module(info.name)
        for name in getattr(module, "__all__", []):
            value = getattr(module, name)
            functions = []
            if inspect.isfunction(value):
                functions.append((f"{value.__module__}.{value.__qualname__}", value))
            elif inspect.isclass(value) and value.__module__.startswith("pingrasp"):
                for attribute, member in vars(value).items():
                    own = getattr(member, "__qualname__", "").startswith(value.__qualname__ + ".")
                    if (
                        inspect.isfunction(member)
                        and own
                        and (attribute == "__init__" or not attribute.startswith("_"))
                    ):
                        functions.append((f"{value.__module__}.{member.__qualname__}", member))
            for qualified, function in functions:
                if qualified in seen or not qualified.startswith("pingrasp"):
                    continue
                seen.add(qualified)
                for parameter in inspect.signature(function).parameters.values():
                    if parameter.name in ("self", "cls"):
                        continue
                    if parameter.annotation is inspect.Parameter.empty:
                        found.append(f"{qualified}: {parameter.name}")
    return found


def test_every_public_parameter_has_a_type():
    assert unannotated_public_parameters() == []


def _spawns(function: ast.FunctionDef, helpers: set[str]) -> bool:
    for node in ast.walk(function):
        if (
            isinstance(node, ast.Attribute)
            and getattr(node.value, "id", "") == "subprocess"
            and node.attr in ("run", "Popen", "check_output", "check_call")
        ) or (isinstance(node, ast.Attribute) and node.attr == "executable"):
            return True
        if isinstance(node, ast.Call) and getattr(node.func, "id", "") in helpers:
            return True
    return False


def test_every_test_that_starts_a_process_is_marked():
    """Tests that start other processes (directly or through a helper of their file) carry
    ``@pytest.mark.subprocess``, so that ``-m 'not subprocess'`` runs the rest alone."""
    unmarked = []
    for path in sorted((ROOT / "tests").rglob("test_*.py")):
        functions = [n for n in ast.parse(path.read_text()).body if isinstance(n, ast.FunctionDef)]
        helpers: set[str] = set()
        grew = True
        while grew:
            grew = False
            for f in functions:
                if not f.name.startswith("test") and f.name not in helpers and _spawns(f, helpers):
                    helpers.add(f.name)
                    grew = True
        for f in functions:
            marked = any("mark.subprocess" in ast.unparse(d) for d in f.decorator_list)
            if f.name.startswith("test") and _spawns(f, helpers) and not marked:
                unmarked.append(f"{path.relative_to(ROOT)}::{f.name}")
    assert not unmarked, unmarked
