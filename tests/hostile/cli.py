"""Running the command in-process and reading its refusals: shared by the hostile tests."""

from __future__ import annotations

import hashlib
from pathlib import Path

from pingrasp.cli import main


def run(capsys, *argv: object) -> tuple[int, str, str]:
    """``pingrasp ARGV...`` in this process: (status, stdout, stderr)."""
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def assert_one_line_error(status: int, err: str, message: str = "") -> None:
    """Status 2 and stderr exactly one line ``pingrasp: error: ...`` holding ``message``."""
    assert status == 2, err
    assert err.startswith("pingrasp: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err and message in err, err


def assert_error_line(status: int, err: str, message: str = "") -> None:
    """Status 2 and one ``pingrasp: error: ...`` line holding ``message`` (progress lines of the
    command before it allowed), no traceback."""
    assert status == 2, err
    lines = [line for line in err.splitlines() if line.startswith("pingrasp: error: ")]
    assert len(lines) == 1 and "Traceback" not in err and message in lines[0], err


def digest(path: Path) -> str:
    """The SHA-256 of a file's bytes (a file is unchanged iff this is)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()
