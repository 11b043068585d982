"""The min-weight metric of FRoGGeR, and its gradient from the LP duals.

Li, Culbertson, Burdick and Ames (FRoGGeR, 2023; ``alberthli/frogger``, ``frogger/metrics.py``,
``min_weight_lp`` and ``min_weight_gradient``) score a grasp by the LP

.. math::

    \\ell^\\star(W) = \\max_{\\alpha, \\ell}\\ \\ell \\quad \\text{s.t.} \\quad W\\alpha = 0,\\quad
    \\mathbf 1^T\\alpha = 1,\\quad \\alpha \\ge \\ell\\mathbf 1,

the largest weight that every primitive wrench can carry in a convex combination that sums to zero
(:math:`\\alpha` free). :math:`\\ell^\\star > 0` exactly for force closure (it is pingrasp's closure
margin divided by the number of wrenches), it is at most 1/k, and unlike epsilon it is defined and
smooth almost everywhere, also for grasps that are not force closure, which makes it an objective
for gradient-based grasp synthesis.

**Gradient.** With :math:`m` the multipliers of the equality rows :math:`W\\alpha = 0` at the
optimum (HiGHS's marginals of :math:`\\min -\\ell`), a change dW moves the rows' right-hand side by
:math:`-dW\\alpha^\\star`, so :math:`d\\ell^\\star = m^T dW \\alpha^\\star` (sensitivity of an LP
with a unique, non-degenerate optimum). The primitive wrenches of contact i are
:math:`w_{ij} = [f_{ij};\\ s\\, p_i \\times f_{ij}]` with
:math:`f_{ij} = n_i + \\mu(\\cos\\theta_j\\, x_i + \\sin\\theta_j\\, y_i)` (the contact frame of
:func:`~pingrasp.tangent_basis`), hence, with :math:`m = [m_f; m_\\tau]`,

.. math::

    \\frac{\\partial \\ell^\\star}{\\partial p_i} = s \\sum_j \\alpha_{ij}\\, f_{ij} \\times m_\\tau,
    \\qquad
    \\frac{\\partial \\ell^\\star}{\\partial n_i} = (I - n_i n_i^T) \\sum_j \\alpha_{ij}\\,
    \\frac{\\partial f_{ij}}{\\partial n_i}^T (m_f + s\\, m_\\tau \\times p_i),

the second on the unit sphere (tangential), with the frame's Jacobian differentiated from Duff et
al.'s formulas. The torque scale s is held fixed (give a number or ``object_radius`` for a scale
that does not move with the contacts). The tests check both against central finite differences.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .._validation import as_array, as_unit_vectors, check_edge_count, check_friction
from ..core.scaling import TORQUE_SCALE_RULE, torque_scale_of
from ..errors import SolverError

__all__ = ["MinWeight", "min_weight"]


@dataclass(frozen=True, eq=False)
class MinWeight:
    """FRoGGeR's min-weight metric of a grasp and its gradient.

    Attributes:
        value: :math:`\\ell^\\star` [-] (> 0 exactly for force closure; at most 1/k).
        d_points: :math:`\\partial\\ell^\\star / \\partial p_i` (n, 3) [1/m].
        d_normals: the tangential gradient on the unit sphere of each normal (n, 3) [1/rad].
        alpha: the optimal weights, one per primitive wrench (k,) [-].
        torque_scale: the torque scale the wrenches were built with [1/m].
    """

    value: float
    d_points: np.ndarray
    d_normals: np.ndarray
    alpha: np.ndarray
    torque_scale: float


def _frame_jacobians(n: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The tangents x(n), y(n) of :func:`~pingrasp.tangent_basis` (its formula, without the
    re-projection below n_z = -1/2, which moves them by rounding only) and their Jacobians (3, 3)
    w.r.t. (n_x, n_y, n_z)."""
    nx, ny, nz = n
    s = 1.0 if nz > -1.0 else -1.0
    a = -1.0 / (s + nz)
    b = nx * ny * a
    da = np.array([0.0, 0.0, a * a])  # d a / d n
    db = np.array([ny * a, nx * a, 0.0]) + nx * ny * da
    x = np.array([1.0 + s * nx * nx * a, s * b, -s * nx])
    y = np.array([b, s + ny * ny * a, -ny])
    Jx = np.array([s * (np.array([2 * nx * a, 0.0, 0.0]) + nx * nx * da), s * db, [-s, 0.0, 0.0]])
    Jy = np.array([db, np.array([0.0, 2 * ny * a, 0.0]) + ny * ny * da, [0.0, -1.0, 0.0]])
    return x, y, Jx, Jy


def min_weight(
    points: npt.ArrayLike,
    inward_normals: npt.ArrayLike,
    *,
    mu: float,
    cone_edges: int = 4,
    torque_scale: float | str = TORQUE_SCALE_RULE,
    object_radius: float | None = None,
) -> MinWeight:
    """FRoGGeR's min-weight metric of one grasp of point contacts with friction, and its gradient.

    Args:
        points: contact points (n, 3) [m], object frame.
        inward_normals: unit inward normals (n, 3).
        mu: friction coefficient [-].
        cone_edges: edges of each pyramid (FRoGGeR's ``ns``, default 4 as there).
        torque_scale, object_radius: the torque-scale rule (:mod:`pingrasp.core.scaling`).

    Raises:
        SolverError: HiGHS did not solve the LP.
    """
    from scipy.optimize import linprog

    points = as_array(points, (None, 3), "points")
    normals = as_unit_vectors(
        as_array(inward_normals, points.shape, "inward_normals"), "inward_normals"
    )
    mu = check_friction(mu, "mu")
    k = check_edge_count(cone_edges)
    s = torque_scale_of(torque_scale, points, object_radius=object_radius)
    theta = 2 * np.pi * np.arange(k) / k
    frames = [_frame_jacobians(n) for n in normals]
    forces = np.array(
        [
            [n + mu * (np.cos(t) * x + np.sin(t) * y) for t in theta]
            for n, (x, y, _, _) in zip(normals, frames, strict=True)
        ]
    )
    torques = s * np.cross(points[:, None, :], forces)
    W = np.concatenate([forces, torques], axis=2).reshape(-1, 6).T  # (6, n k)
    m_total = W.shape[1]
    # Variables (alpha, l): minimise -l s.t. W alpha = 0, 1'alpha = 1, l - alpha <= 0, l <= 1.
    A_eq = np.vstack([np.hstack([W, np.zeros((6, 1))]), np.append(np.ones(m_total), 0.0)])
    A_ub = np.hstack([-np.eye(m_total), np.ones((m_total, 1))])
    cost = np.zeros(m_total + 1)
    cost[-1] = -1.0
    result = linprog(
        cost,
        A_ub=A_ub,
        b_ub=np.zeros(m_total),
        A_eq=A_eq,
        b_eq=np.append(np.zeros(6), 1.0),
        bounds=[(None, None)] * m_total + [(None, 1.0)],
        method="highs",
    )
    if result.status != 0:
        raise SolverError(
            "min-weight LP (HiGHS)", str(result.message), int(result.nit), np.nan, np.nan
        )
    alpha = result.x[:m_total]
    marginals = np.asarray(result.eqlin.marginals)[:6]
    m_f, m_t = marginals[:3], marginals[3:]
    weights = alpha.reshape(len(points), k)
    d_points = s * np.einsum("ij,ijk->ik", weights, np.cross(forces, m_t))
    d_normals = np.zeros_like(points)
    for i, (n, p, (_, _, Jx, Jy)) in enumerate(zip(normals, points, frames, strict=True)):
        target = m_f + s * np.cross(m_t, p)
        g = np.zeros(3)
        for j, t in enumerate(theta):
            D = np.eye(3) + mu * (np.cos(t) * Jx + np.sin(t) * Jy)  # d f_ij / d n_i
            g += weights[i, j] * (D.T @ target)
        d_normals[i] = g - (g @ n) * n
    return MinWeight(float(result.x[-1]), d_points, d_normals, alpha, s)
