"""Compiled grasp maps (numba, internal): the batch grasp maps of the common case in one pass.

:func:`~pingrasp.core.grasp.batch_grasp_map` builds G from points and normals with array
operations; for one contact model and frames from :func:`~pingrasp.core.contact.tangent_basis`
(no x-axis hints) this kernel evaluates the same formulas in the same order, without the
(B, n, 3, 3) temporaries (about 8x faster for thousands of grasps). The numbers agree to
rounding, not bit for bit (the compiled products may be fused into multiply-adds); the tests
compare the two to 1e-14.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._jit import run

__all__ = ["condition_into", "condition_sets", "tangent_grasp_maps"]


@njit(cache=True)
def _fill(points, normals, columns, G):
    B, n, _ = points.shape
    k = columns.shape[0]
    R = np.empty((3, 3))
    for b in range(B):
        for i in range(n):
            nx, ny, nz = normals[b, i, 0], normals[b, i, 1], normals[b, i, 2]
            # tangent_basis (Duff et al.'s positive branch, seam at -e_z): columns x, y, n.
            sign = 1.0 if nz > -1.0 else -1.0
            a = -1.0 / (sign + nz)
            t = nx * ny * a
            R[0, 0], R[1, 0], R[2, 0] = 1.0 + sign * nx * nx * a, sign * t, -sign * nx
            R[0, 1], R[1, 1], R[2, 1] = t, sign + ny * ny * a, -ny
            R[0, 2], R[1, 2], R[2, 2] = nx, ny, nz
            if nz < -0.5:  # x onto the tangent plane once more, y = n x x
                dot = R[0, 0] * nx + R[1, 0] * ny + R[2, 0] * nz
                x0, x1, x2 = R[0, 0] - dot * nx, R[1, 0] - dot * ny, R[2, 0] - dot * nz
                length = np.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
                x0, x1, x2 = x0 / length, x1 / length, x2 / length
                R[0, 0], R[1, 0], R[2, 0] = x0, x1, x2
                R[0, 1], R[1, 1], R[2, 1] = ny * x2 - nz * x1, nz * x0 - nx * x2, nx * x1 - ny * x0
            px, py, pz = points[b, i, 0], points[b, i, 1], points[b, i, 2]
            for c in range(k):
                col = columns[c]
                j = i * k + c
                if col < 3:
                    rx, ry, rz = R[0, col], R[1, col], R[2, col]
                    G[b, 0, j], G[b, 1, j], G[b, 2, j] = rx, ry, rz
                    G[b, 3, j] = py * rz - pz * ry
                    G[b, 4, j] = pz * rx - px * rz
                    G[b, 5, j] = px * ry - py * rx
                else:
                    G[b, 0, j], G[b, 1, j], G[b, 2, j] = 0.0, 0.0, 0.0
                    c3 = col - 3
                    G[b, 3, j], G[b, 4, j], G[b, 5, j] = R[0, c3], R[1, c3], R[2, c3]


def tangent_grasp_maps(
    points: np.ndarray, normals: np.ndarray, columns: tuple[int, ...]
) -> np.ndarray:
    """Grasp maps (B, 6, n * len(columns)) of contacts with one model (its wrench-basis rows
    ``columns``) and tangent-basis frames, from checked points and unit normals (B, n, 3)."""
    points = np.ascontiguousarray(points, dtype=np.float64)
    normals = np.ascontiguousarray(normals, dtype=np.float64)
    B, n, _ = points.shape
    G = np.empty((B, 6, n * len(columns)))
    run(_fill, points, normals, np.array(columns, dtype=np.int64), G, work=B)
    return G


@njit(cache=True)
def condition_into(raw, centre, scale, out):
    """The conditioning map T of :mod:`pingrasp.core._wrench`, the one routine that evaluates it:
    ``out = T raw`` for one wrench set raw (d, k), spatial (d = 6: torques about ``centre`` (3,)
    times ``scale``) or planar (d = 3: :math:`\tau_z' = s (\tau_z - c_x f_y + c_y f_x)`).
    ``out`` may be ``raw`` itself."""
    d, k = raw.shape
    cx, cy, cz = centre[0], centre[1], centre[2]
    for j in range(k):
        if d == 6:
            fx, fy, fz = raw[0, j], raw[1, j], raw[2, j]
            tx, ty, tz = raw[3, j], raw[4, j], raw[5, j]
            out[0, j], out[1, j], out[2, j] = fx, fy, fz
            out[3, j] = scale * (tx - (cy * fz - cz * fy))
            out[4, j] = scale * (ty - (cz * fx - cx * fz))
            out[5, j] = scale * (tz - (cx * fy - cy * fx))
        else:
            fx, fy, tz = raw[0, j], raw[1, j], raw[2, j]
            out[0, j], out[1, j] = fx, fy
            out[2, j] = scale * (tz - (cx * fy - cy * fx))


@njit(cache=True)
def condition_sets(raw, centre, scale):
    """:func:`condition_into` of wrench sets raw (B, d, k) with centres (B, 3) and scales (B,)."""
    out = np.empty_like(raw)
    for b in range(raw.shape[0]):
        condition_into(raw[b], centre[b], scale[b], out[b])
    return out
