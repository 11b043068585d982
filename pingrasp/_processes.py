"""Processes that end with their parent (internal): pingrasp's worker pools and its viewer server.

:func:`worker_pool` is the process pool pingrasp starts itself (``score --workers``, the
benchmarks): its workers are spawned, never forked, and die with their parent.
:func:`check_executor` refuses a ``ProcessPoolExecutor`` that forks: a process that has run a
parallel kernel (numba's worker threads) and is feeding an executor (its queue thread pickling a
chunk) forks children that can hang before their first instruction, on a lock a thread of the
parent held at the fork (measured here: 200,000 grasps in chunks of 65,536 on a forking pool, both
workers at 0 s of CPU after 13 minutes; Python 3.12 warns of it and 3.14 stops forking by default).

:func:`die_with_parent` is run first in a child process (a ``ProcessPoolExecutor`` initializer, the
meshcat server's ``main``): on Linux it asks the kernel for a signal when the parent dies
(``prctl(PR_SET_PDEATHSIG)``), and everywhere a daemon thread polls the parent's pid, so that a
parent killed with SIGKILL leaves no worker computing on (a worker in a long hold simulation used
to run to the end of its task, and a busy pool's workers outlived a killed ``bench_predict``).
"""

from __future__ import annotations

import concurrent.futures
import ctypes
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from typing import Any, Protocol

__all__ = [
    "PARENT_POLL",
    "Executor",
    "check_executor",
    "chunk_slices",
    "die_with_parent",
    "map_jobs",
    "worker_pool",
]

#: How often the watchdog checks that the parent is alive [s].
PARENT_POLL = 0.2


def worker_pool(max_workers: int) -> concurrent.futures.ProcessPoolExecutor:
    """A ``ProcessPoolExecutor`` of ``max_workers`` spawned workers that die with this process."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    # The pid is passed, not read in the worker: a spawned worker imports for a second or two
    # before its initializer runs, and a parent killed meanwhile would already be replaced by init.
    return ProcessPoolExecutor(
        max_workers=max_workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=die_with_parent,
        initargs=(os.getpid(),),
    )


class Executor(Protocol):
    """What runs chunks elsewhere: ``submit(fn, *args, **kwargs)`` returning a future with
    ``result()`` (a ``concurrent.futures`` executor, or a Dask ``distributed.Client``)."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Any: ...


def chunk_slices(num: int, chunk_size: int) -> list[slice]:
    """Consecutive slices of at most ``chunk_size`` covering ``range(num)`` (one empty slice for
    num = 0, so that an empty batch still runs its one chunk)."""
    return [slice(a, min(a + chunk_size, num)) for a in range(0, num, chunk_size)] or [slice(0, 0)]


def map_jobs(
    function: Callable[..., Any], jobs: list[tuple], kwargs: dict, executor: Executor | None
) -> list:
    """``function(*job, **kwargs)`` for every job, in order: serially, or on ``executor`` (checked
    by :func:`check_executor`)."""
    if executor is None:
        return [function(*job, **kwargs) for job in jobs]
    check_executor(executor)
    futures = [executor.submit(function, *job, **kwargs) for job in jobs]
    return [future.result() for future in futures]


def check_executor(executor: object) -> None:
    """Refuse what cannot run pingrasp's chunks: an object without ``submit()``, and a
    ``ProcessPoolExecutor`` whose workers are forked (module docstring)."""
    from concurrent.futures import ProcessPoolExecutor

    from .errors import InvalidInputError, InvalidTypeError

    if not callable(getattr(executor, "submit", None)):
        raise InvalidTypeError(
            "executor",
            "an object with submit() (a concurrent.futures executor or a distributed.Client)",
            executor,
        )
    if not isinstance(executor, ProcessPoolExecutor):
        return
    context = getattr(executor, "_mp_context", None)
    if context is not None and context.get_start_method() == "fork":
        raise InvalidInputError(
            "a ProcessPoolExecutor that forks its workers can hang them (this process runs "
            "pingrasp's parallel kernels and the executor's own threads while it forks): pass "
            "mp_context=multiprocessing.get_context('spawn') (or 'forkserver') to it, or use a "
            "Dask distributed.Client"
        )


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
