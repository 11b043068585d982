"""Conditioning of wrench-space problems: one invertible linear map, owned here and evaluated by
one routine, :func:`pingrasp.core._compiled.condition_into` (the compiled kernels call it inside
their loops; :func:`condition` gives it NumPy arrays).

Before any solve, the wrenches of a grasp are mapped by

.. math::

    T = \\begin{bmatrix} I & 0 \\\\ -s\\,\\hat c & s I \\end{bmatrix}, \\qquad
    T \\begin{bmatrix} f \\\\ \\tau \\end{bmatrix} =
    \\begin{bmatrix} f \\\\ s\\,(\\tau - c \\times f) \\end{bmatrix},

that is, torques are taken about the centroid c of the contact points and multiplied by
:math:`s = 1 / \\max_i \\|p_i - c\\|_\\infty` [1/m]. Forces and torques then have the same size
whatever the unit of length and wherever the grasp sits relative to the object origin (a 5 cm grasp
1 km from the origin is as well conditioned as one at the origin; lengths are measured in the max
norm, so no square under- or overflows). T is invertible, so verdicts, margins and feasibility do not
change; a dual vector (a separating or certificate wrench direction) u of the mapped problem is
:math:`T^T u` in the original coordinates, since :math:`(T w)^T u = w^T (T^T u)`.

Planar wrenches :math:`(f_x, f_y, \\tau_z)` use the planar version,
:math:`\\tau_z' = s\\,(\\tau_z - c_x f_y + c_y f_x)`.
"""

from __future__ import annotations

import functools
import math
from types import ModuleType

import numpy as np

__all__ = ["condition", "condition_dual", "conditioning"]


def conditioning(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centroid c (..., 3) [m] and scale s (...) [1/m] of contact points (..., n, 3).

    ``s = 1`` where every point coincides with the centroid (a single point, or a repeated one).
    """
    points = np.asarray(points, dtype=np.float64)
    if points.ndim == 2 and 0 < len(points) <= 16:  # one small grasp: plain floats
        rows = points.tolist()
        n = len(rows)
        # The same sums in the same order as NumPy's mean over so few rows.
        cx = sum(r[0] for r in rows) / n
        cy = sum(r[1] for r in rows) / n
        cz = sum(r[2] for r in rows) / n
        spread = max(max(abs(x - cx), abs(y - cy), abs(z - cz)) for x, y, z in rows)
        value = 1.0 / spread if spread > 0.0 else 1.0
        return np.array([cx, cy, cz]), np.array(value if math.isfinite(value) else 1.0)
    if points.shape[-2] == 0:
        return np.zeros((*points.shape[:-2], 3)), np.ones(points.shape[:-2])
    centre = points.mean(axis=-2)
    spread = np.abs(points - centre[..., None, :]).max(axis=(-2, -1))
    with np.errstate(divide="ignore", over="ignore"):
        scale = np.where(spread > 0.0, 1.0 / np.where(spread > 0.0, spread, 1.0), 1.0)
    return centre, np.where(np.isfinite(scale), scale, 1.0)


@functools.cache
def _compiled() -> ModuleType:
    """pingrasp.core._compiled, imported when first used (numba loads with it)."""
    from . import _compiled as module

    return module


def condition(
    wrenches: np.ndarray, centre: np.ndarray, scale: np.ndarray | float, planar: bool
) -> np.ndarray:
    """:math:`T w` for wrenches (..., d, k) (or (..., d)), with c (..., 3) and s (...), by the one
    routine that evaluates T, :func:`pingrasp.core._compiled.condition_into` (a new array)."""
    from ._jit import run

    W = np.asarray(wrenches, dtype=np.float64)
    kernel = _compiled()
    if W.ndim == 1 and np.ndim(centre) == 1:  # one wrench (a single call's microseconds)
        out = np.empty((W.shape[0], 1))
        run(
            kernel.condition_into,
            W[:, None],
            np.asarray(centre, dtype=np.float64),
            float(scale),
            out,
        )
        return out[:, 0]
    vector = W.ndim == np.ndim(centre)
    if vector:
        W = W[..., None]
    lead, (d, k) = W.shape[:-2], W.shape[-2:]
    if d != (3 if planar else 6):
        raise ValueError(f"{'planar' if planar else 'spatial'} wrenches have 3 or 6 rows, not {d}")
    centres = np.broadcast_to(np.asarray(centre, dtype=np.float64), (*lead, 3)).reshape(-1, 3)
    scales = np.broadcast_to(np.asarray(scale, dtype=np.float64), lead).reshape(-1)
    out = run(
        kernel.condition_sets,
        np.ascontiguousarray(W.reshape(-1, d, k)),
        np.ascontiguousarray(centres),
        np.ascontiguousarray(scales),
        work=len(scales),
    ).reshape(W.shape)
    return out[..., 0] if vector else out


def condition_dual(
    u: np.ndarray, centre: np.ndarray, scale: np.ndarray | float, planar: bool
) -> np.ndarray:
    """:math:`T^T u` for dual vectors u (..., d): ``[u_f + s (c x u_t); s u_t]`` (spatial)."""
    u = np.array(u, dtype=np.float64)
    scale = np.asarray(scale, dtype=np.float64)
    if planar:
        cx, cy = centre[..., 0], centre[..., 1]
        t = u[..., 2] * scale
        u[..., 0] += cy * t
        u[..., 1] -= cx * t
        u[..., 2] = t
        return u
    t = u[..., 3:] * scale[..., None]
    u[..., :3] += np.cross(centre, t)
    u[..., 3:] = t
    return u
