"""The torque-scale rule: one number [1/m] that makes forces and torques commensurable.

Every metric that mixes forces [N] and torques [N m] (Ferrari-Canny epsilon, the singular values of
G, the volume of the grasp wrench space, robust quality) multiplies the torque rows of the wrenches by
a torque scale s [1/m] before measuring: a torque :math:`\\tau` then counts as the force
:math:`s\\tau` at the lever arm 1/s. The metrics change with s (epsilon by up to the factor
between two scales), so they are comparable only at the same s. This module owns the rule; every
function that takes ``torque_scale`` resolves it here:

- a number s > 0 [1/m]: used as given;
- an array of one s per grasp (batch functions), each > 0;
- ``"object"`` (the default everywhere): :math:`s = 1 / r` with r the radius of the object's bounding
  sphere about its frame origin [m], when the object is known (``object_radius=``, which the scene
  functions and ``pingrasp analyze`` pass from :attr:`pingrasp.Scene.object_radius`); otherwise
  :math:`s = 1 / \\max_i \\|p_i\\|`, the largest distance of a contact of *that grasp* from the object
  origin. With an object, every grasp of it is measured at one scale; without one, each grasp is
  measured at its own (give ``object_radius`` or a number to compare grasps of one object).

The value used is reported in every result (``EpsilonResult.torque_scale``,
``GraspScores.torque_scale``). The closure verdict and margin need no scale: they are invariant under
any invertible linear map of wrench space (:mod:`pingrasp.core._wrench` conditions the solves with a
map of its own, which changes no result).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .._validation import as_float_array, check_positive
from ..errors import InvalidInputError, ShapeError

__all__ = [
    "TORQUE_SCALE_RULE",
    "grasp_radius",
    "object_torque_scale",
    "torque_scale_of",
    "torque_scales",
]

#: The named rule accepted for ``torque_scale``.
TORQUE_SCALE_RULE = "object"


def grasp_radius(points: npt.ArrayLike) -> np.ndarray:
    """:math:`\\max_i \\|p_i\\|` of each grasp's contact points (..., n, 3) [m], shape (...)."""
    points = np.asarray(points, dtype=np.float64)
    if points.shape[-2] == 0:
        return np.zeros(points.shape[:-2])
    return np.linalg.norm(points, axis=-1).max(axis=-1)


def object_torque_scale(object_radius: float) -> float:
    """The rule with the object known: ``1 / object_radius`` [1/m] (radius [m], > 0)."""
    return 1.0 / check_positive(object_radius, "object_radius", "[m]")


def torque_scales(
    torque_scale: float | np.ndarray | str,
    points: npt.ArrayLike,
    *,
    object_radius: float | None = None,
) -> np.ndarray:
    """The torque scale of each grasp of a batch, by the rule of this module.

    Args:
        torque_scale: a number [1/m], one number per grasp (B,) [1/m], or ``"object"``.
        points: contact points of the grasps (B, n, 3) [m].
        object_radius: the object's bounding-sphere radius about its origin [m], if known.

    Returns:
        The scales (B,) [1/m].

    Raises:
        InvalidInputError: a scale that is not a positive number, an unknown rule, or, under
            ``"object"`` with no object, a grasp whose contacts are all at the object origin.
        ShapeError: an array of scales that is not one per grasp.
    """
    points = np.asarray(points, dtype=np.float64)
    num = points.shape[0]
    if isinstance(torque_scale, str):
        if torque_scale != TORQUE_SCALE_RULE:
            raise InvalidInputError(
                f"torque_scale must be a positive number [1/m], one per grasp, or "
                f"{TORQUE_SCALE_RULE!r}, got {torque_scale!r}"
            )
        if object_radius is not None:
            return np.full(num, object_torque_scale(object_radius))
        radii = grasp_radius(points)
        at_origin = np.flatnonzero(radii == 0.0)
        if len(at_origin):
            raise InvalidInputError(
                f"grasp {int(at_origin[0])} has every contact at the object origin, so the "
                "'object' torque scale (1 / max |p|) does not exist; pass object_radius [m] or "
                "torque_scale [1/m]"
            )
        with np.errstate(over="ignore"):
            return 1.0 / radii
    if np.ndim(torque_scale) == 0:
        return np.full(num, check_positive(torque_scale, "torque_scale", "[1/m]"))
    scales = as_float_array(torque_scale, "torque_scale")
    if scales.shape != (num,):
        raise ShapeError("torque_scale", f"a number or ({num},) (one per grasp)", scales.shape)
    bad = np.flatnonzero(~(np.isfinite(scales) & (scales > 0)))
    if len(bad):
        raise InvalidInputError(
            f"torque_scale must be positive and finite [1/m]; grasp {int(bad[0])} has "
            f"{scales[bad[0]]!r}"
        )
    return scales


def torque_scale_of(
    torque_scale: float | str, points: npt.ArrayLike, *, object_radius: float | None = None
) -> float:
    """:func:`torque_scales` for one grasp (points (n, 3) [m]): the scale [1/m]."""
    if not isinstance(torque_scale, str) and np.ndim(torque_scale) != 0:
        raise InvalidInputError(
            f"torque_scale of one grasp must be a number [1/m] or {TORQUE_SCALE_RULE!r}"
        )
    points = np.asarray(points, dtype=np.float64)
    return float(torque_scales(torque_scale, points[None], object_radius=object_radius)[0])
