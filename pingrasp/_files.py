"""Writing the user's files without losing any (internal): outputs are checked before any work,
staged to temporary files beside their targets, and renamed over them only when all are complete.

What it guarantees, and ``tests/hostile/test_files.py`` checks with file hashes:

* an output that names an input of the same command, or another of its outputs, is refused
  before anything runs (the same path, or the same file through a link);
* an output that exists and is not a regular file (a folder, a device such as ``/dev/full``, a
  FIFO) is refused: a rename would replace the device node, and a folder is never a file;
* every output is written to a temporary file in the target's folder, flushed to disk, then
  renamed over the target (``os.replace``, atomic on POSIX); if writing any of them fails, the
  temporary files are removed and every target is as it was.
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from .errors import CommandError

__all__ = ["check_outputs", "printable", "read_regular_text", "write_all"]


def _same(a: Path, b: Path) -> bool:
    if a.exists() and b.exists():
        try:
            return os.path.samefile(a, b)
        except OSError:  # pragma: no cover - both exist
            return False
    return a.resolve() == b.resolve()


def check_outputs(
    outputs: Mapping[str, str | os.PathLike | None],
    inputs: Mapping[str, str | os.PathLike | None],
) -> dict[str, Path]:
    """The outputs a command will write, checked against its inputs and each other.

    Args:
        outputs: flag (as the user typed it, e.g. ``"--csv"``) to path, or None when not asked for.
        inputs: flag to an input path (only those that are files are compared).

    Returns:
        The flags asked for, with their paths.

    Raises:
        CommandError: an output names an input or another output, is not a regular file, has a
            NUL byte, or its folder does not exist.
    """
    chosen: dict[str, Path] = {}
    for flag, value in outputs.items():
        if value is None:
            continue
        text = os.fspath(value)
        if "\0" in text:
            raise CommandError(f"{flag} {text!r} has a NUL byte; give a file path")
        path = Path(text)
        if path.exists() and not path.is_file():
            kind = "a folder" if path.is_dir() else "not a regular file (a device or a pipe)"
            raise CommandError(f"{flag} {path} is {kind}; give the path of a file to write")
        if not path.parent.is_dir():
            raise CommandError(f"{flag} {path}: the folder {path.parent} does not exist")
        for other_flag, other in chosen.items():
            if _same(path, other):
                raise CommandError(
                    f"{flag} and {other_flag} name the same file {path}; give each its own"
                )
        for input_flag, source in inputs.items():
            if source is None or "\0" in os.fspath(source):
                continue
            source_path = Path(os.fspath(source))
            if source_path.is_file() and _same(path, source_path):
                raise CommandError(
                    f"{flag} {path} is the input {input_flag}: pingrasp never writes over its "
                    "input; give another file"
                )
        chosen[flag] = path
    return chosen


def write_all(files: Sequence[tuple[Path, bytes]]) -> None:
    """Write every ``(path, content)``: all staged first, then all renamed into place.

    Raises:
        CommandError: a file could not be written (then no target was changed).
    """
    staged: list[tuple[str, Path]] = []
    try:
        for path, content in files:
            handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
            staged.append((temporary, path))
            with os.fdopen(handle, "wb") as stream:
                stream.write(content)
                stream.flush()
                os.fsync(stream.fileno())
    except OSError as exc:
        for temporary, _ in staged:
            Path(temporary).unlink(missing_ok=True)
        target = files[len(staged) - 1][0] if staged else files[0][0]
        raise CommandError(f"cannot write {target}: {exc.strerror}; no file was changed") from exc
    for temporary, path in staged:
        mode = path.stat().st_mode & 0o777 if path.exists() else 0o666 & ~_umask()
        os.chmod(temporary, mode)
        os.replace(temporary, path)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def printable(value: object) -> str:
    """``str(value)`` with control characters and lone surrogates escaped (an id read from a
    file may hold ANSI escape codes, or ``"\\ud800"``, which cannot be printed as UTF-8)."""
    text = str(value)
    if text.isprintable():
        try:
            text.encode("utf-8")
            return text
        except UnicodeEncodeError:
            pass
    return text.encode("unicode_escape", "backslashreplace").decode("ascii")


def read_regular_text(
    path: Path, max_bytes: int, error: Callable[[str], Exception], what: str = "a JSON file"
) -> str:
    """The UTF-8 text of a regular file of at most ``max_bytes``, read once.

    A FIFO would block forever and ``/dev/zero`` never ends, so anything but a regular file is
    refused before it is opened; ``error(reason)`` builds the caller's exception.
    """
    try:
        info = os.stat(path)
    except ValueError as exc:  # "embedded null byte"
        raise error("has a NUL byte in its path") from exc
    except FileNotFoundError as exc:
        raise error("does not exist (no such file)") from exc
    except OSError as exc:
        raise error(f"cannot be read: {exc.strerror}") from exc
    if not stat.S_ISREG(info.st_mode):
        kind = "a directory" if stat.S_ISDIR(info.st_mode) else "a FIFO, socket or device"
        raise error(f"is {kind}, not a regular file; give {what}")
    if info.st_size > max_bytes:
        raise error(
            f"is {info.st_size / 2**20:.1f} MiB, larger than the {max_bytes / 2**20:.0f} MiB "
            "that pingrasp reads; split it into several files"
        )
    try:
        with open(path, "rb") as stream:
            data = stream.read(max_bytes + 1)
    except OSError as exc:
        raise error(f"cannot be read: {exc.strerror}") from exc
    if len(data) > max_bytes:  # pragma: no cover - it grew between stat and read
        raise error("grew larger than the limit while being read")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"is not UTF-8 text ({exc.reason} at byte {exc.start})") from exc
