"""Minimum-norm contact forces and infeasibility certificates, compiled (numba): a least-distance
program and a projection onto a dual cone, both by one Lawson-Hanson NNLS (the derivations are in
the section comments below).

Compiled with ``cache=True``, like :mod:`pingrasp.analysis._simplex` (whose threading layer it
shares).
"""

from __future__ import annotations

import numba
import numpy as np
from numba import njit, prange

from ..core._compiled import condition_into
from ..core._jit import run
from ..tolerances import NNLS_POLISH_RANK, NNLS_RANK, NNLS_ROUNDING, NNLS_ZERO
from ._simplex import PARALLEL_FROM

__all__ = [
    "INFEASIBLE",
    "PIVOT_LIMIT",
    "RANK_DEFICIENT",
    "SOLVED",
    "batch_min_norm_forces",
    "dual_cone_projections",
    "min_norm_forces_single",
]

#: Statuses of the force kernel (:func:`batch_min_norm_forces`): solved, or why not (their own
#: decade, as every kernel family's: see :mod:`pingrasp.analysis._simplex`).
SOLVED, PIVOT_LIMIT, INFEASIBLE, RANK_DEFICIENT = 30, 31, 32, 34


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
    if abs(R_diag[count]) <= NNLS_RANK * largest:
        return False
    _apply_reflector(M, count, qte)
    return True


@njit(cache=True)
def _refactor(Et, passive, first, count, M, R_diag, e, qte) -> bool:
    """The QR of the passive columns again from position ``first`` on (the reflectors of the
    columns before it, which did not change, are kept), and Q^T e."""
    for i in range(M.shape[0]):
        qte[i] = e[i]
    for k in range(first):
        _apply_reflector(M, k, qte)
    for c in range(first, count):
        if not _add_column(Et, passive[c], M, R_diag, qte, c):
            return False
    return True


@njit(cache=True, inline="always")
def _nnls_space(n: int, p: int, m: int) -> int:
    """Floats of scratch :func:`_nnls_into` takes for E^T of n x p (m: the structured scan's)."""
    return p * p + 4 * p + m


@njit(cache=True)
def _nnls_into(Et, e, x, max_iter, space, passive, is_passive, N, cols, vals, structured) -> int:
    """Lawson-Hanson NNLS, min |E x - e| over x >= 0, with E^T given (n x p, rows contiguous) and
    the passive columns' QR updated as columns enter (refactored when one leaves). Returns the
    number of passive-set changes, or -1 at the limit or on numerically dependent columns.
    Scratch: ``space`` (at least :func:`_nnls_space` floats), ``passive`` (n ints) and
    ``is_passive`` (n booleans), so that a batch allocates nothing per grasp.

    ``structured``: E^T is the force LDP's, row a = [(C N)_a, -(C f0)_a] with C's nonzeros in
    ``cols``, ``vals`` (n x w) and N (p - 1 x m): the entering scan E^T rho is then
    :math:`\\sum_t C_{a t} (N^T \\rho_{:q})_{t} + E^T_{a q} \\rho_q`, m (p - 1) + n (w + 1)
    products instead of n p."""
    n, p = Et.shape
    q, m = p - 1, N.shape[1]
    x[:] = 0.0
    is_passive[:n] = False
    count = 0
    M = space[: p * p].reshape((p, p))
    R_diag = space[p * p : p * p + p]
    rho = space[p * p + p : p * p + 2 * p]
    qte = space[p * p + 2 * p : p * p + 3 * p]
    sol = space[p * p + 3 * p : p * p + 4 * p]
    g = space[p * p + 4 * p : p * p + 4 * p + (m if structured else 0)]
    rho[:] = e
    qte[:] = e
    scale = 0.0
    for j in range(n):
        for i in range(p):
            scale = max(scale, abs(Et[j, i]))
    tol = 10.0 * 2.2e-16 * max(p, n) * max(scale, 1.0)
    changes = 0
    for _ in range(max_iter):
        best, enter = tol, -1
        if structured:
            for i in range(m):
                acc = 0.0
                for c in range(q):
                    acc += N[c, i] * rho[c]
                g[i] = acc
        for j in range(n):
            if not is_passive[j]:
                if structured:
                    acc = Et[j, q] * rho[q]
                    for t in range(cols.shape[1]):
                        acc += vals[j, t] * g[cols[j, t]]
                else:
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
            first = count  # the first position whose column changed
            for c in range(count):
                j = passive[c]
                x[j] += step * (sol[c] - x[j])
                if j == blocking or x[j] <= 0.0:
                    x[j] = 0.0
                    is_passive[j] = False
                    first = min(first, c)
                else:
                    passive[kept] = j
                    kept += 1
            count = kept
            changes += 1
            if changes > max_iter or not _refactor(Et, passive, first, count, M, R_diag, e, qte):
                return -1
            if count == 0:
                break
        for i in range(p):
            acc = e[i]
            for c in range(count):
                acc -= Et[passive[c], i] * x[passive[c]]
            rho[i] = acc
    return -1


@njit(cache=True, inline="always")
def _forces_space(d: int, m: int, r: int) -> int:
    """Floats of scratch :func:`_forces_one` takes for a grasp of d wrench rows, m force
    components and r cone rows (its own arrays, then the NNLS's and the polish's)."""
    q = max(m - d, 0)
    p = q + 1
    return 2 * d * m + d + q * m + r * p + p + r + q + _nnls_space(r, p, m) + q * q + 3 * q


@njit(cache=True)
def _forces_one(G, centre, scale, cols, vals, F, f, max_iter, space, passive, is_passive) -> int:
    """Minimum-norm forces of one grasp (see above) into f; a kernel status. G is conditioned on
    the fly (torques about ``centre``, times ``scale``: :mod:`pingrasp.core._wrench`); the cone rows
    are given by their nonzeros (``cols``, ``vals``: r x w). Scratch: ``space`` (at least
    :func:`_forces_space` floats), ``passive`` and ``is_passive`` (r each)."""
    d, m = G.shape
    r, width = cols.shape
    q = m - d
    if q < 0:
        return RANK_DEFICIENT
    p = q + 1
    at = 0
    G_s = space[at : at + d * m].reshape((d, m))
    at += d * m
    M = space[at : at + m * d].reshape((m, d))
    at += m * d
    R_diag = space[at : at + d]
    at += d
    N = space[at : at + q * m].reshape((q, m))  # rows: the null-space basis vectors
    at += q * m
    Et = space[at : at + r * p].reshape((r, p))
    at += r * p
    e = space[at : at + p]
    at += p
    x = space[at : at + r]
    at += r
    z = space[at : at + q]
    at += q
    nnls_space = space[at : at + _nnls_space(r, p, m)]
    at += _nnls_space(r, p, m)
    polish_space = space[at : at + q * q + 3 * q]
    # Householder QR of G_s^T (m x d), G_s = T G.
    condition_into(G, centre, scale, G_s)
    for i in range(m):
        for j in range(d):
            M[i, j] = G_s[j, i]
    largest = 0.0
    for j in range(d):
        for k in range(j):
            _apply_reflector_to_column(M, k, j)
        if not _reflect(M, j, R_diag):
            return RANK_DEFICIENT
        largest = max(largest, abs(R_diag[j]))
    for j in range(d):
        if abs(R_diag[j]) <= NNLS_RANK * largest:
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
    N[:, :] = 0.0
    for c in range(q):
        N[c, d + c] = 1.0
        for j in range(d - 1, -1, -1):
            dot = 0.0
            for i in range(j, m):
                dot += M[i, j] * N[c, i]
            for i in range(j, m):
                N[c, i] -= 2.0 * dot * M[i, j]
    # E^T (r x (q + 1)): row a = [(C N)_a, -(C f0)_a], using only C's nonzeros.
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
            if Et[a, 0] > NNLS_ZERO:  # -(C f0)_a > 0: f0, the only balancing force, leaves a cone
                return INFEASIBLE
        return SOLVED
    e[:] = 0.0
    e[q] = 1.0
    if _nnls_into(Et, e, x, max_iter, nnls_space, passive, is_passive, N, cols, vals, True) < 0:
        return PIVOT_LIMIT
    rho_q = -1.0
    for a in range(r):
        rho_q += Et[a, q] * x[a]
    if -rho_q <= NNLS_ZERO:  # the residual vanished: the cone rows are inconsistent with G f = -F
        return INFEASIBLE
    for c in range(q):
        acc = 0.0
        for a in range(r):
            acc += Et[a, c] * x[a]
        z[c] = acc / -rho_q  # z = -rho[:q] / rho[q] = A^T x / (1 - b^T x)
    _polish(Et, x, z, polish_space)
    for c in range(q):
        for i in range(m):
            f[i] += z[c] * N[c, i]
    return SOLVED


@njit(cache=True)
def _polish(Et, x, z, space) -> None:
    """Re-solve the LDP on the NNLS's active set: z = the least-norm solution of A_a z = b_a
    (rows a with x_a > 0), kept if every row still holds. This removes the rounding of the
    division by rho[q] and leaves an exact KKT point of the force QP. Scratch: ``space``, at
    least q (q + 3) floats."""
    r, p = Et.shape
    q = p - 1
    active = 0
    for a in range(r):
        if x[a] > 0.0:
            active += 1
    if active == 0 or active > q:
        return
    M = space[: q * active].reshape((q, active))  # A_a^T
    b = space[q * q : q * q + active]
    R_diag = space[q * q + q : q * q + q + active]
    v = space[q * q + 2 * q : q * q + 3 * q]
    col = 0
    for a in range(r):
        if x[a] > 0.0:
            for i in range(q):
                M[i, col] = Et[a, i]
            b[col] = Et[a, q]
            col += 1
    largest = 0.0
    for j in range(active):
        for k in range(j):
            _apply_reflector_to_column(M, k, j)
        if not _reflect(M, j, R_diag):
            return
        largest = max(largest, abs(R_diag[j]))
    for j in range(active):
        if abs(R_diag[j]) <= NNLS_POLISH_RANK * largest:
            return  # dependent active rows: keep the NNLS solution
    v[:] = 0.0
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
        if acc < -NNLS_ROUNDING * size:
            return
    for i in range(q):
        z[i] = v[i]


@njit(cache=True)
def _forces_range(G, centre, scale, cols, vals, which, F, max_iter, start, stop, status, f):
    """:func:`_forces_one` of grasps start to stop, with one scratch for them all."""
    d, m = G.shape[1], G.shape[2]
    r = cols.shape[1]
    space = np.empty(_forces_space(d, m, r))
    passive = np.empty(r, dtype=np.int64)
    is_passive = np.empty(r, dtype=np.bool_)
    for b in range(start, stop):
        u = which[b]
        status[b] = _forces_one(
            G[b],
            centre[b],
            scale[b],
            cols[u],
            vals[u],
            F[b],
            f[b],
            max_iter,
            space,
            passive,
            is_passive,
        )


#: Chunks per thread of a parallel batch (a scratch each; several, so that threads that finish
#: early take more).
CHUNKS_PER_THREAD = 8


@njit(cache=True, parallel=True)
def _forces_parallel(G, centre, scale, cols, vals, which, F, max_iter, chunks):
    B, _, m = G.shape
    status = np.zeros(B, dtype=np.int64)
    f = np.zeros((B, m))
    chunks = min(B, chunks)
    for c in prange(chunks):
        start, stop = (c * B) // chunks, ((c + 1) * B) // chunks
        _forces_range(G, centre, scale, cols, vals, which, F, max_iter, start, stop, status, f)
    return status, f


@njit(cache=True)
def _forces_serial(G, centre, scale, cols, vals, which, F, max_iter):
    B, _, m = G.shape
    status = np.zeros(B, dtype=np.int64)
    f = np.zeros((B, m))
    _forces_range(G, centre, scale, cols, vals, which, F, max_iter, 0, B, status, f)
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
    r = C.shape[0]
    space = np.empty(_forces_space(G.shape[0], G.shape[1], r))
    passive, is_passive = np.empty(r, dtype=np.int64), np.empty(r, dtype=np.bool_)
    status = _forces_one(
        G, centre, scale, cols[0], vals[0], F, f, max_iter, space, passive, is_passive
    )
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
    return run(
        _forces_single,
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
    cols, vals = run(sparse_rows, np.ascontiguousarray(C, dtype=np.float64), work=len(G))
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
        chunks = CHUNKS_PER_THREAD * numba.get_num_threads()
        return run(_forces_parallel, *args, chunks, work=G.shape[0])
    return run(_forces_serial, *args, work=G.shape[0])


# --- The infeasibility certificate: the projection onto the dual cone, by NNLS ---------------------
#
# Where no forces balance F, the certificate of record (pingrasp.analysis._force_qp:
# certificate_problem) is u* = argmin |u - F|^2 / 2 s.t. W^T u >= 0. By Moreau's decomposition
# u* = F + W a* with a* = argmin_{a >= 0} |W a + F| (W a* is the projection of -F onto the cone of
# W): the same Lawson-Hanson NNLS, in finitely many steps, with E = W and e = -F.


@njit(cache=True)
def _projection_range(Wt, F, max_iter, start, stop, changes, alpha):
    """The NNLS of the projections start to stop (E = W, e = -F), with one scratch for them all."""
    _, k, d = Wt.shape
    space = np.empty(_nnls_space(k, d, 0) + d)
    e = space[_nnls_space(k, d, 0) :]
    passive = np.empty(k, dtype=np.int64)
    is_passive = np.empty(k, dtype=np.bool_)
    no_rows = np.zeros((0, 0), dtype=np.int64)
    for b in range(start, stop):
        for i in range(d):
            e[i] = -F[b, i]
        changes[b] = _nnls_into(
            Wt[b], e, alpha[b], max_iter, space, passive, is_passive, Wt[b], no_rows, Wt[b], False
        )


@njit(cache=True)
def _projections(Wt, F, max_iter):
    B, k, _ = Wt.shape
    changes = np.zeros(B, dtype=np.int64)
    alpha = np.zeros((B, k))
    _projection_range(Wt, F, max_iter, 0, B, changes, alpha)
    return changes, alpha


@njit(cache=True, parallel=True)
def _projections_parallel(Wt, F, max_iter, chunks):
    B, k, _ = Wt.shape
    changes = np.zeros(B, dtype=np.int64)
    alpha = np.zeros((B, k))
    chunks = min(B, chunks)
    for c in prange(chunks):
        start, stop = (c * B) // chunks, ((c + 1) * B) // chunks
        _projection_range(Wt, F, max_iter, start, stop, changes, alpha)
    return changes, alpha


def dual_cone_projections(W: np.ndarray, F: np.ndarray, max_iter: int = 500):
    r"""The multipliers of the projection of each F (B, d) onto the dual cone of W (B, d, k):
    (passive-set changes (B,), -1 where the NNLS did not finish; alpha (B, k)), with
    :math:`u^\star = F + W \alpha` the certificate and :math:`-W \alpha` the wrench the forces
    :math:`E \alpha` apply."""
    Wt = np.ascontiguousarray(np.swapaxes(W, 1, 2), dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.float64)
    if Wt.shape[0] >= PARALLEL_FROM:
        chunks = CHUNKS_PER_THREAD * numba.get_num_threads()
        return run(_projections_parallel, Wt, F, max_iter, chunks, work=len(Wt))
    return run(_projections, Wt, F, max_iter, work=len(Wt))
