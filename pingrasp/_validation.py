"""Input checks shared by the modules: each turns bad input into a pingrasp error.

These run on every public entry point, so they are written to be cheap: one ``np.asarray``, one
shape comparison, one ``np.isfinite`` over the array.
"""

from __future__ import annotations

import math
from numbers import Real

import numpy as np
import pinocchio as pin

from .errors import (
    InvalidFrictionError,
    InvalidInputError,
    InvalidNormalError,
    InvalidPoseError,
    InvalidTypeError,
    NonFiniteError,
    ShapeError,
)

#: Tolerance on :math:`\|R^T R - I\|_\infty` and :math:`|\det R - 1|` for a placement's rotation.
ROTATION_TOL = 1e-6

#: Tolerance on :math:`|\|n\| - 1|` for a unit normal.
UNIT_NORMAL_TOL = 1e-6


def as_float_array(value: object, name: str) -> np.ndarray:
    """Convert to a float64 array, raising a pingrasp error when that is impossible."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidTypeError(name, "an array of real numbers", value) from exc
    return array


def check_finite(array: np.ndarray, name: str) -> np.ndarray:
    """Raise :class:`NonFiniteError` if ``array`` holds NaN or inf."""
    finite = np.isfinite(array)
    if not finite.all():
        raise NonFiniteError(name, np.argwhere(~finite)[:5])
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


def check_friction(value: object, name: str) -> float:
    """Return a friction coefficient as float after checking it is finite and >= 0."""
    if isinstance(value, bool) or not isinstance(value, Real):
        raise InvalidFrictionError(name, value)
    value = float(value)
    if not math.isfinite(value) or value < 0.0:
        raise InvalidFrictionError(name, value)
    return value


def check_se3(value: object, name: str) -> pin.SE3:
    """Check that ``value`` is a ``pin.SE3`` with a finite, proper rotation; return a copy."""
    if not isinstance(value, pin.SE3):
        raise InvalidTypeError(name, "a pinocchio.SE3 placement", value)
    rotation = value.rotation
    check_finite(rotation, f"{name}.rotation")
    check_finite(value.translation, f"{name}.translation")
    orthogonality = float(np.abs(rotation.T @ rotation - np.eye(3)).max())
    determinant = float(np.linalg.det(rotation))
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


def check_edge_count(value: object, name: str = "cone_edges") -> int:
    """Return an integer number of pyramid edges >= 3."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 3:
        raise InvalidInputError(
            f"{name} must be an integer >= 3 (edges of a friction pyramid), got {value!r}"
        )
    return int(value)


def check_nonnegative(value: object, name: str, unit: str = "") -> float:
    """Return a finite scalar >= 0 as float (``unit`` is named in the error, e.g. ``"[N]"``)."""
    number = float(as_array(value, (), name))
    if number < 0.0:
        suffix = f" {unit}" if unit else ""
        raise InvalidInputError(f"{name} must be >= 0{suffix}, got {number!r}")
    return number
