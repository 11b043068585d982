"""The layout rules ruff cannot check: the formatter formats everything, and no code line (as
opposed to a docstring, string or comment) is longer than the line length."""

from __future__ import annotations

import io
import subprocess
import tokenize
from pathlib import Path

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


def test_nothing_opts_out_of_the_formatter():
    marker = "fmt: " + "skip"
    offenders = [
        str(path.relative_to(ROOT)) for path in python_files() if marker in path.read_text()
    ]
    assert not offenders, offenders
