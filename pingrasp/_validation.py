"""Input checks shared by the modules: each turns bad input into a pingrasp error.

These run on every public entry point, so they are written to be cheap: one ``np.asarray``, one
shape comparison, one ``np.isfinite`` over the array.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ._qp import SolverSettings
from .errors import (
    InvalidFrictionError,
    InvalidInputError,
    InvalidNormalError,
    InvalidPoseError,
    InvalidTypeError,
    NonFiniteError,
    ShapeError,
)
from .tolerances import ROTATION_TOL, UNIT_NORMAL_TOL

__all__ = [
    "MAX_CONE_EDGES",
    "MAX_COORDINATE",
    "MAX_FRICTION",
    "ROTATION_TOL",
    "UNIT_NORMAL_TOL",
    "as_array",
    "as_float_array",
    "as_real",
    "as_unit_vectors",
    "check_bool",
    "check_choice",
    "check_edge_count",
    "check_finite",
    "check_friction",
    "check_int",
    "check_nonnegative",
    "check_points",
    "check_positive",
    "check_se3",
    "check_seed",
    "check_settings",
    "check_tolerance",
]


#: Most edges of a friction pyramid: 256 edges approximate the Coulomb cone to 1 - cos(pi/256) =
#: 7.5e-5; more only cost memory and time (and 10,000 abort proxsuite).
MAX_CONE_EDGES = 256

#: Largest accepted coordinate of a contact point [m]: 1000 km, far beyond any object a hand holds,
#: and far below where squares of lengths overflow.
MAX_COORDINATE = 1e6


_FLOAT64 = np.dtype(np.float64)


def as_float_array(value: object, name: str) -> np.ndarray:
    """Convert real numbers or a real array to float64, raising a pingrasp error otherwise.

    This is the one coercion rule of pingrasp for numeric input: Python and NumPy integers and
    floats, and arrays of them (0-d arrays included), are accepted; strings, bytes, booleans,
    complex numbers, ``None`` and objects are refused (``np.asarray`` would read ``"1"`` as 1, a bool
    as 0 or 1, and would drop an imaginary part).
    """
    if isinstance(value, str | bytes):
        raise InvalidTypeError(
            name, "a real number or an array of real numbers (not a string)", value
        )
    if isinstance(value, np.ma.MaskedArray):
        raise InvalidTypeError(
            name,
            "a plain array (a masked array's mask would be dropped: fill or compress it first)",
            value,
        )
    try:
        array = np.asarray(value)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InvalidTypeError(
            name, "an array of real numbers (a regular, non-ragged array)", value
        ) from exc
    kind = array.dtype.kind
    if kind == "b":
        raise InvalidTypeError(name, "real numbers (not booleans)", value)
    if kind == "c":
        raise InvalidTypeError(name, "real numbers (not complex numbers)", value)
    if kind not in "iuf":
        what = (
            "real numbers (integers too large for a float are refused)"
            if kind == "O"
            else "real numbers"
        )
        raise InvalidTypeError(name, what, value)
    if isinstance(value, list | tuple) and _holds_bool(array, value):
        raise InvalidTypeError(name, "real numbers (not booleans)", value)
    with np.errstate(over="ignore"):
        return array.astype(np.float64, copy=False)


def _holds_bool(array: np.ndarray, value: list | tuple) -> bool:
    """Whether a nested list that NumPy read as numbers holds a bool (``[True, 0, 0]`` is int,
    ``[0.5, True]`` float)."""
    items = np.array(value, dtype=object).reshape(-1) if array.ndim else [value]
    return any(
        type(item) not in (int, float) and np.asarray(item).dtype.kind == "b" for item in items
    )


def as_real(value: object, name: str) -> float:
    """A finite real scalar (a Python or NumPy number, or a 0-d array) as float."""
    if type(value) is float or (type(value) is int and abs(value) < 2**1000):  # fast common case
        number = float(value)
        if math.isfinite(number):
            return number
    return float(as_array(value, (), name))


def check_finite(array: np.ndarray, name: str) -> np.ndarray:
    """Raise :class:`NonFiniteError` if ``array`` holds NaN or inf."""
    finite = np.isfinite(array)
    if not finite.all():
        raise NonFiniteError(name, [tuple(i) for i in np.argwhere(~finite)[:5].tolist()])
    return array


def as_array(value: object, shape: tuple[int | None, ...], name: str) -> np.ndarray:
    """Convert to a finite float64 array of the given shape (``None`` matches any length).

    Args:
        value: anything ``np.asarray`` accepts.
        shape: the expected shape; ``None`` entries match any size (``(None, 3)`` is "(N, 3)").
        name: the argument's name, for the error message.

    Returns:
        The array, as float64.
    """
    if (
        type(value) is np.ndarray
        and value.dtype == _FLOAT64
        and value.size <= 16
        and (
            value.shape == shape
            or (
                value.ndim == len(shape)
                and all(s is None or s == a for s, a in zip(shape, value.shape, strict=True))
            )
        )
    ):  # a small float array of the right shape (a point, a normal, a wrench): plain floats
        if all(map(math.isfinite, value.ravel().tolist())):
            return value
    array = as_float_array(value, name)
    if array.ndim != len(shape) or any(
        s is not None and s != a for s, a in zip(shape, array.shape, strict=True)
    ):
        expected = "(" + ", ".join("N" if s is None else str(s) for s in shape)
        expected += ",)" if len(shape) == 1 else ")"
        raise ShapeError(name, expected, array.shape)
    return check_finite(array, name)


def as_unit_vectors(value: object, name: str, tol: float = UNIT_NORMAL_TOL) -> np.ndarray:
    """Check an array of shape (..., 3) of unit vectors; return them renormalized exactly.

    Raises:
        InvalidNormalError: a vector is zero or its norm differs from 1 by more than ``tol``.
    """
    if isinstance(value, np.ndarray) and value.shape == (3,):  # one vector, on plain floats
        x, y, z = value.tolist()
        norm = math.sqrt(x * x + y * y + z * z)
        if abs(norm - 1.0) <= tol:
            return value / norm
    value = np.asarray(value, dtype=np.float64)
    norms = np.linalg.norm(value, axis=-1)
    bad = np.abs(norms - 1.0) > tol
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        norm = float(norms[index])
        where = f"{name}[{', '.join(map(str, index))}]" if index else name
        if norm == 0.0:
            message = f"{where} is the zero vector; a normal must be a unit vector"
        else:
            message = (
                f"{where} has norm {norm:.6g}, not 1 (tolerance {tol:g}); "
                "pass unit normals, e.g. n / np.linalg.norm(n)"
            )
        raise InvalidNormalError(message, normal=np.asarray(value)[index], norm=norm)
    return value / norms[..., None]


#: The largest friction coefficient accepted (``mu`` [-], ``torsion_mu`` [m]). Measured friction
#: coefficients stay below about 10 (rubber on glass, gecko pads); at 100 the Coulomb cone is within
#: 0.6 degrees of a half-space, and 1e300 overflowed the wrench sets (LinAlgError in the closure's
#: eigenvalues) instead of meaning anything.
MAX_FRICTION = 100.0


def check_friction(value: object, name: str) -> float:
    """Return a friction coefficient as float after checking it is a real number in
    [0, :data:`MAX_FRICTION`]."""
    try:
        number = as_real(value, name)
    except (InvalidTypeError, InvalidInputError) as exc:
        raise InvalidFrictionError(name, value) from exc
    if not 0.0 <= number <= MAX_FRICTION:
        raise InvalidFrictionError(name, value)
    return number


def check_seed(value: object, name: str = "seed") -> int:
    """A random seed: an integer from 0 to 2**63 - 1 (what ``numpy.random.default_rng`` takes;
    a float, bool, NaN or a negative number is refused, not rounded)."""
    return check_int(value, name, 0, 2**63 - 1, "a random seed")


def check_se3(value: object, name: str) -> pin.SE3:
    """Check that ``value`` is a ``pin.SE3`` with a finite, proper rotation; return a copy."""
    if not isinstance(value, pin.SE3):
        raise InvalidTypeError(name, "a pinocchio.SE3 placement", value)
    # On plain floats: a 3 x 3 check costs NumPy more in call overhead than in arithmetic.
    r = value.rotation.ravel().tolist()
    t = value.translation.tolist()
    if not all(map(math.isfinite, r)):
        check_finite(value.rotation, f"{name}.rotation")
    if not all(map(math.isfinite, t)):
        check_finite(value.translation, f"{name}.translation")
    columns = (r[0::3], r[1::3], r[2::3])
    orthogonality = max(
        abs(
            sum(a * b for a, b in zip(columns[i], columns[j], strict=True))
            - (1.0 if i == j else 0.0)
        )
        for i in range(3)
        for j in range(i, 3)
    )
    determinant = (
        r[0] * (r[4] * r[8] - r[5] * r[7])
        - r[1] * (r[3] * r[8] - r[5] * r[6])
        + r[2] * (r[3] * r[7] - r[4] * r[6])
    )
    if orthogonality > ROTATION_TOL or abs(determinant - 1.0) > ROTATION_TOL:
        raise InvalidPoseError(name, orthogonality, determinant)
    return pin.SE3(value)


def check_positive(value: object, name: str, unit: str = "") -> float:
    """Return a finite scalar > 0 as float (``unit`` is named in the error, e.g. ``"[m]"``)."""
    number = float(as_array(value, (), name))
    if number <= 0.0:
        suffix = f" {unit}" if unit else ""
        raise InvalidInputError(f"{name} must be > 0{suffix}, got {number!r}")
    return number


def check_int(value: object, name: str, low: int, high: int | None = None, what: str = "") -> int:
    """An integer in ``[low, high]`` (a Python or NumPy integer, or a 0-d integer array).

    Floats, even integral ones, strings and booleans are refused.
    """
    array = np.asarray(value) if isinstance(value, np.ndarray | np.integer) else None
    integral = isinstance(value, int | np.integer) or (
        array is not None and array.ndim == 0 and array.dtype.kind in "iu"
    )
    bound = f">= {low}" if high is None else f"from {low} to {high}"
    suffix = f" ({what})" if what else ""
    if isinstance(value, bool | np.bool_) or not integral:
        raise InvalidInputError(f"{name} must be an integer {bound}{suffix}, got {value!r}")
    number = int(value)  # type: ignore[call-overload]
    if number < low or (high is not None and number > high):
        raise InvalidInputError(f"{name} must be an integer {bound}{suffix}, got {number}")
    return number


def check_edge_count(value: object, name: str = "cone_edges") -> int:
    """Return an integer number of pyramid edges, from 3 to :data:`MAX_CONE_EDGES`."""
    return check_int(value, name, 3, MAX_CONE_EDGES, "edges of a friction pyramid")


def check_bool(value: object, name: str) -> bool:
    """A boolean flag (``True``/``False`` or a NumPy bool); ``"yes"``, 1 or None are refused."""
    if not isinstance(value, bool | np.bool_):
        raise InvalidTypeError(name, "True or False", value)
    return bool(value)


def check_choice(value: object, name: str, choices: Sequence[str]) -> str:
    """One of a fixed set of names (a protocol, an engine, a metric); the error lists them."""
    if not isinstance(value, str) or value not in choices:
        raise InvalidInputError(
            f"{name} must be one of {', '.join(repr(c) for c in choices)}, got {value!r}"
        )
    return value


def check_tolerance(value: object, name: str = "tol") -> float:
    """A relative tolerance in (0, 1): a margin or distance below it counts as zero [-]."""
    number = as_real(value, name)
    if not 0.0 < number < 1.0:
        raise InvalidInputError(
            f"{name} must be in (0, 1), got {number!r}: it is relative, and a tolerance of 1 or "
            "more would call every grasp a boundary case"
        )
    return number


def check_points(value: object, shape: tuple[int | None, ...], name: str = "points") -> np.ndarray:
    """Contact points [m] of the given shape, each coordinate at most :data:`MAX_COORDINATE`."""
    points = as_array(value, shape, name)
    if points.shape == (3,):  # one point: plain floats are cheaper than NumPy's reductions
        if max(map(abs, points.tolist())) <= MAX_COORDINATE:
            return points
    if points.size and np.abs(points).max() > MAX_COORDINATE:
        index = tuple(int(i) for i in np.unravel_index(np.abs(points).argmax(), points.shape))
        raise InvalidInputError(
            f"{name}{list(index)} = {points[index]:.3g} m is farther than {MAX_COORDINATE:g} m from "
            "the object origin; express the points in metres in the object's frame"
        )
    return points


def check_nonnegative(value: object, name: str, unit: str = "") -> float:
    """Return a finite scalar >= 0 as float (``unit`` is named in the error, e.g. ``"[N]"``)."""
    number = float(as_array(value, (), name))
    if number < 0.0:
        suffix = f" {unit}" if unit else ""
        raise InvalidInputError(f"{name} must be >= 0{suffix}, got {number!r}")
    return number


def check_settings(value: object) -> SolverSettings:
    """A :class:`~pingrasp.SolverSettings` (``settings="fast"`` and dicts are refused)."""
    if not isinstance(value, SolverSettings):
        raise InvalidTypeError(
            "settings", "a pingrasp.SolverSettings (e.g. SolverSettings(max_iter=20_000))", value
        )
    return value
