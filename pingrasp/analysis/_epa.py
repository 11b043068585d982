"""Compiled epsilon (numba): the facets of a wrench hull near the origin, by an expanding polytope.

Ferrari and Canny's :math:`\\epsilon` of a hull :math:`P = \\mathrm{conv}\\{w_j\\}` that holds the
origin inside is the distance from the origin to its boundary,
:math:`\\epsilon = \\min_{\\|u\\| = 1} h_P(u)` with the support function
:math:`h_P(u) = \\max_j u^T w_j`. Only the facets near the origin decide it, so instead of the
whole hull (qhull) this grows a polytope :math:`Q \\subseteq P` from the inside, as the expanding
polytope algorithm (EPA, which coal runs in 3-D for penetration depths) does, in any dimension d:

1. :math:`Q` starts as a d-simplex of support points (each the farther of the supports in
   :math:`\\pm u`, u orthogonal to the affine hull so far); its centroid c orients every facet
   plane :math:`n^T x = o` (unit n, :math:`n^T c < o`). Points are divided by their size first.
2. Take the facet of smallest offset o (the one nearest the origin, negative while the origin is
   still outside Q) and the support point :math:`w_s` in its normal. If
   :math:`h_P(n) = n^T w_s \\le o + \\tau`, the facet is a facet of P up to the tolerance
   :math:`\\tau`, and :math:`\\epsilon = o` (0 when :math:`o \\le \\tau`: the origin is not inside).
3. Otherwise add :math:`w_s` (beneath-beyond): find the facets it sees by a search over facet
   neighbours from the nearest one, delete them, and join :math:`w_s` to each horizon ridge (a
   ridge between a seen and an unseen facet). A new facet's plane holds its ridge, so its normal
   is the combination of the two old normals there that also holds :math:`w_s`; it is checked on
   every vertex of the facet, and recomputed by Householder reflections where the check fails.
   The new facets are linked to each other through their ridges (sorted keys). Go to 2.

Why it is exact: Q only grows inside P, so :math:`\\min_u h_Q(u) \\le \\epsilon`, and at the end the
origin is inside Q with :math:`\\min_u h_Q(u) = o`; the support of P in the facet's normal bounds
:math:`\\epsilon \\le h_P(n) \\le o + \\tau`. Each step adds a new vertex beyond the polytope, so
it ends after at most N steps (for a Minkowski sum, at most its number of vertices; more than 2,048
is declined). With ``certify`` every vertex of the final Q is checked against every one of its
facets (the facets then bound Q itself, not a mis-built surface); a failed check, a flat new facet,
a non-manifold horizon or too many vertices return a status other than :data:`OK`, and the caller
uses qhull.

Compiled with ``cache=True``: about 7 s the first time in a fresh environment (4 s more for the
parallel batch), then loaded from the cache.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

__all__ = ["DEGENERATE", "NOT_INSIDE", "OK", "batch_epa_epsilon", "epa_epsilon"]

#: Statuses of :func:`epa_epsilon`.
OK, NOT_INSIDE, DEGENERATE = 0, 1, 2

# Bits per vertex index in a ridge key: (d - 1) indices of 11 bits fit an int64 up to d = 6.
_BITS = 11
_MAX_POINTS = 1 << _BITS


@njit(cache=True)
def _plane(W, vertices, c, normal, A, beta, scale):
    """The plane :math:`n^T x = o` through the d points ``W[vertices]``, unit n with
    :math:`n^T c < o`; writes n into ``normal`` and returns o (NaN when the points are flat).

    n spans the null space of the (d-1) x d edge matrix M: with Householder reflections
    :math:`H_0 \\cdots H_{d-2} M^T = R`, it is :math:`H_0 \\cdots H_{d-2} e_{d-1}`.
    """
    d = W.shape[1]
    m = d - 1
    v0 = vertices[0]
    for r in range(m):
        for j in range(d):
            A[j, r] = W[vertices[r + 1], j] - W[v0, j]
    for k in range(m):
        sigma = 0.0
        for i in range(k, d):
            sigma += A[i, k] * A[i, k]
        alpha = np.sqrt(sigma)
        if alpha <= 1e-12 * scale:
            return np.nan
        if A[k, k] > 0.0:
            alpha = -alpha
        A[k, k] -= alpha  # v = a - alpha e_k, kept in column k
        length = 0.0
        for i in range(k, d):
            length += A[i, k] * A[i, k]
        beta[k] = 2.0 / length
        for col in range(k + 1, m):
            dot = 0.0
            for i in range(k, d):
                dot += A[i, k] * A[i, col]
            dot *= beta[k]
            for i in range(k, d):
                A[i, col] -= dot * A[i, k]
    for i in range(d - 1):
        normal[i] = 0.0
    normal[d - 1] = 1.0
    for k in range(m - 1, -1, -1):
        dot = 0.0
        for i in range(k, d):
            dot += A[i, k] * normal[i]
        dot *= beta[k]
        for i in range(k, d):
            normal[i] -= dot * A[i, k]
    offset = 0.0
    for k in range(d):
        for j in range(d):
            offset += normal[j] * W[vertices[k], j]
    offset /= d
    side = 0.0
    for j in range(d):
        side += normal[j] * c[j]
    if side > offset:
        for j in range(d):
            normal[j] = -normal[j]
        offset = -offset
    return offset


@njit(cache=True)
def _support(W, starts, minkowski, u, out):
    """The support point of the hull in direction u into ``out``; returns :math:`u^T` out.

    Points: the row of W farthest along u. Minkowski sum of the groups ``W[starts[i]:starts[i+1]]``
    (each with the origin): the sum of each group's farthest row, or of nothing when none is ahead.
    """
    d = W.shape[1]
    for j in range(d):
        out[j] = 0.0
    if not minkowski:
        best, pick = -np.inf, 0
        for i in range(W.shape[0]):
            value = 0.0
            for j in range(d):
                value += u[j] * W[i, j]
            if value > best:
                best, pick = value, i
        for j in range(d):
            out[j] = W[pick, j]
    else:
        for g in range(starts.shape[0] - 1):
            best, pick = 0.0, -1
            for i in range(starts[g], starts[g + 1]):
                value = 0.0
                for j in range(d):
                    value += u[j] * W[i, j]
                if value > best:
                    best, pick = value, i
            if pick >= 0:
                for j in range(d):
                    out[j] += W[pick, j]
    total = 0.0
    for j in range(d):
        total += u[j] * out[j]
    return total


@njit(cache=True)
def _initial_simplex(W, starts, minkowski, V, scale):
    """A d-simplex of support points into ``V[:d + 1]``: each new vertex is the support point, in
    +u or -u, farther from the affine hull so far, u the coordinate axis with the largest part
    orthogonal to that hull. False when the hull is flat (no width in some such u)."""
    d = W.shape[1]
    basis = np.zeros((d, d))
    u = np.zeros(d)
    plus = np.empty(d)
    minus = np.empty(d)
    u[0] = 1.0
    _support(W, starts, minkowski, u, V[0])
    for k in range(d):
        best, axis = -1.0, 0
        for a in range(d):  # the axis least explained by the basis so far
            length = 1.0
            for q in range(k):
                length -= basis[q, a] ** 2
            if length > best:
                best, axis = length, a
        for j in range(d):  # u: that axis with the basis projected out
            u[j] = 1.0 if j == axis else 0.0
        for q in range(k):
            for j in range(d):
                u[j] -= basis[q, axis] * basis[q, j]
        norm = 0.0
        for j in range(d):
            norm += u[j] * u[j]
        norm = np.sqrt(norm)
        for j in range(d):
            u[j] /= norm
        base = 0.0
        for j in range(d):
            base += u[j] * V[0, j]
        high = _support(W, starts, minkowski, u, plus)
        for j in range(d):
            u[j] = -u[j]
        low = -_support(W, starts, minkowski, u, minus)
        if max(high - base, base - low) <= 1e-9 * scale:
            return False
        chosen = plus if high - base >= base - low else minus
        for j in range(d):
            V[k + 1, j] = chosen[j]
            u[j] = chosen[j] - V[0, j]
        for q in range(k):  # Gram-Schmidt on the new edge
            dot = 0.0
            for j in range(d):
                dot += basis[q, j] * u[j]
            for j in range(d):
                u[j] -= dot * basis[q, j]
        norm = 0.0
        for j in range(d):
            norm += u[j] * u[j]
        norm = np.sqrt(norm)
        if norm <= 1e-9 * scale:
            return False
        for j in range(d):
            basis[k, j] = u[j] / norm
    return True


@njit(cache=True)
def _ridge_key(verts, f, skip_a, skip_b, d):
    """Key of facet f's vertex ids other than positions ``skip_a`` and ``skip_b`` (ascending)."""
    key = 0
    shift = 0
    for k in range(d):
        if k != skip_a and k != skip_b:
            key |= verts[f, k] << shift
            shift += _BITS
    return key


@njit(cache=True)
def epa_epsilon(W, starts, minkowski, tol, certify, normal_out):
    """Epsilon of a hull about the origin (module docstring).

    Args:
        W: the points (N, d), 2 <= d <= 6.
        starts: group boundaries of the Minkowski sum (n + 1,), read only when ``minkowski``.
        minkowski: the hull is the Minkowski sum of each group's hull with the origin (the Linf
            grasp wrench space), not the hull of the points (L1).
        tol: relative tolerance :math:`\\tau / s` of the support test, s = max |W| (L1) or the
            sum over groups of their max |W| (Linf).
        certify: check every vertex of the final polytope against every facet.
        normal_out: receives the unit normal of the nearest facet (d,).

    Returns:
        ``(epsilon, facets built, status)``; epsilon is 0 unless the status is :data:`OK`.
    """
    N, d = W.shape
    scale = 0.0
    if minkowski:
        for g in range(starts.shape[0] - 1):
            group = 0.0
            for i in range(starts[g], starts[g + 1]):
                for j in range(d):
                    group = max(group, abs(W[i, j]))
            scale += group
    else:
        for i in range(N):
            for j in range(d):
                scale = max(scale, abs(W[i, j]))
    if d < 2 or d > 6 or N == 0 or not scale > 0.0 or not np.isfinite(scale):
        return 0.0, 0, DEGENERATE
    # Work on the points divided by their size (no square over- or underflows at 1e+-200); the
    # answer is multiplied back at the end.
    size = scale
    normalised = np.empty((N, d))
    for i in range(N):
        for j in range(d):
            normalised[i, j] = W[i, j] / size
    W = normalised
    scale = 1.0
    tau = tol
    cap_v = 64
    V = np.empty((cap_v, d))
    if not _initial_simplex(W, starts, minkowski, V, scale):
        return 0.0, 0, DEGENERATE
    n_v = d + 1
    c = np.zeros(d)
    for k in range(d + 1):
        for j in range(d):
            c[j] += V[k, j] / (d + 1)
    cap = 256
    verts = np.empty((cap, d), dtype=np.int64)
    nbr = np.empty((cap, d), dtype=np.int64)
    normals = np.empty((cap, d))
    offsets = np.empty(cap)
    alive = np.zeros(cap, dtype=np.bool_)
    seen = _grow_steps(np.empty(0, dtype=np.int64), cap)  # the step a facet was last tested
    side = np.empty(cap)  # its signed distance to that step's new vertex
    work = np.empty((d, d))
    beta = np.empty(d)
    point = np.empty(d)
    # Facet f of the simplex omits vertex f; across its ridge opposite vertex v lies facet v.
    for f in range(d + 1):
        m = 0
        for v in range(d + 1):
            if v != f:
                verts[f, m] = v
                nbr[f, m] = v
                m += 1
        offsets[f] = _plane(V, verts[f], c, normals[f], work, beta, scale)
        if np.isnan(offsets[f]):
            return 0.0, 0, DEGENERATE
        alive[f] = True
    count = d + 1
    built = count
    stack = np.empty(cap, dtype=np.int64)
    visible = np.empty(cap, dtype=np.int64)
    h_facet = np.empty(cap, dtype=np.int64)
    h_pos = np.empty(cap, dtype=np.int64)
    h_other = np.empty(cap, dtype=np.int64)
    max_steps = N + 1 if not minkowski else 4096
    for step in range(max_steps):
        nearest, low = -1, np.inf
        for f in range(count):
            if alive[f] and offsets[f] < low:
                nearest, low = f, offsets[f]
        high = _support(W, starts, minkowski, normals[nearest], point)
        if high - low <= tau:
            for j in range(d):
                normal_out[j] = normals[nearest, j]
            if certify:
                for f in range(count):
                    if alive[f]:
                        for i in range(n_v):
                            value = -offsets[f]
                            for j in range(d):
                                value += normals[f, j] * V[i, j]
                            if value > tau:
                                return 0.0, built, DEGENERATE
            if low <= tau:
                return 0.0, built, NOT_INSIDE
            return low * size, built, OK
        for i in range(n_v):  # a vertex beyond a facet of its own hull: mis-built
            same = True
            for j in range(d):
                if V[i, j] != point[j]:
                    same = False
                    break
            if same:
                return 0.0, built, DEGENERATE
        if n_v == cap_v:
            cap_v *= 2
            V = _grow_rows(V, cap_v)
        if n_v >= _MAX_POINTS:
            return 0.0, built, DEGENERATE
        for j in range(d):
            V[n_v, j] = point[j]
        s = n_v
        n_v += 1
        # The facets s sees, by a search from the nearest one over neighbours; the ridges
        # between a seen and an unseen facet are the horizon.
        n_visible, n_horizon, top = 0, 0, 0
        seen[nearest] = step
        side[nearest] = high - low
        stack[top] = nearest
        top += 1
        while top > 0:
            top -= 1
            f = stack[top]
            visible[n_visible] = f
            n_visible += 1
            for k in range(d):
                g = nbr[f, k]
                if seen[g] != step:
                    seen[g] = step
                    value = -offsets[g]
                    for j in range(d):
                        value += normals[g, j] * point[j]
                    side[g] = value
                    if value > tau:
                        stack[top] = g
                        top += 1
                if side[g] <= tau:
                    h_facet[n_horizon] = f
                    h_pos[n_horizon] = k
                    h_other[n_horizon] = g
                    n_horizon += 1
        if count + n_horizon > cap:  # grow every per-facet array
            cap = 2 * (count + n_horizon)
            verts = _grow_rows(verts, cap)
            nbr = _grow_rows(nbr, cap)
            normals = _grow_rows(normals, cap)
            offsets = _grow_vector(offsets, cap)
            side = _grow_vector(side, cap)
            alive = _grow_vector(alive, cap)
            seen = _grow_steps(seen, cap)
            stack = np.empty(cap, dtype=np.int64)
            visible = _grow_steps(visible, cap)
            h_facet = _grow_steps(h_facet, cap)
            h_pos = _grow_steps(h_pos, cap)
            h_other = _grow_steps(h_other, cap)
        for v in range(n_visible):
            alive[visible[v]] = False
        first = count
        for h in range(n_horizon):
            f, k, g = h_facet[h], h_pos[h], h_other[h]
            nf = count
            m = 0
            for q in range(d):
                if q != k:
                    verts[nf, m] = verts[f, q]
                    m += 1
            verts[nf, d - 1] = s  # the newest id is the largest: the order stays ascending
            nbr[nf, d - 1] = g
            for q in range(d):
                if nbr[g, q] == f:
                    nbr[g, q] = nf
            # The new plane holds the ridge, so its normal is in the span of the two normals
            # there; the combination that also holds s (then checked on every vertex):
            # n = side_f n_g - side_g n_f.
            a, b = side[f], side[g]
            norm = 0.0
            for j in range(d):
                normals[nf, j] = a * normals[g, j] - b * normals[f, j]
                norm += normals[nf, j] ** 2
            norm = np.sqrt(norm)
            exact = norm > 0.0
            if exact:
                offset = 0.0
                for j in range(d):
                    normals[nf, j] /= norm
                    offset += normals[nf, j] * V[s, j]
                inner = -offset
                for j in range(d):
                    inner += normals[nf, j] * c[j]
                exact = inner < 0.0
                for q in range(d - 1):
                    if exact:
                        value = -offset
                        for j in range(d):
                            value += normals[nf, j] * V[verts[nf, q], j]
                        exact = abs(value) <= 1e-14 * scale
                offsets[nf] = offset
            if not exact:
                offsets[nf] = _plane(V, verts[nf], c, normals[nf], work, beta, scale)
                if np.isnan(offsets[nf]):
                    return 0.0, built, DEGENERATE
            alive[nf] = True
            count += 1
            built += 1
        # Link the new facets to each other: across the ridge opposite vertex q of a new facet
        # (a ridge through s) lies the new facet with the same other d - 2 vertices.
        n_new = count - first
        keys = np.empty(n_new * (d - 1), dtype=np.int64)
        for i in range(n_new):
            for q in range(d - 1):
                keys[i * (d - 1) + q] = _ridge_key(verts, first + i, q, d - 1, d)
        order = _argsort(keys)
        i = 0
        while i < order.shape[0]:
            if i + 1 >= order.shape[0] or keys[order[i + 1]] != keys[order[i]]:
                return 0.0, built, DEGENERATE
            if i + 2 < order.shape[0] and keys[order[i + 2]] == keys[order[i]]:
                return 0.0, built, DEGENERATE
            a_i, b_i = order[i], order[i + 1]
            nbr[first + a_i // (d - 1), a_i % (d - 1)] = first + b_i // (d - 1)
            nbr[first + b_i // (d - 1), b_i % (d - 1)] = first + a_i // (d - 1)
            i += 2
    return 0.0, built, DEGENERATE


# Growing and sorting by explicit loops: NumPy slicing and argsort compile to far more code
# (12 s of compilation before, for these few lines).


@njit(cache=True)
def _grow_rows(A, rows):
    """A copy of the 2-D array A with ``rows`` rows (the new ones zero)."""
    grown = np.zeros((rows, A.shape[1]), dtype=A.dtype)
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            grown[i, j] = A[i, j]
    return grown


@njit(cache=True)
def _grow_vector(a, size):
    """A copy of the vector a with ``size`` entries (the new ones zero: False for flags)."""
    grown = np.zeros(size, dtype=a.dtype)
    for i in range(a.shape[0]):
        grown[i] = a[i]
    return grown


@njit(cache=True)
def _grow_steps(a, size):
    """An int64 copy of a, grown to ``size`` with -1 (the "never" step, or no index)."""
    grown = np.empty(size, dtype=np.int64)
    for i in range(size):
        grown[i] = a[i] if i < a.shape[0] else -1
    return grown


@njit(cache=True)
def _argsort(keys):
    """Indices that sort ``keys`` (Shell sort, Ciura's gaps: these lists hold tens of keys)."""
    n = keys.shape[0]
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        order[i] = i
    for gap in (701, 301, 132, 57, 23, 10, 4, 1):
        for i in range(gap, n):
            moving = order[i]
            key = keys[moving]
            j = i
            while j >= gap and keys[order[j - gap]] > key:
                order[j] = order[j - gap]
                j -= gap
            order[j] = moving
    return order


@njit(cache=True, parallel=True)
def _batch_parallel(W, starts, minkowski, tol, certify, eps, normals, facets, status):
    for b in prange(W.shape[0]):
        eps[b], facets[b], status[b] = epa_epsilon(
            W[b], starts, minkowski, tol, certify, normals[b]
        )


@njit(cache=True)
def _batch_serial(W, starts, minkowski, tol, certify, eps, normals, facets, status):
    for b in range(W.shape[0]):
        eps[b], facets[b], status[b] = epa_epsilon(
            W[b], starts, minkowski, tol, certify, normals[b]
        )


def batch_epa_epsilon(
    W: np.ndarray,
    *,
    groups: int = 0,
    tol: float = 1e-12,
    certify: bool = True,
    parallel: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`epa_epsilon` of each point set ``W`` (B, N, d): of their hulls (L1), or with
    ``groups`` n > 0 of the Minkowski sum of n equal groups of N / n consecutive points (Linf).

    Returns:
        ``(epsilon (B,), nearest facet normal (B, d), facets built (B,), status (B,))``.
    """
    W = np.ascontiguousarray(W, dtype=float)
    B, N, d = W.shape
    starts = np.linspace(0, N, groups + 1).astype(np.int64) if groups else np.zeros(1, np.int64)
    eps = np.zeros(B)
    normals = np.zeros((B, d))
    facets = np.zeros(B, dtype=np.int64)
    status = np.zeros(B, dtype=np.int64)
    run = _batch_parallel if parallel else _batch_serial
    run(W, starts, groups > 0, tol, certify, eps, normals, facets, status)
    return eps, normals, facets, status
