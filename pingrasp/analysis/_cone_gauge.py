"""The exact-cone gauge by a barrier method and an active-set Newton polish (compiled).

The ray from the sections' mean centre :math:`\\bar c` through the origin leaves
:math:`P_1 = \\mathrm{conv} \\bigcup_i S_i` (:mod:`pingrasp.analysis.cones`) at
:math:`(1 - t^\\star) \\bar c`. By duality,

.. math::

    t^\\star - 1 = \\min_u \\max_k h_k(u) \\quad \\text{s.t.} \\quad \\bar c^T u = -1,

a second-order cone program in six unknowns: every section's support is
:math:`h_k(u) = a_k^T u + \\|B_k u\\|` (a point contact: :math:`a = M^T n`, :math:`B = \\mu (I - n
n^T) M` with :math:`M u = u_f + u_\\tau \\times p`; a soft finger is two such cones,
:math:`a = M^T n \\pm \\gamma [0; n]`, since :math:`|x| = \\max(x, -x)`). No tangent axes enter.

1. :func:`gauge_barrier`: the log barrier :math:`\\rho s - \\sum_k \\log((s - a_k^T u)^2 - \\|B_k
   u\\|^2)` on the plane :math:`\\bar c^T u = -1` (damped Newton, :math:`\\rho` times 20 until
   the barrier's gap :math:`2K / \\rho` is below ``tol``), which also estimates each cone's weight
   :math:`\\beta_k` (its share of the normal force).
2. :func:`polish`: Newton on the optimality conditions of the cones whose weight is not negligible,
   :math:`\\sum_k \\beta_k w_k(u) = (1 - t) \\bar c`, :math:`\\sum \\beta_k = 1`, :math:`h_k(u) = t - 1`,
   :math:`\\bar c^T u = -1`, with :math:`w_k(u) = \\nabla h_k(u)` the support point, a point of the
   section: a few steps from the barrier's answer reach rounding.

Both are only proposals: :mod:`pingrasp.analysis.cones` certifies the bracket in closed form (the
support of every section at u bounds :math:`t^\\star` above; the weights, non-negative, on exact
support points bound it below) and falls back on the expanding polytope when they do not meet.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..core._jit import run
from ..tolerances import (
    CONE_GAUGE_NEWTON_TOL,
    CONE_GAUGE_RESIDUAL,
    CONE_GAUGE_SINGULAR,
    CONE_GAUGE_STEP,
)

__all__ = ["INSIDE_RATIO", "cone_rows", "gauge_barrier", "polish", "tangents"]

#: Status codes of :func:`gauge_barrier` and :func:`polish` (their own decade, as every kernel
#: family's: see :mod:`pingrasp.analysis._simplex`).
OK, NOT_CONVERGED, SINGULAR = 40, 41, 42


def cone_rows(table: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The cones of a cone table (:func:`pingrasp.analysis.cones.cone_table`): a (K, 6), B (K, 3, 6),
    each cone's contact (K,) and the sign of its torsion (K,: +1 or -1 for a soft finger's two
    cones, 0 for a point contact)."""
    p, n, mu, gamma = table[:, :3], table[:, 3:6], table[:, 7], table[:, 8]
    count = len(table)
    # M = [I, -[p]x] (M u = u_f + u_tau x p), so M^T n = [n; p x n] and B = mu (I - n n^T) M.
    M = np.zeros((count, 3, 6))
    M[:, :, :3] = np.eye(3)
    M[:, 0, 4], M[:, 0, 5] = p[:, 2], -p[:, 1]
    M[:, 1, 3], M[:, 1, 5] = -p[:, 2], p[:, 0]
    M[:, 2, 3], M[:, 2, 4] = p[:, 1], -p[:, 0]
    P = np.eye(3) - n[:, :, None] * n[:, None, :]
    base = np.einsum("kri,kr->ki", M, n)
    Bs = mu[:, None, None] * np.einsum("kab,kbi->kai", P, M)
    soft = gamma > 0.0
    owner = np.repeat(np.arange(count), np.where(soft, 2, 1))
    signs = np.zeros(len(owner))
    first = np.r_[True, owner[1:] != owner[:-1]]
    signs[soft[owner]] = np.where(first[soft[owner]], 1.0, -1.0)
    A = base[owner].copy()
    A[:, 3:6] += (signs * gamma[owner])[:, None] * n[owner]
    return A, np.ascontiguousarray(Bs[owner]), owner, signs


@njit(cache=True)
def _cone_point(g, g0, H, h, k, xi, dx, step, x1):
    """Cone k at xi + step dx: returns (x0, x0^2 - |x1|^2) and writes x1 (3,)."""
    x0 = g0[k]
    for c in range(6):
        x0 += g[k, c] * (xi[c] + step * dx[c])
    D = x0 * x0
    for r in range(3):
        x1[r] = h[k, r]
        for c in range(6):
            x1[r] += H[k, r, c] * (xi[c] + step * dx[c])
        D -= x1[r] * x1[r]
    return x0, D


@njit(cache=True)
def _inside(g, g0, H, h, xi, dx, step):
    """Whether xi + step dx is strictly inside every cone."""
    x1 = np.zeros(3)
    for k in range(g.shape[0]):
        x0, D = _cone_point(g, g0, H, h, k, xi, dx, step, x1)
        if not (x0 > 0.0 and D > 0.0):
            return False
    return True


@njit(cache=True)
def _cholesky_solve(M, b, out):
    """Solve M out = b for a symmetric positive definite 6 x 6 M in place (False if not SPD)."""
    L = np.zeros((6, 6))
    for i in range(6):
        for j in range(i + 1):
            total = M[i, j]
            for k in range(j):
                total -= L[i, k] * L[j, k]
            if i == j:
                if not total > 0.0:
                    return False
                L[i, i] = np.sqrt(total)
            else:
                L[i, j] = total / L[j, j]
    for i in range(6):
        total = b[i]
        for k in range(i):
            total -= L[i, k] * out[k]
        out[i] = total / L[i, i]
    for i in range(5, -1, -1):
        total = out[i]
        for k in range(i + 1, 6):
            total -= L[k, i] * out[k]
        out[i] = total / L[i, i]
    return True


def gauge_barrier(
    A: np.ndarray, B: np.ndarray, middle: np.ndarray, tol: float, max_newton: int
) -> tuple[int, np.ndarray, float, np.ndarray, int]:
    """Minimise :math:`\\max_k h_k(u)` on :math:`\\bar c^T u = -1` by the log barrier (module
    docstring), with u = u0 + Z y on the plane.

    Returns:
        ``(status, u (6,), s, weights (K,), Newton steps)``: s approximates :math:`t^\\star - 1` from
        above; the weights are the barrier's estimate of each cone's normal force (they sum to 1 on
        the central path).
    """
    u0 = -middle / (middle @ middle)
    # An orthonormal basis Z of the plane's directions (c^T Z = 0): a Householder reflection maps
    # e_j to -+c/|c|; its other columns span the plane.
    v = middle / np.linalg.norm(middle)
    j = int(np.argmax(np.abs(v)))
    v[j] += 1.0 if v[j] >= 0.0 else -1.0
    v /= np.linalg.norm(v)
    Z = np.delete(np.eye(6) - 2.0 * np.outer(v, v), j, axis=1)
    # Affine maps of xi = (y, s): x0_k = g_k . xi + g0_k, x1_k = H_k xi + h_k.
    K = len(A)
    g = np.ones((K, 6))
    g[:, :5] = -(A @ Z)
    g0 = -(A @ u0)
    H = np.zeros((K, 3, 6))
    H[:, :, :5] = B @ Z
    h = B @ u0
    status, xi, weights, steps = run(_barrier, g, g0, H, h, tol, max_newton)
    return status, u0 + Z @ xi[:5], float(xi[5]), weights, steps


@njit(cache=True)
def _barrier(g, g0, H, h, tol, max_newton):
    """The Newton iterations of :func:`gauge_barrier` (scalar loops only: they compile in
    seconds): ``(status, xi, weights, steps)``."""
    K = g.shape[0]
    xi = np.zeros(6)
    start = -np.inf
    for k in range(K):
        value = -g0[k] + np.sqrt(h[k, 0] ** 2 + h[k, 1] ** 2 + h[k, 2] ** 2)
        if value > start:
            start = value
    xi[5] = start + 1.0
    theta = 2.0 * K
    rho = theta
    steps = 0
    status = NOT_CONVERGED
    grad = np.zeros(6)
    hess = np.zeros((6, 6))
    minus = np.zeros(6)
    dx = np.zeros(6)
    q = np.zeros(6)
    x1 = np.zeros(3)
    while steps < max_newton:
        centred = False
        while steps < max_newton:
            grad[:] = 0.0
            grad[5] = rho
            hess[:, :] = 0.0
            for k in range(K):
                x0, D = _cone_point(g, g0, H, h, k, xi, dx, 0.0, x1)
                # q = grad D / 2 = x0 g - H^T x1; grad(-log D) = -2 q / D;
                # hess(-log D) = 4 q q^T / D^2 - 2 (g g^T - H^T H) / D.
                for c in range(6):
                    q[c] = x0 * g[k, c]
                    for r in range(3):
                        q[c] -= H[k, r, c] * x1[r]
                    grad[c] -= 2.0 * q[c] / D
                for c in range(6):
                    for e in range(c + 1):
                        HtH = 0.0
                        for r in range(3):
                            HtH += H[k, r, c] * H[k, r, e]
                        value = 4.0 * q[c] * q[e] / (D * D) - 2.0 * (g[k, c] * g[k, e] - HtH) / D
                        hess[c, e] += value
            for c in range(6):
                for e in range(c):
                    hess[e, c] = hess[c, e]
                minus[c] = -grad[c]
            if not _cholesky_solve(hess, minus, dx):
                return SINGULAR, xi, np.zeros(K), steps
            decrement = 0.0
            for c in range(6):
                decrement -= grad[c] * dx[c]
            steps += 1
            if not decrement >= 0.0:
                return SINGULAR, xi, np.zeros(K), steps
            if decrement < CONE_GAUGE_NEWTON_TOL:
                centred = True
                break
            # The damped Newton step of a self-concordant function (no line search: its value
            # is rho s, too large to compare in floating point near the end): 1 / (1 + lambda),
            # the full step once lambda < 1/4, halved only where rounding leaves the cones.
            lam = np.sqrt(decrement)
            step = 1.0 if lam < 0.25 else 1.0 / (1.0 + lam)
            while not _inside(g, g0, H, h, xi, dx, step):
                step *= 0.5
                if step < CONE_GAUGE_STEP:
                    break
            if step < CONE_GAUGE_STEP:
                centred = True  # no step left in floating point
                break
            for c in range(6):
                xi[c] += step * dx[c]
        if not centred:
            break
        if theta / rho < tol:
            status = OK
            break
        rho *= 20.0
    weights = np.zeros(K)
    for k in range(K):
        x0, D = _cone_point(g, g0, H, h, k, xi, dx, 0.0, x1)
        weights[k] = 2.0 * x0 / (rho * D)
    return status, xi, weights, steps


@njit(cache=True)
def _support_point(A, B, k, u, w, Hk):
    """Into w and Hk: the support point :math:`w_k(u) = a_k + B_k^T B_k u / |B_k u|` and the
    Hessian of :math:`h_k`; returns :math:`(h_k(u), |B_k u|)` (zero where h_k has a kink: the
    support set is then a whole disc)."""
    Bu = np.zeros(3)
    for r in range(3):
        for c in range(6):
            Bu[r] += B[k, r, c] * u[c]
    length = np.sqrt(Bu[0] ** 2 + Bu[1] ** 2 + Bu[2] ** 2)
    value = length
    for c in range(6):
        w[c] = A[k, c]
        value += A[k, c] * u[c]
    Hk[:, :] = 0.0
    if length > 0.0:
        Bt = np.zeros(6)  # B^T t, t = Bu / |Bu|
        for c in range(6):
            for r in range(3):
                Bt[c] += B[k, r, c] * Bu[r] / length
            w[c] += Bt[c]
        for c in range(6):
            for e in range(6):
                BB = 0.0
                for r in range(3):
                    BB += B[k, r, c] * B[k, r, e]
                Hk[c, e] = (BB - Bt[c] * Bt[e]) / length
    return value, length


@njit(cache=True)
def tangents(n: np.ndarray) -> np.ndarray:
    """Two orthonormal vectors normal to n (3, 2): coordinates of a disc, never an output."""
    j = 0
    for c in range(1, 3):
        if abs(n[c]) < abs(n[j]):
            j = c
    x = np.zeros(3)
    x[j] = 1.0
    along = n[j]
    for c in range(3):
        x[c] -= along * n[c]
    length = np.sqrt(x[0] ** 2 + x[1] ** 2 + x[2] ** 2)
    T = np.zeros((3, 2))
    for c in range(3):
        T[c, 0] = x[c] / length
    T[0, 1] = n[1] * T[2, 0] - n[2] * T[1, 0]
    T[1, 1] = n[2] * T[0, 0] - n[0] * T[2, 0]
    T[2, 1] = n[0] * T[1, 0] - n[1] * T[0, 0]
    return T


@njit(cache=True)
def _solve(J, F, d):
    """Into d, a solution of J d = -F by Gaussian elimination with complete pivoting; directions
    the (near) singular J leaves free are set to zero (a basic solution, which Newton's method on
    a consistent rank-deficient system follows as well as the least-norm one). False if the
    result is not finite."""
    n = J.shape[0]
    M = J.copy()
    r = -F.copy()
    columns = np.arange(n)
    largest = 0.0
    for i in range(n):
        for j in range(n):
            largest = max(largest, abs(M[i, j]))
    rank = n
    for k in range(n):
        pi, pj, best = k, k, 0.0
        for i in range(k, n):
            for j in range(k, n):
                if abs(M[i, j]) > best:
                    pi, pj, best = i, j, abs(M[i, j])
        if not best > CONE_GAUGE_SINGULAR * largest:
            rank = k
            break
        for j in range(n):
            M[k, j], M[pi, j] = M[pi, j], M[k, j]
        r[k], r[pi] = r[pi], r[k]
        for i in range(n):
            M[i, k], M[i, pj] = M[i, pj], M[i, k]
        columns[k], columns[pj] = columns[pj], columns[k]
        for i in range(k + 1, n):
            factor = M[i, k] / M[k, k]
            if factor != 0.0:
                for j in range(k, n):
                    M[i, j] -= factor * M[k, j]
                r[i] -= factor * r[k]
    y = np.zeros(n)
    for k in range(rank - 1, -1, -1):
        total = r[k]
        for j in range(k + 1, rank):
            total -= M[k, j] * y[j]
        y[k] = total / M[k, k]
    for k in range(n):
        d[columns[k]] = y[k]
        if not np.isfinite(y[k]):
            return False
    return True


#: A cone's tangential share :math:`\|B_k u\| / (s - a_k^T u)` below which its force is taken to be
#: strictly inside the friction cone (the whole disc in the face) [-].
INSIDE_RATIO = 0.9999


@njit(cache=True)
def polish(
    A: np.ndarray,
    B: np.ndarray,
    normals: np.ndarray,
    owner: np.ndarray,
    middle: np.ndarray,
    active: np.ndarray,
    u: np.ndarray,
    beta: np.ndarray,
    t: float,
    iterations: int,
) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """Newton on the optimality conditions of the active cones (module docstring).

    A cone whose force is at its friction limit has the support point :math:`w_k(u)` (smooth in
    u); one whose force is strictly inside (a whole disc in the face) has :math:`B_k u = 0` and
    the point :math:`a_k + \\tilde B_k^T \\phi_k / \\beta_k` of its disc, with
    :math:`\\tilde B_k = T_k^T B_k` in two coordinates of the disc and
    :math:`\\|\\phi_k\\| \\le \\beta_k`. At a ridge of the boundary (a face of few cones, as where the
    origin first touches it) the optimal u is not unique and the system is singular: the step
    is then a basic solution of it.

    Args:
        normals: each cone's contact normal (K, 3).
        owner: each cone's contact (K,). A soft finger's two cones, both active with the force
            inside, share one disc point (its phi is the first cone's).
        active: indices of the cones kept (m,).
        u, beta (m,), t: the starting point (the barrier's answer).

    Returns:
        ``(status, u, beta, phi (m, 2), inside (m,), t)``: phi in the coordinates
        :func:`tangents` gives, zero for a cone at its limit; SINGULAR where a support point has
        a kink or a step is not finite, NOT_CONVERGED where the residual did not reach rounding.
    """
    m = active.shape[0]
    s = t - 1.0
    inside = np.zeros(m, dtype=np.bool_)
    shared = np.zeros(m, dtype=np.bool_)
    Bt = np.zeros((m, 2, 6))
    phi = np.zeros((m, 2))
    u = u.copy()
    beta = beta.copy()
    size = 8
    for j in range(m):
        k = active[j]
        Bu = np.zeros(3)
        x0 = s
        frictional = False
        for c in range(6):
            x0 -= A[k, c] * u[c]
            for r in range(3):
                Bu[r] += B[k, r, c] * u[c]
                frictional = frictional or B[k, r, c] != 0.0
        length = np.sqrt(Bu[0] ** 2 + Bu[1] ** 2 + Bu[2] ** 2)
        if frictional and not length >= INSIDE_RATIO * x0:
            inside[j] = True
            if j > 0 and inside[j - 1] and owner[active[j - 1]] == owner[k]:
                shared[j] = True
                size += 1
                continue
            T = tangents(normals[k])
            for a in range(2):
                for c in range(6):
                    for r in range(3):
                        Bt[j, a, c] += T[r, a] * B[k, r, c]
                for r in range(3):
                    phi[j, a] += beta[j] * T[r, a] * Bu[r] / x0
            size += 3
        else:
            size += 1
    J = np.zeros((size, size))
    F = np.zeros(size)
    d = np.zeros(size)
    w = np.zeros(6)
    Hk = np.zeros((6, 6))
    for _ in range(iterations):
        J[:, :] = 0.0
        F[:] = 0.0
        # Rows: 0-5 the balance, 6 the total weight, then each cone's (1 or 3), the plane last.
        # Columns: u (0-5), each cone's beta (and phi) at the same offset as its rows, t, s.
        for c in range(6):
            F[c] = -(1.0 - t) * middle[c]
            J[c, size - 2] = middle[c]
            F[size - 1] += middle[c] * u[c]
            J[size - 1, c] = middle[c]
        F[size - 1] += 1.0
        F[6] = -1.0
        offset = 0
        for j in range(m):
            k = active[j]
            col, row = 6 + offset, 7 + offset
            J[6, col] = 1.0
            F[6] += beta[j]
            J[row, size - 1] = -1.0
            if inside[j]:  # a point of the disc (or the first cone's, when shared)
                F[row] = -s
                for c in range(6):
                    F[c] += beta[j] * A[k, c]
                    J[c, col] = A[k, c]
                    F[row] += A[k, c] * u[c]
                    J[row, c] = A[k, c]
                if shared[j]:
                    offset += 1
                    continue
                for a in range(2):
                    for c in range(6):
                        F[c] += Bt[j, a, c] * phi[j, a]
                        J[c, col + 1 + a] = Bt[j, a, c]
                        F[row + 1 + a] += Bt[j, a, c] * u[c]
                        J[row + 1 + a, c] = Bt[j, a, c]
                offset += 3
            else:
                value, length = _support_point(A, B, k, u, w, Hk)
                if length == 0.0 and B[k].any():
                    return SINGULAR, u, beta, phi, inside, t
                F[row] = value - s
                for c in range(6):
                    F[c] += beta[j] * w[c]
                    J[c, col] = w[c]
                    J[row, c] = w[c]
                    for e in range(6):
                        J[c, e] += beta[j] * Hk[c, e]
                offset += 1
        residual = 0.0
        for i in range(size):
            residual = max(residual, abs(F[i]))
        if residual < CONE_GAUGE_RESIDUAL:
            return OK, u, beta, phi, inside, t
        if not _solve(J, F, d):
            return SINGULAR, u, beta, phi, inside, t
        for c in range(6):
            u[c] += d[c]
        offset = 0
        for j in range(m):
            beta[j] += d[6 + offset]
            if inside[j] and not shared[j]:
                phi[j, 0] += d[7 + offset]
                phi[j, 1] += d[8 + offset]
                offset += 3
            else:
                offset += 1
        t += d[size - 2]
        s += d[size - 1]
    return NOT_CONVERGED, u, beta, phi, inside, t
