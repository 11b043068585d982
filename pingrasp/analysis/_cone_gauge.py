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

__all__ = ["INSIDE_RATIO", "cone_rows", "gauge_barrier", "polish", "tangents"]

#: Status codes of :func:`gauge_barrier` and :func:`polish`.
OK, NOT_CONVERGED, SINGULAR = 0, 1, 2


@njit(cache=True)
def cone_rows(table: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The cones of a cone table (:func:`pingrasp.analysis.cones.cone_table`): a (K, 6), B (K, 3, 6),
    each cone's contact (K,) and the sign of its torsion (K,: +1 or -1 for a soft finger's two
    cones, 0 for a point contact)."""
    n = table.shape[0]
    count = 0
    for i in range(n):
        count += 2 if table[i, 8] > 0.0 else 1
    A = np.zeros((count, 6))
    B = np.zeros((count, 3, 6))
    owner = np.zeros(count, dtype=np.int64)
    signs = np.zeros(count)
    k = 0
    for i in range(n):
        p = table[i, 0:3]
        nrm = table[i, 3:6]
        mu = table[i, 7]
        gamma = table[i, 8]
        # M = [I, -[p]x]: M u = u_f + u_tau x p; M^T n = [n; p x n].
        M = np.zeros((3, 6))
        for r in range(3):
            M[r, r] = 1.0
        M[0, 4], M[0, 5] = p[2], -p[1]
        M[1, 3], M[1, 5] = -p[2], p[0]
        M[2, 3], M[2, 4] = p[1], -p[0]
        P = np.eye(3) - np.outer(nrm, nrm)
        PM = mu * (P @ M)
        base = M.T @ nrm
        for side in range(2 if gamma > 0.0 else 1):
            sign = 0.0 if gamma == 0.0 else 1.0 - 2.0 * side
            A[k] = base
            A[k, 3:6] += sign * gamma * nrm
            B[k] = PM
            owner[k] = i
            signs[k] = sign
            k += 1
    return A, B, owner, signs


@njit(cache=True)
def _inside(g, g0, H, h, xi, dx, step):
    """Whether xi + step dx is strictly inside every cone."""
    for k in range(g.shape[0]):
        x0 = g0[k]
        for c in range(6):
            x0 += g[k, c] * (xi[c] + step * dx[c])
        if not x0 > 0.0:
            return False
        D = x0 * x0
        for r in range(3):
            x1 = h[k, r]
            for c in range(6):
                x1 += H[k, r, c] * (xi[c] + step * dx[c])
            D -= x1 * x1
        if not D > 0.0:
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


@njit(cache=True)
def gauge_barrier(
    A: np.ndarray, B: np.ndarray, middle: np.ndarray, tol: float, max_newton: int
) -> tuple[int, np.ndarray, float, np.ndarray, int]:
    """Minimise :math:`\\max_k h_k(u)` on :math:`\\bar c^T u = -1` by the log barrier (module docstring).

    Returns:
        ``(status, u (6,), s, weights (K,), Newton steps)``: s approximates :math:`t^\\star - 1` from
        above; the weights are the barrier's estimate of each cone's normal force (they sum to 1 on
        the central path).
    """
    K = A.shape[0]
    c2 = middle @ middle
    u0 = -middle / c2
    # An orthonormal basis Z of the plane's directions (c^T Z = 0), from a Householder reflection.
    norm_c = np.sqrt(c2)
    v = middle / norm_c
    j = np.argmax(np.abs(v))
    v[j] += 1.0 if v[j] >= 0.0 else -1.0
    v /= np.sqrt(v @ v)
    Q = np.eye(6) - 2.0 * np.outer(v, v)  # Q e_j is -+c/|c|; the other columns span the plane
    Z = np.zeros((6, 5))
    col = 0
    for c in range(6):
        if c != j:
            Z[:, col] = Q[:, c]
            col += 1
    # Affine maps of xi = (y, s): x0_k = g_k . xi + g0_k, x1_k = H_k xi + h_k, u = u0 + Z y.
    g = np.zeros((K, 6))
    g0 = np.zeros(K)
    H = np.zeros((K, 3, 6))
    h = np.zeros((K, 3))
    for k in range(K):
        g[k, :5] = -(A[k] @ Z)
        g[k, 5] = 1.0
        g0[k] = -(A[k] @ u0)
        H[k, :, :5] = B[k] @ Z
        h[k] = B[k] @ u0
    xi = np.zeros(6)
    start = -np.inf
    for k in range(K):
        value = -g0[k] + np.sqrt(h[k] @ h[k])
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
                x0 = g0[k]
                for c in range(6):
                    x0 += g[k, c] * xi[c]
                D = x0 * x0
                for r in range(3):
                    x1[r] = h[k, r]
                    for c in range(6):
                        x1[r] += H[k, r, c] * xi[c]
                    D -= x1[r] * x1[r]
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
                return SINGULAR, u0 + Z @ xi[:5], xi[5], np.zeros(K), steps
            decrement = -(grad @ dx)
            steps += 1
            if not decrement >= 0.0:
                return SINGULAR, u0 + Z @ xi[:5], xi[5], np.zeros(K), steps
            if decrement < 1e-9:
                centred = True
                break
            # The damped Newton step of a self-concordant function (no line search: its value
            # is rho s, too large to compare in floating point near the end): 1 / (1 + lambda),
            # the full step once lambda < 1/4, halved only where rounding leaves the cones.
            lam = np.sqrt(decrement)
            step = 1.0 if lam < 0.25 else 1.0 / (1.0 + lam)
            while not _inside(g, g0, H, h, xi, dx, step):
                step *= 0.5
                if step < 1e-14:
                    break
            if step < 1e-14:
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
        x0 = g0[k] + g[k] @ xi
        x1 = h[k] + H[k] @ xi
        weights[k] = 2.0 * x0 / (rho * (x0 * x0 - x1 @ x1))
    return status, u0 + Z @ xi[:5], xi[5], weights, steps


@njit(cache=True)
def _support_point(A, B, k, u):
    """The support point w_k(u) = a_k + B_k^T B_k u / |B_k u|, its value h_k(u), the Hessian of h_k,
    and |B_k u| (zero where h_k has a kink: the support set is a whole disc)."""
    Bu = B[k] @ u
    r = np.sqrt(Bu @ Bu)
    w = A[k].copy()
    Hk = np.zeros((6, 6))
    if r > 0.0:
        t = Bu / r
        w += B[k].T @ t
        Hk = B[k].T @ ((np.eye(3) - np.outer(t, t)) @ B[k]) / r
    return w, A[k] @ u + r, Hk, r


#: A cone's tangential share :math:`\|B_k u\| / (s - a_k^T u)` below which its force is taken to be
#: strictly inside the friction cone (the whole disc in the face) [-].
INSIDE_RATIO = 0.9999


@njit(cache=True)
def tangents(n: np.ndarray) -> np.ndarray:
    """Two orthonormal vectors normal to n (3, 2): coordinates of a disc, never an output."""
    helper = np.zeros(3)
    helper[np.argmin(np.abs(n))] = 1.0
    x = helper - (helper @ n) * n
    x /= np.sqrt(x @ x)
    T = np.zeros((3, 2))
    T[:, 0] = x
    T[:, 1] = np.cross(n, x)
    return T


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
    :math:`\\tilde B_k = T_k^T B_k` in two coordinates of the disc and :math:`\\|\\phi_k\\| \\le \\beta_k`.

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
    size = 8
    for j in range(m):
        k = active[j]
        Bu = B[k] @ u
        x0 = s - A[k] @ u
        r = np.sqrt(Bu @ Bu)
        if B[k].any() and not r >= INSIDE_RATIO * x0:
            inside[j] = True
            if j > 0 and inside[j - 1] and owner[active[j - 1]] == owner[k]:
                shared[j] = True
                size += 1
                continue
            T = tangents(normals[k])
            Bt[j] = T.T @ B[k]
            phi[j] = beta[j] * (T.T @ Bu) / x0
            size += 3
        else:
            size += 1
    u = u.copy()
    beta = beta.copy()
    J = np.zeros((size, size))
    F = np.zeros(size)
    for _ in range(iterations):
        J[:, :] = 0.0
        F[:] = 0.0
        # Rows: 0-5 the balance, 6 the total weight, then each cone's (1 or 3), the plane last.
        # Columns: u (0-5), each cone's beta (and phi) at the same offset as its rows, t, s.
        F[0:6] = -(1.0 - t) * middle
        J[0:6, size - 2] = middle
        offset = 0
        for j in range(m):
            k = active[j]
            c, r0 = 6 + offset, 7 + offset
            J[6, c] = 1.0
            F[6] += beta[j]
            J[r0, size - 1] = -1.0
            if shared[j]:  # its disc point is the first cone's
                F[0:6] += beta[j] * A[k]
                J[0:6, c] = A[k]
                F[r0] = A[k] @ u - s
                J[r0, 0:6] = A[k]
                offset += 1
            elif inside[j]:
                F[0:6] += beta[j] * A[k] + Bt[j].T @ phi[j]
                J[0:6, c] = A[k]
                J[0:6, c + 1 : c + 3] = Bt[j].T
                F[r0] = A[k] @ u - s
                J[r0, 0:6] = A[k]
                F[r0 + 1 : r0 + 3] = Bt[j] @ u
                J[r0 + 1 : r0 + 3, 0:6] = Bt[j]
                offset += 3
            else:
                w, value, Hk, r = _support_point(A, B, k, u)
                if r == 0.0 and B[k].any():
                    return SINGULAR, u, beta, phi, inside, t
                F[0:6] += beta[j] * w
                J[0:6, 0:6] += beta[j] * Hk
                J[0:6, c] = w
                F[r0] = value - s
                J[r0, 0:6] = w
                offset += 1
        F[6] -= 1.0
        F[size - 1] = middle @ u + 1.0
        J[size - 1, 0:6] = middle
        if np.abs(F).max() < 1e-15:
            return OK, u, beta, phi, inside, t
        # The least-norm Newton step: at a ridge of the boundary (a face of few cones, as where
        # the origin first touches it) the optimal u is not unique and J is singular; the
        # least-norm step still converges to one solution.
        d = np.linalg.lstsq(J, -F, rcond=1e-13)[0]
        if not np.all(np.isfinite(d)):
            return SINGULAR, u, beta, phi, inside, t
        u += d[0:6]
        column = 6
        for j in range(m):
            beta[j] += d[column]
            if inside[j] and not shared[j]:
                phi[j] += d[column + 1 : column + 3]
                column += 3
            else:
                column += 1
        t += d[size - 2]
        s += d[size - 1]
    return NOT_CONVERGED, u, beta, phi, inside, t
