"""When pingrasp's numba kernels compile: one grasp never waits for the compiler.

The kernels (``pingrasp.analysis._closure_kernel``, ``_nnls``, ``_epa``, ``_cone_gauge``,
``_simplex`` and ``pingrasp.core._compiled``) are numba functions cached on disk
(``cache=True``): compiled once per environment, 35-60 s for all of them, then loaded from the
cache by every later process (under a second for the few a single grasp needs, most of it
numba setting itself up). Every call from Python goes through :func:`run`, which
calls the compiled kernel when

- it is compiled in this process, or numba's cache holds it for these argument types; or
- the kernel has been given at least :data:`COMPILE_AFTER` grasps of work in this process (a
  batch, or a loop of single calls, worth the compiler's time: it compiles now, once);

and otherwise the kernel's own Python code (numba's ``py_func``, each kernel it calls also as
Python: :func:`python`), which computes the same thing, to rounding, in milliseconds for one
grasp instead of microseconds. So the first ``pingrasp demo`` in a fresh environment takes
about as long as later ones, and the first large batch compiles what it needs.

``PINGRASP_COMPILE=always`` compiles on first use instead (``scripts/warm_kernels.py`` sets it to
compile everything at once; the benchmarks set it, so that they never time Python by accident).
"""

from __future__ import annotations

import os
import types
from collections.abc import Callable
from typing import Any

from numba.core.dispatcher import Dispatcher

from ..errors import InvalidInputError

__all__ = ["COMPILE_AFTER", "POLICIES", "policy", "python", "run"]

#: Grasps of work a kernel is given in one process before it compiles (when not cached).
COMPILE_AFTER = 64

#: ``PINGRASP_COMPILE``: ``"auto"`` (the rule above, the default) or ``"always"``.
POLICIES = ("auto", "always")

_READY: set[Dispatcher] = set()  # compiled, or loaded from the cache, in this process
_NOT_CACHED: set[tuple[Dispatcher, tuple]] = set()  # (kernel, argument types) the cache lacks
_WORK: dict[Dispatcher, int] = {}
_PYTHON: dict[Callable[..., Any], Callable[..., Any]] = {}


def policy() -> str:
    """The compile policy, from ``PINGRASP_COMPILE`` (read at each decision: a test or a script
    may set it).

    Raises:
        InvalidInputError: an unknown policy (the variable's valid values are named).
    """
    value = os.environ.get("PINGRASP_COMPILE", "auto")
    if value not in POLICIES:
        raise InvalidInputError(
            f"the environment variable PINGRASP_COMPILE must be one of {', '.join(POLICIES)}, "
            f"got {value!r}"
        )
    return value


def run(kernel: Dispatcher, *args: Any, work: int = 1) -> Any:
    """``kernel(*args)``, compiled or as Python by the rule of this module; ``work`` is how many
    grasps (or wrench sets) the call handles."""
    if kernel in _READY:
        return kernel(*args)
    if policy() == "always" or _cached(kernel, args):
        _READY.add(kernel)
        return kernel(*args)
    _WORK[kernel] = _WORK.get(kernel, 0) + work
    if _WORK[kernel] >= COMPILE_AFTER:
        _READY.add(kernel)
        return kernel(*args)
    return python(kernel)(*args)


def _cached(kernel: Dispatcher, args: tuple) -> bool:
    """Whether the kernel is compiled for these arguments' types, here or in numba's cache; a
    cached one is loaded as numba's own ``Dispatcher.compile`` loads it (numba 0.59-0.68). An
    internal that is not there counts as cached: the kernel then compiles as numba would."""
    try:
        signature = tuple(kernel.typeof_pyval(a) for a in args)
        if kernel.overloads.get(signature) is not None:
            return True
        if (kernel, signature) in _NOT_CACHED:
            return False
        cache = kernel._cache  # type: ignore[attr-defined]  # numba sets it in __init__
        compiled = cache.load_overload(signature, kernel.targetctx)
    except AttributeError:  # pragma: no cover - another numba's internals
        return True
    if compiled is None:
        _NOT_CACHED.add((kernel, signature))
        return False
    if not compiled.objectmode:
        kernel.targetctx.insert_user_function(
            compiled.entry_point, compiled.fndesc, [compiled.library]
        )
    kernel.add_overload(compiled)
    return True


def python(kernel: Dispatcher | Callable[..., Any]) -> Callable[..., Any]:
    """The kernel's Python code, with every numba kernel it calls replaced by that kernel's
    Python code in turn (a copy of the function with its globals so mapped; numba's ``prange``
    is ``range`` in Python)."""
    function = kernel.py_func if isinstance(kernel, Dispatcher) else kernel
    if function in _PYTHON:
        return _PYTHON[function]
    names: dict[str, Any] = {}
    copy = types.FunctionType(
        function.__code__, names, function.__name__, function.__defaults__, function.__closure__
    )
    copy.__kwdefaults__ = function.__kwdefaults__
    _PYTHON[function] = copy  # before its globals: kernels that call each other
    for name, value in function.__globals__.items():
        names[name] = python(value) if isinstance(value, Dispatcher) else value
    return copy
