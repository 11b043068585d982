"""The closure LP by a two-phase simplex, compiled (numba) and batched.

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

from ..core._jit import run
from ..tolerances import SIMPLEX_PIVOT, SIMPLEX_TIE, SIMPLEX_ZERO

# GNU OpenMP, numba's default threading layer where it is installed, aborts a process that forks
# after using it ("fork() called from a process already using GNU OpenMP"): batches scored before
# a ProcessPoolExecutor forks would kill it. The workqueue layer is fork-safe; a user's own choice
# (NUMBA_THREADING_LAYER) is kept.
if "NUMBA_THREADING_LAYER" not in os.environ:
    numba.config.THREADING_LAYER = "workqueue"  # type: ignore[attr-defined]

__all__ = ["INFEASIBLE", "PARALLEL_FROM", "PIVOT_LIMIT", "REDUNDANT", "SOLVED", "batch_gauge"]

#: Statuses of the simplex (:func:`batch_gauge`): solved, or why not. Each kernel family has its
#: own decade of codes (simplex 1x, closure 2x, NNLS 3x, cone gauge 4x, expanding polytope 5x), so
#: a code read by the wrong family never passes for one of its own.
SOLVED, PIVOT_LIMIT, INFEASIBLE, REDUNDANT = 10, 11, 12, 13

_EPS = SIMPLEX_ZERO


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
                if ratio < best - SIMPLEX_TIE or (
                    abs(ratio - best) <= SIMPLEX_TIE and basis[i] < basis[row]
                ):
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
    if -T[d, k + d] > SIMPLEX_PIVOT * max(1.0, np.abs(T[:d, k + d]).max()):
        return INFEASIBLE
    # Drive artificials out of the basis (at zero level); a row with no structural entry is
    # redundant: the centred wrenches do not have rank d.
    for i in range(d):
        if basis[i] >= k:
            col = -1
            for j in range(k):
                if abs(T[i, j]) > SIMPLEX_PIVOT:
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
    return SOLVED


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
    kernel = _gauge_parallel if W.shape[0] >= PARALLEL_FROM else _gauge_serial
    return run(kernel, W, max_pivots, work=W.shape[0])
