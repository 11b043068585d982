"""Compiled exact kernels (numba): the closure LP by a two-phase simplex, batched.

The gauge LP of :mod:`pingrasp.analysis.closure`, :math:`\\max t` s.t. :math:`W\\alpha = 0`,
:math:`\\mathbf 1^T\\alpha = 1`, :math:`\\alpha \\ge t`, becomes with :math:`\\alpha = \\beta + t\\mathbf 1`
and :math:`t = (1 - \\mathbf 1^T\\beta)/k` the standard-form LP

.. math::

    \\min_{\\beta \\ge 0} \\mathbf 1^T \\beta \\quad \\text{s.t.} \\quad V\\beta = -\\bar c, \\qquad
    V = W - \\bar c \\mathbf 1^T,

with d equality rows (the centred wrenches) and k columns. Its optimum gives the margin
:math:`1 - \\gamma = 1 - \\mathbf 1^T\\beta^\\star`, the internal force
:math:`\\alpha = \\beta^\\star + t^\\star\\mathbf 1`, and its dual :math:`\\max -\\bar c^T y` s.t.
:math:`V^T y \\le \\mathbf 1` the separating direction :math:`u = -y^\\star/\\|y^\\star\\|` (the same y as
the compact dual that proxsuite solves, times k). A two-phase tableau simplex with Bland's rule ends
in finitely many pivots (no cycling); every answer is certified afterwards by the caller exactly as a
proxsuite answer is, and a kernel status other than 0 sends the grasp to proxsuite.

Compiled with ``cache=True``: the first call in a fresh environment compiles (about 2 s here) and
writes the machine code next to this file (or numba's cache folder); later processes load it.
"""

from __future__ import annotations

import os

import numba
import numpy as np
from numba import njit, prange

# GNU OpenMP, numba's default threading layer where it is installed, aborts a process that forks
# after using it ("fork() called from a process already using GNU OpenMP"): batches scored before
# a ProcessPoolExecutor forks would kill it. The workqueue layer is fork-safe; a user's own choice
# (NUMBA_THREADING_LAYER) is kept.
if "NUMBA_THREADING_LAYER" not in os.environ:
    numba.config.THREADING_LAYER = "workqueue"  # type: ignore[attr-defined]

__all__ = ["OK", "batch_gauge", "batch_min_norm_forces"]

#: Kernel statuses.
OK, PIVOT_LIMIT, INFEASIBLE, REDUNDANT, RANK_DEFICIENT = 0, 1, 2, 3, 4

_EPS = 1e-11


@njit(cache=True)
def _pivot(T: np.ndarray, basis: np.ndarray, row: int, col: int) -> None:
    n = T.shape[1]
    inverse = 1.0 / T[row, col]
    for j in range(n):
        T[row, j] *= inverse
    for i in range(T.shape[0]):
        if i != row:
            factor = T[i, col]
            if factor != 0.0:
                for j in range(n):
                    T[i, j] -= factor * T[row, j]
    basis[row] = col


@njit(cache=True)
def _simplex(T: np.ndarray, basis: np.ndarray, n_allowed: int, max_pivots: int) -> int:
    """Minimise the objective in the last row of tableau T (Bland's rule); columns >= n_allowed
    never enter. Returns the number of pivots, or -1 at the pivot limit."""
    m = T.shape[0] - 1
    rhs = T.shape[1] - 1
    for count in range(max_pivots):
        col = -1
        for j in range(n_allowed):
            if T[m, j] < -_EPS:
                col = j
                break
        if col < 0:
            return count
        row, best = -1, np.inf
        for i in range(m):
            if T[i, col] > _EPS:
                ratio = T[i, rhs] / T[i, col]
                if ratio < best - 1e-15 or (abs(ratio - best) <= 1e-15 and basis[i] < basis[row]):
                    row, best = i, ratio
        if row < 0:  # unbounded: cannot happen for these LPs (bounded below by 0)
            return -1
        _pivot(T, basis, row, col)
    return -1


@njit(cache=True)
def _gauge_one(W: np.ndarray, beta: np.ndarray, y: np.ndarray, max_pivots: int) -> int:
    d, k = W.shape
    centroid = np.zeros(d)
    for i in range(d):
        centroid[i] = W[i, :].mean()
    # Tableau rows: d constraints, then the objective; columns: beta (k), artificials (d), rhs.
    T = np.zeros((d + 1, k + d + 1))
    sign = np.ones(d)
    for i in range(d):
        b = -centroid[i]
        if b < 0.0:
            sign[i] = -1.0
        for j in range(k):
            T[i, j] = sign[i] * (W[i, j] - centroid[i])
        T[i, k + i] = 1.0
        T[i, k + d] = sign[i] * b
    basis = np.empty(d, dtype=np.int64)
    for i in range(d):
        basis[i] = k + i
    # Phase 1: minimise the sum of the artificials (reduced costs: minus the column sums).
    for j in range(k + d + 1):
        s = 0.0
        for i in range(d):
            s += T[i, j]
        T[d, j] = -s if j < k or j == k + d else 0.0
    if _simplex(T, basis, k, max_pivots) < 0:
        return PIVOT_LIMIT
    if -T[d, k + d] > 1e-9 * max(1.0, np.abs(T[:d, k + d]).max()):
        return INFEASIBLE
    # Drive artificials out of the basis (at zero level); a row with no structural entry is
    # redundant: the centred wrenches do not have rank d.
    for i in range(d):
        if basis[i] >= k:
            col = -1
            for j in range(k):
                if abs(T[i, j]) > 1e-9:
                    col = j
                    break
            if col < 0:
                return REDUNDANT
            _pivot(T, basis, i, col)
    # Phase 2: cost 1 on every beta; reduced costs r_j = 1 - sum_basis T[i, j].
    for j in range(k + d + 1):
        s = 0.0
        for i in range(d):
            if basis[i] < k:
                s += T[i, j]
        T[d, j] = (1.0 if j < k else 0.0) - s
    if _simplex(T, basis, k, max_pivots) < 0:
        return PIVOT_LIMIT
    beta[:] = 0.0
    for i in range(d):
        if basis[i] < k:
            beta[basis[i]] = T[i, k + d]
    # Duals: y = c_B B^-1, with B^-1 in the artificial columns; undo the row sign flips.
    for i in range(d):
        s = 0.0
        for r in range(d):
            if basis[r] < k:
                s += T[r, k + i]
        y[i] = s * sign[i]
    return OK


@njit(cache=True, parallel=True)
def _gauge_parallel(W: np.ndarray, max_pivots: int):
    B, d, k = W.shape
    status = np.zeros(B, dtype=np.int64)
    beta = np.zeros((B, k))
    y = np.zeros((B, d))
    for b in prange(B):
        status[b] = _gauge_one(W[b], beta[b], y[b], max_pivots)
    return status, beta, y


# The same loop as _gauge_parallel with range for prange: compiled separately (not as a second
# dispatcher of one Python function), so that numba's on-disk cache keeps the two apart.
@njit(cache=True)
def _gauge_serial(W: np.ndarray, max_pivots: int):
    B, d, k = W.shape
    status = np.zeros(B, dtype=np.int64)
    beta = np.zeros((B, k))
    y = np.zeros((B, d))
    for b in range(B):
        status[b] = _gauge_one(W[b], beta[b], y[b], max_pivots)
    return status, beta, y


#: Below this many sets, the serial loop (a parallel launch costs about 0.8 ms).
PARALLEL_FROM = 256


def batch_gauge(W: np.ndarray, max_pivots: int = 500):
    """The gauge LP of every wrench set W (B, d, k): (status, beta (B, k), y (B, d)).

    ``margin = 1 - beta.sum(axis=1)``; ``alpha = beta + margin / k``; the separator
    ``u = -y / |y|``. Status 0 is solved; anything else goes to proxsuite. Batches of at least
    :data:`PARALLEL_FROM` sets run on numba's threads; smaller ones serially.
    """
    W = np.ascontiguousarray(W, dtype=np.float64)
    if W.shape[0] >= PARALLEL_FROM:
        return _gauge_parallel(W, max_pivots)
    return _gauge_serial(W, max_pivots)


# --- Minimum-norm contact forces: a least-distance program solved by NNLS -----------------------
#
# The force QP  min 1/2 |f|^2  s.t.  G f = -F,  C f >= 0  (G: d x m of rank d, C: r x m) becomes,
# with G^T = Q R (Householder, Q = [Q1 N] orthogonal, N an orthonormal basis of null(G)),
# f = f0 + N z and f0 = Q1 R^-T (-F) (the least-norm solution of G f = -F, orthogonal to N), the
# least-distance program (LDP)  min 1/2 |z|^2  s.t.  A z >= b,  A = C N,  b = -C f0, because
# |f|^2 = |f0|^2 + |z|^2. Lawson and Hanson (Solving Least Squares Problems, 1974, ch. 23) solve an
# LDP by one non-negative least-squares problem  min_{x >= 0} |E x - e|,  E = [A^T; b^T],
# e = (0, ..., 0, 1): with rho = E x - e,  rho = 0 means the constraints are inconsistent (no
# forces exist), and otherwise z = -rho[:q] / rho[q] with multipliers nu = x / -rho[q] >= 0. Their
# NNLS active-set method ends in finitely many steps.


@njit(cache=True, inline="always")
def _reflect(M: np.ndarray, j: int, R_diag: np.ndarray) -> bool:
    """Householder reflector zeroing M[j+1:, j]: R_diag[j] gets the diagonal, M[j:, j] the unit
    reflector vector v (H = I - 2 v v^T). False when the column is already zero below row j - 1."""
    p = M.shape[0]
    norm = 0.0
    for i in range(j, p):
        norm += M[i, j] * M[i, j]
    norm = np.sqrt(norm)
    alpha = -norm if M[j, j] >= 0.0 else norm
    R_diag[j] = alpha
    M[j, j] -= alpha
    vnorm = 0.0
    for i in range(j, p):
        vnorm += M[i, j] * M[i, j]
    vnorm = np.sqrt(vnorm)
    if vnorm == 0.0:
        return False
    for i in range(j, p):
        M[i, j] /= vnorm
    return True


@njit(cache=True, inline="always")
def _apply_reflector(M: np.ndarray, j: int, v: np.ndarray) -> None:
    """v <- H_j v for the reflector stored in M[j:, j]."""
    dot = 0.0
    for i in range(j, M.shape[0]):
        dot += M[i, j] * v[i]
    for i in range(j, M.shape[0]):
        v[i] -= 2.0 * dot * M[i, j]


@njit(cache=True, inline="always")
def _apply_reflector_to_column(M: np.ndarray, j: int, c: int) -> None:
    """M[:, c] <- H_j M[:, c]."""
    dot = 0.0
    for i in range(j, M.shape[0]):
        dot += M[i, j] * M[i, c]
    for i in range(j, M.shape[0]):
        M[i, c] -= 2.0 * dot * M[i, j]


@njit(cache=True, inline="always")
def _add_column(Et, j, M, R_diag, qte, count) -> bool:
    """Append row j of Et (a column of E) to the QR factors of the passive columns: apply the
    existing reflectors, make a new one, update Q^T e. False if the column is dependent."""
    p = M.shape[0]
    for i in range(p):
        M[i, count] = Et[j, i]
    for k in range(count):
        _apply_reflector_to_column(M, k, count)
    if count >= p or not _reflect(M, count, R_diag):
        return False
    largest = 0.0
    for k in range(count + 1):
        largest = max(largest, abs(R_diag[k]))
    if abs(R_diag[count]) <= 1e-12 * largest:
        return False
    _apply_reflector(M, count, qte)
    return True


@njit(cache=True)
def _refactor(Et, passive, count, M, R_diag, e, qte) -> bool:
    for i in range(M.shape[0]):
        qte[i] = e[i]
    for c in range(count):
        if not _add_column(Et, passive[c], M, R_diag, qte, c):
            return False
    return True


@njit(cache=True)
def _nnls(Et: np.ndarray, e: np.ndarray, x: np.ndarray, max_iter: int) -> int:
    """Lawson-Hanson NNLS, min |E x - e| over x >= 0, with E^T given (n x p, rows contiguous) and
    the passive columns' QR updated as columns enter (refactored when one leaves). Returns the
    number of passive-set changes, or -1 at the limit or on numerically dependent columns."""
    n, p = Et.shape
    x[:] = 0.0
    is_passive = np.zeros(n, dtype=np.bool_)
    passive = np.empty(n, dtype=np.int64)
    count = 0
    rho = e.copy()
    M = np.empty((p, p))
    R_diag = np.empty(p)
    qte = e.copy()
    sol = np.empty(p)
    scale = 0.0
    for j in range(n):
        for i in range(p):
            scale = max(scale, abs(Et[j, i]))
    tol = 10.0 * 2.2e-16 * max(p, n) * max(scale, 1.0)
    changes = 0
    for _ in range(max_iter):
        best, enter = tol, -1
        for j in range(n):
            if not is_passive[j]:
                acc = 0.0
                for i in range(p):
                    acc += Et[j, i] * rho[i]
                if acc > best:
                    best, enter = acc, j
        if enter < 0 or count == p:
            return changes
        if not _add_column(Et, enter, M, R_diag, qte, count):
            return -1
        is_passive[enter] = True
        passive[count] = enter
        count += 1
        changes += 1
        while True:
            # Least squares on the passive columns: R sol = (Q^T e)[:count].
            for c in range(count - 1, -1, -1):
                acc = qte[c]
                for k in range(c + 1, count):
                    acc -= M[c, k] * sol[k]
                sol[c] = acc / R_diag[c]
            step, blocking = 2.0, -1
            for c in range(count):
                j = passive[c]
                if sol[c] <= 0.0:
                    ratio = x[j] / (x[j] - sol[c])
                    if ratio < step:
                        step, blocking = ratio, j
            if blocking < 0:
                for c in range(count):
                    x[passive[c]] = sol[c]
                break
            # Move towards the solution until the first passive variable reaches zero; drop it.
            kept = 0
            for c in range(count):
                j = passive[c]
                x[j] += step * (sol[c] - x[j])
                if j == blocking or x[j] <= 0.0:
                    x[j] = 0.0
                    is_passive[j] = False
                else:
                    passive[kept] = j
                    kept += 1
            count = kept
            changes += 1
            if changes > max_iter or not _refactor(Et, passive, count, M, R_diag, e, qte):
                return -1
            if count == 0:
                break
        for i in range(p):
            acc = e[i]
            for c in range(count):
                acc -= Et[passive[c], i] * x[passive[c]]
            rho[i] = acc
    return -1


@njit(cache=True)
def _forces_one(G, centre, scale, cols, vals, F, f, max_iter) -> int:
    """Minimum-norm forces of one grasp (see above) into f; a kernel status. G is conditioned on
    the fly (torques about ``centre``, times ``scale``: :mod:`pingrasp.core._wrench`); the cone rows
    are given by their nonzeros (``cols``, ``vals``: r x w)."""
    d, m = G.shape
    r, width = cols.shape
    q = m - d
    if q < 0:
        return RANK_DEFICIENT
    # Householder QR of G_s^T (m x d), G_s = T G.
    M = np.empty((m, d))
    cx, cy, cz = centre[0], centre[1], centre[2]
    for i in range(m):
        if d == 6:
            fx, fy, fz = G[0, i], G[1, i], G[2, i]
            M[i, 0], M[i, 1], M[i, 2] = fx, fy, fz
            M[i, 3] = scale * (G[3, i] - (cy * fz - cz * fy))
            M[i, 4] = scale * (G[4, i] - (cz * fx - cx * fz))
            M[i, 5] = scale * (G[5, i] - (cx * fy - cy * fx))
        else:  # planar (f_x, f_y, tau_z)
            M[i, 0], M[i, 1] = G[0, i], G[1, i]
            M[i, 2] = scale * (G[2, i] - (cx * G[1, i] - cy * G[0, i]))
    R_diag = np.empty(d)
    largest = 0.0
    for j in range(d):
        for k in range(j):
            _apply_reflector_to_column(M, k, j)
        if not _reflect(M, j, R_diag):
            return RANK_DEFICIENT
        largest = max(largest, abs(R_diag[j]))
    for j in range(d):
        if abs(R_diag[j]) <= 1e-12 * largest:
            return RANK_DEFICIENT
    # f0 = Q [w; 0] with R^T w = -F; N = Q [0; I] (Q = H_0 ... H_{d-1}).
    for j in range(m):
        f[j] = 0.0
    for j in range(d):
        acc = -F[j]
        for k in range(j):
            acc -= M[k, j] * f[k]
        f[j] = acc / R_diag[j]
    for j in range(d - 1, -1, -1):
        _apply_reflector(M, j, f)
    N = np.zeros((q, m))  # rows: the null-space basis vectors
    for c in range(q):
        N[c, d + c] = 1.0
        for j in range(d - 1, -1, -1):
            dot = 0.0
            for i in range(j, m):
                dot += M[i, j] * N[c, i]
            for i in range(j, m):
                N[c, i] -= 2.0 * dot * M[i, j]
    # E^T (r x (q + 1)): row a = [(C N)_a, -(C f0)_a], using only C's nonzeros.
    p = q + 1
    Et = np.empty((r, p))
    for a in range(r):
        for c in range(p):
            Et[a, c] = 0.0
        for t in range(width):
            i, value = cols[a, t], vals[a, t]
            for c in range(q):
                Et[a, c] += value * N[c, i]
            Et[a, q] -= value * f[i]
    if q == 0:
        for a in range(r):
            if Et[a, 0] > 1e-12:  # -(C f0)_a > 0: f0, the only balancing force, leaves a cone
                return INFEASIBLE
        return OK
    e = np.zeros(p)
    e[q] = 1.0
    x = np.empty(r)
    if _nnls(Et, e, x, max_iter) < 0:
        return PIVOT_LIMIT
    rho_q = -1.0
    for a in range(r):
        rho_q += Et[a, q] * x[a]
    if -rho_q <= 1e-12:  # the residual vanished: the cone rows are inconsistent with G f = -F
        return INFEASIBLE
    z = np.empty(q)
    for c in range(q):
        acc = 0.0
        for a in range(r):
            acc += Et[a, c] * x[a]
        z[c] = acc / -rho_q  # z = -rho[:q] / rho[q] = A^T x / (1 - b^T x)
    _polish(Et, x, z)
    for c in range(q):
        for i in range(m):
            f[i] += z[c] * N[c, i]
    return OK


@njit(cache=True)
def _polish(Et, x, z) -> None:
    """Re-solve the LDP on the NNLS's active set: z = the least-norm solution of A_a z = b_a
    (rows a with x_a > 0), kept if every row still holds. This removes the rounding of the
    division by rho[q] and leaves an exact KKT point of the force QP."""
    r, p = Et.shape
    q = p - 1
    active = 0
    for a in range(r):
        if x[a] > 0.0:
            active += 1
    if active == 0 or active > q:
        return
    M = np.empty((q, active))  # A_a^T
    b = np.empty(active)
    col = 0
    for a in range(r):
        if x[a] > 0.0:
            for i in range(q):
                M[i, col] = Et[a, i]
            b[col] = Et[a, q]
            col += 1
    R_diag = np.empty(active)
    largest = 0.0
    for j in range(active):
        for k in range(j):
            _apply_reflector_to_column(M, k, j)
        if not _reflect(M, j, R_diag):
            return
        largest = max(largest, abs(R_diag[j]))
    for j in range(active):
        if abs(R_diag[j]) <= 1e-10 * largest:
            return  # dependent active rows: keep the NNLS solution
    v = np.zeros(q)
    for j in range(active):  # R^T w = b, then v = Q [w; 0]
        acc = b[j]
        for k in range(j):
            acc -= M[k, j] * v[k]
        v[j] = acc / R_diag[j]
    for j in range(active - 1, -1, -1):
        _apply_reflector(M, j, v)
    size = 1.0
    for a in range(r):
        size = max(size, abs(Et[a, q]))
    for a in range(r):
        acc = -Et[a, q]
        for i in range(q):
            acc += Et[a, i] * v[i]
        if acc < -1e-13 * size:
            return
    for i in range(q):
        z[i] = v[i]


@njit(cache=True, parallel=True)
def _forces_parallel(G, centre, scale, cols, vals, which, F, max_iter):
    B, _, m = G.shape
    status = np.zeros(B, dtype=np.int64)
    f = np.zeros((B, m))
    for b in prange(B):
        u = which[b]
        status[b] = _forces_one(G[b], centre[b], scale[b], cols[u], vals[u], F[b], f[b], max_iter)
    return status, f


@njit(cache=True)
def _forces_serial(G, centre, scale, cols, vals, which, F, max_iter):
    B, _, m = G.shape
    status = np.zeros(B, dtype=np.int64)
    f = np.zeros((B, m))
    for b in range(B):
        u = which[b]
        status[b] = _forces_one(G[b], centre[b], scale[b], cols[u], vals[u], F[b], f[b], max_iter)
    return status, f


@njit(cache=True)
def sparse_rows(C: np.ndarray):
    """The nonzeros of the rows of cone matrices C (U, r, m): columns and values (U, r, w), w the
    most nonzeros of a row (shorter rows padded with zeros)."""
    U, r, m = C.shape
    width = 1
    for u in range(U):
        for a in range(r):
            count = 0
            for i in range(m):
                if C[u, a, i] != 0.0:
                    count += 1
            width = max(width, count)
    cols = np.zeros((U, r, width), dtype=np.int64)
    vals = np.zeros((U, r, width))
    for u in range(U):
        for a in range(r):
            t = 0
            for i in range(m):
                if C[u, a, i] != 0.0:
                    cols[u, a, t] = i
                    vals[u, a, t] = C[u, a, i]
                    t += 1
    return cols, vals


@njit(cache=True)
def _forces_single(G, centre, scale, C, F, max_iter):
    cols, vals = sparse_rows(C.reshape(1, C.shape[0], C.shape[1]))
    f = np.zeros(G.shape[1])
    status = _forces_one(G, centre, scale, cols[0], vals[0], F, f, max_iter)
    return status, f


def min_norm_forces_single(
    G: np.ndarray,
    centre: np.ndarray,
    scale: float,
    C: np.ndarray,
    F: np.ndarray,
    max_iter: int = 200,
):
    """:func:`batch_min_norm_forces` of one grasp (G (d, m), C (r, m), F (d,)): (status, forces
    (m,)), without the batch's arrays."""
    return _forces_single(
        np.ascontiguousarray(G, dtype=np.float64),
        np.ascontiguousarray(centre, dtype=np.float64),
        float(scale),
        np.ascontiguousarray(C, dtype=np.float64),
        np.ascontiguousarray(F, dtype=np.float64),
        max_iter,
    )


def batch_min_norm_forces(
    G: np.ndarray,
    centre: np.ndarray,
    scale: np.ndarray,
    C: np.ndarray,
    which: np.ndarray,
    F: np.ndarray,
    max_iter: int = 200,
):
    """The minimum-norm force QP of every grasp: (status (B,), forces (B, m)).

    Args:
        G: grasp maps (B, d, m), d = 6 or 3 (planar), as built (conditioned here by ``centre``
            (B, 3) and ``scale`` (B,), those of :func:`pingrasp.core._wrench.conditioning`).
        C: the distinct cone halfspace matrices (U, r, m) (C f >= 0).
        which: the row of C of each grasp (B,).
        F: external wrenches (B, d), conditioned and normalised.
        max_iter: passive-set changes allowed to the NNLS.

    Status 0: solved (an exact KKT point of the conditioned QP up to rounding); INFEASIBLE: the
    NNLS residual vanished (no forces balance F: the caller certifies it); anything else: the
    caller solves that grasp otherwise.
    """
    G = np.ascontiguousarray(G, dtype=np.float64)
    cols, vals = sparse_rows(np.ascontiguousarray(C, dtype=np.float64))
    args = (
        G,
        np.ascontiguousarray(centre, dtype=np.float64),
        np.ascontiguousarray(scale, dtype=np.float64),
        cols,
        vals,
        np.ascontiguousarray(which, dtype=np.int64),
        np.ascontiguousarray(F, dtype=np.float64),
        max_iter,
    )
    if G.shape[0] >= PARALLEL_FROM:
        return _forces_parallel(*args)
    return _forces_serial(*args)


# --- The infeasibility certificate: the projection onto the dual cone, by NNLS ---------------------
#
# Where no forces balance F, the certificate of record (pingrasp.analysis._force_qp:
# certificate_problem) is u* = argmin |u - F|^2 / 2 s.t. W^T u >= 0. By Moreau's decomposition
# u* = F + W a* with a* = argmin_{a >= 0} |W a + F| (W a* is the projection of -F onto the cone of
# W): the same Lawson-Hanson NNLS, in finitely many steps, with E = W and e = -F.


@njit(cache=True)
def _projection_one(Wt, F, alpha, max_iter) -> int:
    e = np.empty(F.shape[0])
    for i in range(F.shape[0]):
        e[i] = -F[i]
    return _nnls(Wt, e, alpha, max_iter)


@njit(cache=True)
def _projections(Wt, F, max_iter):
    B, k, _ = Wt.shape
    changes = np.zeros(B, dtype=np.int64)
    alpha = np.zeros((B, k))
    for b in range(B):
        changes[b] = _projection_one(Wt[b], F[b], alpha[b], max_iter)
    return changes, alpha


def dual_cone_projections(W: np.ndarray, F: np.ndarray, max_iter: int = 500):
    r"""The multipliers of the projection of each F (B, d) onto the dual cone of W (B, d, k):
    (passive-set changes (B,), -1 where the NNLS did not finish; alpha (B, k)), with
    :math:`u^\star = F + W \alpha` the certificate and :math:`-W \alpha` the wrench the forces
    :math:`E \alpha` apply."""
    Wt = np.ascontiguousarray(np.swapaxes(W, 1, 2), dtype=np.float64)
    return _projections(Wt, np.ascontiguousarray(F, dtype=np.float64), max_iter)


# --- Closure with its certification, compiled: rank screen, simplex, certificate checks -----------
#
# The same tests as _gauge.degenerate_outcomes (its cheap screen) and _gauge.certify, per
# wrench set in one pass, with the symmetric eigenvalues of the small Gram matrices by cyclic Jacobi
# rotations (exact to rounding for these 6 x 6 and 3 x 3 matrices) instead of one LAPACK call per
# set. The checks stay independent of the simplex: they only read its answer.

#: Codes of batch_closure.
UNDECIDED, CLOSURE, NOT_CLOSURE, BOUNDARY, RANK_DOUBTFUL = 0, 1, 2, 3, 4


@njit(cache=True)
def _jacobi_extremes(A: np.ndarray) -> tuple[float, float]:
    """Smallest and largest eigenvalue of the symmetric matrix A (overwritten)."""
    d = A.shape[0]
    for _sweep in range(50):
        off = 0.0
        scale = 0.0
        for i in range(d):
            scale += A[i, i] * A[i, i]
            for j in range(i + 1, d):
                off += A[i, j] * A[i, j]
        if off <= 1e-32 * scale or off == 0.0:
            break
        for p in range(d - 1):
            for q in range(p + 1, d):
                apq = A[p, q]
                if apq == 0.0:
                    continue
                theta = (A[q, q] - A[p, p]) / (2.0 * apq)
                t = (1.0 if theta >= 0.0 else -1.0) / (abs(theta) + np.sqrt(theta * theta + 1.0))
                c = 1.0 / np.sqrt(t * t + 1.0)
                s = t * c
                for k in range(d):
                    akp, akq = A[k, p], A[k, q]
                    A[k, p] = c * akp - s * akq
                    A[k, q] = s * akp + c * akq
                for k in range(d):
                    apk, aqk = A[p, k], A[q, k]
                    A[p, k] = c * apk - s * aqk
                    A[q, k] = s * apk + c * aqk
    low, high = A[0, 0], A[0, 0]
    for i in range(1, d):
        low = min(low, A[i, i])
        high = max(high, A[i, i])
    return low, high


@njit(cache=True)
def _condition_set(raw, centre, scale):
    """The conditioned copy T w of a wrench set (d, k) (pingrasp.core._wrench: torques about the
    centre, times the scale), spatial (d = 6) or planar (d = 3)."""
    d, k = raw.shape
    W = np.empty((d, k))
    cx, cy, cz = centre[0], centre[1], centre[2]
    for j in range(k):
        if d == 6:
            fx, fy, fz = raw[0, j], raw[1, j], raw[2, j]
            W[0, j], W[1, j], W[2, j] = fx, fy, fz
            W[3, j] = scale * (raw[3, j] - (cy * fz - cz * fy))
            W[4, j] = scale * (raw[4, j] - (cz * fx - cx * fz))
            W[5, j] = scale * (raw[5, j] - (cx * fy - cy * fx))
        else:
            W[0, j], W[1, j] = raw[0, j], raw[1, j]
            W[2, j] = scale * (raw[2, j] - (cx * raw[1, j] - cy * raw[0, j]))
    return W


@njit(cache=True)
def _closure_one(raw, centre, scale, tol, max_pivots, beta, y):
    """(code, margin, certificate) of one wrench set (d, k), conditioned here first; beta then
    holds the polished internal force alpha (closure) and y the dual (its separator is -y/|y|)."""
    W = _condition_set(raw, centre, scale)
    d, k = W.shape
    # Rank screen on the centred wrenches: lambda_min > 1e-12 lambda_max of their Gram matrix
    # settles full rank; anything else goes to the exact SVD test of the caller.
    mean = np.empty(d)
    for i in range(d):
        mean[i] = W[i].mean()
    C = np.empty((d, d))
    S = np.empty((d, d))
    for i in range(d):
        for j in range(i, d):
            sc = 0.0
            sw = 0.0
            for t in range(k):
                sc += (W[i, t] - mean[i]) * (W[j, t] - mean[j])
                sw += W[i, t] * W[j, t]
            C[i, j] = C[j, i] = sc
            S[i, j] = S[j, i] = sw
    if k < d + 1:
        return RANK_DOUBTFUL, 0.0, 0.0
    low, high = _jacobi_extremes(C)
    if not low > 1e-12 * high:
        return RANK_DOUBTFUL, 0.0, 0.0
    status = _gauge_one(W, beta, y, max_pivots)
    if status != OK:
        return UNDECIDED, 0.0, 0.0
    total = 0.0
    for j in range(k):
        total += beta[j]
    margin = 1.0 - total
    # Closure: alpha = beta + margin / k polished onto {W a = 0, 1'a = 1} (least norm), then
    # min alpha > |W alpha| / sigma_min(W).
    if margin > tol:
        alpha = np.empty(k)
        for j in range(k):
            alpha[j] = beta[j] + margin / k
        e = d + 1
        A = np.empty((e, k))
        for i in range(d):
            for j in range(k):
                A[i, j] = W[i, j]
        for j in range(k):
            A[d, j] = 1.0
        defect = np.empty(e)
        for i in range(e):
            acc = 0.0
            for j in range(k):
                acc += A[i, j] * alpha[j]
            defect[i] = acc
        defect[d] -= 1.0
        gram = np.empty((e, e))
        for i in range(e):
            for j in range(i, e):
                acc = 0.0
                for t in range(k):
                    acc += A[i, t] * A[j, t]
                gram[i, j] = gram[j, i] = acc
        # Cholesky solve gram z = defect.
        L = np.zeros((e, e))
        for i in range(e):
            for j in range(i + 1):
                acc = gram[i, j]
                for t in range(j):
                    acc -= L[i, t] * L[j, t]
                if i == j:
                    if acc <= 0.0:
                        return UNDECIDED, margin, 0.0
                    L[i, i] = np.sqrt(acc)
                else:
                    L[i, j] = acc / L[j, j]
        z = np.empty(e)
        for i in range(e):
            acc = defect[i]
            for t in range(i):
                acc -= L[i, t] * z[t]
            z[i] = acc / L[i, i]
        for i in range(e - 1, -1, -1):
            acc = z[i]
            for t in range(i + 1, e):
                acc -= L[t, i] * z[t]
            z[i] = acc / L[i, i]
        smallest = np.inf
        for j in range(k):
            acc = 0.0
            for i in range(e):
                acc += A[i, j] * z[i]
            alpha[j] -= acc
            smallest = min(smallest, alpha[j])
        residual = 0.0
        for i in range(d):
            acc = 0.0
            for j in range(k):
                acc += W[i, j] * alpha[j]
            residual += acc * acc
        lam_low, lam_high = _jacobi_extremes(S)
        if not lam_low > 1e-10 * lam_high:
            return UNDECIDED, margin, 0.0
        certificate = smallest - np.sqrt(residual) / np.sqrt(lam_low)
        if certificate > 0.0:
            for j in range(k):
                beta[j] = alpha[j]
            return CLOSURE, margin, certificate
        return UNDECIDED, margin, 0.0
    if margin < -tol:
        norm = 0.0
        for i in range(d):
            norm += y[i] * y[i]
        norm = np.sqrt(norm)
        if norm == 0.0:
            return UNDECIDED, margin, 0.0
        smallest = np.inf
        for j in range(k):
            acc = 0.0
            for i in range(d):
                acc -= W[i, j] * y[i] / norm
            smallest = min(smallest, acc)
        if smallest > 0.0:
            return NOT_CLOSURE, margin, smallest
        return UNDECIDED, margin, 0.0
    return BOUNDARY, margin, 0.0


@njit(cache=True, parallel=True)
def _closure_parallel(W, centre, scale, tol, max_pivots):
    B, d, k = W.shape
    code = np.zeros(B, dtype=np.int64)
    margin = np.zeros(B)
    certificate = np.zeros(B)
    alpha = np.zeros((B, k))
    y = np.zeros((B, d))
    for b in prange(B):
        code[b], margin[b], certificate[b] = _closure_one(
            W[b], centre[b], scale[b], tol, max_pivots, alpha[b], y[b]
        )
    return code, margin, certificate, alpha, y


@njit(cache=True)
def _closure_serial(W, centre, scale, tol, max_pivots):
    B, d, k = W.shape
    code = np.zeros(B, dtype=np.int64)
    margin = np.zeros(B)
    certificate = np.zeros(B)
    alpha = np.zeros((B, k))
    y = np.zeros((B, d))
    for b in range(B):
        code[b], margin[b], certificate[b] = _closure_one(
            W[b], centre[b], scale[b], tol, max_pivots, alpha[b], y[b]
        )
    return code, margin, certificate, alpha, y


@njit(cache=True)
def _closure_single(W, centre, scale, tol, max_pivots):
    d, k = W.shape
    alpha = np.zeros(k)
    y = np.zeros(d)
    code, margin, certificate = _closure_one(W, centre, scale, tol, max_pivots, alpha, y)
    return code, margin, certificate, alpha, y


def closure_single(
    W: np.ndarray, centre: np.ndarray, scale: float, tol: float, max_pivots: int = 500
):
    """:func:`batch_closure` of one wrench set W (d, k): (code, margin, certificate, alpha (k,),
    y (d,)), without the batch's arrays (a single call's few microseconds)."""
    return _closure_single(
        np.ascontiguousarray(W, dtype=np.float64),
        np.ascontiguousarray(centre, dtype=np.float64),
        float(scale),
        float(tol),
        max_pivots,
    )


def batch_closure(
    W: np.ndarray, centre: np.ndarray, scale: np.ndarray, tol: float, max_pivots: int = 500
):
    """Certified closure verdicts of wrench sets W (B, d, k) as built (torques about the object
    origin), conditioned here by ``centre`` (B, 3) and ``scale`` (B,) of
    :func:`pingrasp.core._wrench.conditioning`: (code (B,), margin (B,), certificate (B,), alpha (B, k),
    y (B, d)), the last three the witnesses in the conditioned coordinates (the polished internal
    force for closure; the dual, whose separator is -y/|y|, for the rest).

    Codes: :data:`CLOSURE`, :data:`NOT_CLOSURE` and :data:`BOUNDARY` (certified exactly as
    :func:`pingrasp.analysis._gauge.certify` does), :data:`RANK_DOUBTFUL` (the caller's exact rank
    test decides: possibly degenerate), :data:`UNDECIDED` (proxsuite decides).
    """
    args = (
        np.ascontiguousarray(W, dtype=np.float64),
        np.ascontiguousarray(centre, dtype=np.float64),
        np.ascontiguousarray(scale, dtype=np.float64),
        float(tol),
        max_pivots,
    )
    if args[0].shape[0] >= PARALLEL_FROM:
        return _closure_parallel(*args)
    return _closure_serial(*args)
