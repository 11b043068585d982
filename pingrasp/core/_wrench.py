"""Conditioning of wrench-space problems: one invertible linear map, owned here.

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

import math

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


def _shift(centre: np.ndarray, planar: bool, forces: np.ndarray) -> np.ndarray:
    """:math:`c \\times f` (spatial) or its z component (planar), for forces (..., 3|2, k)."""
    if planar:
        cx, cy = centre[..., 0, None], centre[..., 1, None]
        return cx * forces[..., 1, :] - cy * forces[..., 0, :]
    cx, cy, cz = centre[..., 0, None], centre[..., 1, None], centre[..., 2, None]
    fx, fy, fz = forces[..., 0, :], forces[..., 1, :], forces[..., 2, :]
    return np.stack([cy * fz - cz * fy, cz * fx - cx * fz, cx * fy - cy * fx], axis=-2)


def condition(
    wrenches: np.ndarray, centre: np.ndarray, scale: np.ndarray | float, planar: bool
) -> np.ndarray:
    """:math:`T w` for wrenches (..., d, k) (or (..., d)), with c (..., 3) and s (...)."""
    if wrenches.ndim == 1 and np.ndim(centre) == 1:  # one wrench: plain floats, 5x faster
        return _condition_one(wrenches, centre, float(scale), planar)
    vector = wrenches.ndim == np.ndim(centre)
    W = np.array(wrenches[..., None] if vector else wrenches, dtype=np.float64)
    scale = np.asarray(scale, dtype=np.float64)[..., None]
    if planar:
        W[..., 2, :] = scale * (W[..., 2, :] - _shift(centre, True, W[..., :2, :]))
    else:
        W[..., 3:, :] = scale[..., None] * (W[..., 3:, :] - _shift(centre, False, W[..., :3, :]))
    return W[..., 0] if vector else W


def _condition_one(w: np.ndarray, centre: np.ndarray, scale: float, planar: bool) -> np.ndarray:
    """:func:`condition` of one wrench (d,), the same formulas on floats."""
    cx, cy, cz = centre.tolist()
    if planar:
        fx, fy, tz = w.tolist()
        return np.array([fx, fy, scale * (tz - (cx * fy - cy * fx))])
    fx, fy, fz, tx, ty, tz = w.tolist()
    return np.array(
        [
            fx,
            fy,
            fz,
            scale * (tx - (cy * fz - cz * fy)),
            scale * (ty - (cz * fx - cx * fz)),
            scale * (tz - (cx * fy - cy * fx)),
        ]
    )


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
