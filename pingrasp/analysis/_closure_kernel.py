"""Force closure with its certification, compiled (numba): the rank screen, the simplex of
:mod:`pingrasp.analysis._simplex` and the checks of its answer, in one pass per wrench set.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..core._compiled import condition_into
from ..core._jit import run
from ..tolerances import GRAM_FULL_RANK, GRAM_TRUSTED, JACOBI_OFF_DIAGONAL
from ._simplex import PARALLEL_FROM, SOLVED, _gauge_one

__all__ = [
    "BOUNDARY",
    "CLOSURE",
    "NOT_CLOSURE",
    "RANK_DOUBTFUL",
    "UNDECIDED",
    "batch_closure",
    "certify_answer",
    "closure_single",
]


# --- Closure with its certification, compiled: rank screen, simplex, certificate checks -----------
#
# The rank screen is _gauge.degenerate_outcomes's cheap screen; the answer's checks are the one
# certifier, certify_answer, which _gauge.certify calls for the answers of the other solvers. The
# symmetric eigenvalues of the small Gram matrices come from cyclic Jacobi rotations (exact to
# rounding for these 6 x 6 and 3 x 3 matrices) instead of one LAPACK call per set. The checks stay
# independent of the simplex: they only read its answer.

#: Codes of batch_closure (their own decade, as every kernel family's: see pingrasp.analysis._simplex).
UNDECIDED, CLOSURE, NOT_CLOSURE, BOUNDARY, RANK_DOUBTFUL = 20, 21, 22, 23, 24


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
        if off <= JACOBI_OFF_DIAGONAL * scale or off == 0.0:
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
def _closure_one(raw, centre, scale, tol, max_pivots, beta, y):
    """(code, margin, certificate) of one wrench set (d, k), conditioned here first; beta then
    holds the polished internal force alpha (closure) and y the dual (its separator is -y/|y|)."""
    d, k = raw.shape
    W = np.empty((d, k))
    condition_into(raw, centre, scale, W)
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
    if not low > GRAM_FULL_RANK * high:
        return RANK_DOUBTFUL, 0.0, 0.0
    status = _gauge_one(W, beta, y, max_pivots)
    if status != SOLVED:
        return UNDECIDED, 0.0, 0.0
    total = 0.0
    for j in range(k):
        total += beta[j]
    margin = 1.0 - total
    if margin > tol:  # sigma_min(W) from W W^T, when it is well above rounding
        lam_low, lam_high = _jacobi_extremes(S)
        if not lam_low > GRAM_TRUSTED * lam_high:
            return UNDECIDED, margin, 0.0
        sigma_min = np.sqrt(lam_low)
        for j in range(k):  # alpha = beta + margin / k, in place
            beta[j] += margin / k
    else:
        sigma_min = 1.0  # unused
    code, certificate = certify_answer(W, margin, beta, y, tol, sigma_min)
    if code == UNDECIDED:
        return UNDECIDED, margin, 0.0
    if code == BOUNDARY:
        return BOUNDARY, margin, 0.0
    return code, margin, certificate


@njit(cache=True)
def certify_answer(W, margin, alpha, y, tol, sigma_min):
    r"""(code, certificate) of a gauge-LP answer on wrenches W (d, k), whichever solver gave it
    (the one certifier: the compiled pass and :func:`pingrasp.analysis._gauge.certify` both call
    it).

    Closure (``margin > tol``): ``alpha`` (k,) is polished in place onto
    :math:`\{W\alpha = 0, \mathbf 1^T\alpha = 1\}` (the least-norm correction, by a Cholesky
    solve) and certified by :math:`\min_j \alpha_j > \|W\alpha\| / \sigma_{\min}(W)`
    (``sigma_min`` given): :data:`CLOSURE`, else :data:`UNDECIDED`. Otherwise the separator
    :math:`u = -y / \|y\|` is certified by :math:`\min_j w_j^T u > 0` (the certificate, -inf
    for y = 0): :data:`NOT_CLOSURE` when also ``margin < -tol``, :data:`UNDECIDED` when not,
    :data:`BOUNDARY` for ``|margin| <= tol``.
    """
    d, k = W.shape
    if margin > tol:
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
                        return UNDECIDED, 0.0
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
        certificate = smallest - np.sqrt(residual) / sigma_min
        return (CLOSURE if certificate > 0.0 else UNDECIDED), certificate
    norm = 0.0
    for i in range(d):
        norm += y[i] * y[i]
    norm = np.sqrt(norm)
    smallest = -np.inf
    if norm > 0.0:
        smallest = np.inf
        for j in range(k):
            acc = 0.0
            for i in range(d):
                acc -= W[i, j] * y[i] / norm
            smallest = min(smallest, acc)
    if margin < -tol:
        return (NOT_CLOSURE if smallest > 0.0 else UNDECIDED), smallest
    return BOUNDARY, smallest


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
    return run(
        _closure_single,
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

    Codes: :data:`CLOSURE`, :data:`NOT_CLOSURE` and :data:`BOUNDARY` (certified by
    :func:`certify_answer`), :data:`RANK_DOUBTFUL` (the caller's exact rank
    test decides: possibly degenerate), :data:`UNDECIDED` (proxsuite decides).
    """
    args = (
        np.ascontiguousarray(W, dtype=np.float64),
        np.ascontiguousarray(centre, dtype=np.float64),
        np.ascontiguousarray(scale, dtype=np.float64),
        float(tol),
        max_pivots,
    )
    kernel = _closure_parallel if args[0].shape[0] >= PARALLEL_FROM else _closure_serial
    return run(kernel, *args, work=args[0].shape[0])
