"""Processes that end with their parent (internal): pingrasp's worker pools and its viewer server.

:func:`die_with_parent` is run first in a child process (a ``ProcessPoolExecutor`` initializer, the
meshcat server's ``main``): on Linux it asks the kernel for a signal when the parent dies
(``prctl(PR_SET_PDEATHSIG)``), and everywhere a daemon thread polls the parent's pid, so that a
parent killed with SIGKILL leaves no worker computing on (a worker in a long hold simulation used
to run to the end of its task, and a busy pool's workers outlived a killed ``bench_predict``).
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time

__all__ = ["PARENT_POLL", "die_with_parent"]

#: How often the watchdog checks that the parent is alive [s].
PARENT_POLL = 0.2


def die_with_parent(parent: int | None = None, signum: int = signal.SIGKILL) -> None:
    """End this process as soon as ``parent`` (default: the current parent) is gone.

    Args:
        parent: the pid to outlive no longer.
        signum: the signal the kernel sends on the parent's death (Linux).
    """
    parent = os.getppid() if parent is None else parent
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signum)  # PR_SET_PDEATHSIG = 1
        except (OSError, AttributeError):  # pragma: no cover - not glibc
            pass
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(0)

    def parent_gone() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL)
        os._exit(0)

    threading.Thread(target=parent_gone, daemon=True).start()
