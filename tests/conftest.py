"""Loads the shared hypothesis profile (see strategies.py) before any test runs, and in CI warms
the installed package's numba kernels first."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

from . import strategies  # noqa: F401


def pytest_configure(config) -> None:
    """With ``PINGRASP_WARM_INSTALLED=1`` (set by ``.ci/run``), compile the installed package's
    numba kernels once, untraced, before any test.

    The README's test command installs the package again, and pip's reinstall removes the kernel
    cache beside it; the tests' subprocesses (``pingrasp demo``, ``view``, ...) import the installed
    package, so without this the first of them would compile every kernel inside its time limit.
    Runs in the controlling process only (not in each pytest-xdist worker).
    """
    if os.environ.get("PINGRASP_WARM_INSTALLED") != "1" or hasattr(config, "workerinput"):
        return
    script = Path(__file__).resolve().parents[1] / "scripts" / "warm_kernels.py"
    untraced = {
        k: v
        for k, v in os.environ.items()
        if k != "PYTHONPATH" and not k.startswith(("COV_CORE", "COVERAGE"))
    }
    # Run by path from a temporary folder: sys.path[0] is scripts/, so the installed package loads.
    subprocess.run(
        [sys.executable, str(script)], cwd=tempfile.gettempdir(), env=untraced, check=True
    )
