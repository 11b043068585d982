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

The same polytope runs on any set given by its support function (:func:`expand`): the Minkowski
sum of point groups (Linf), and the exact friction-cone sections of
:mod:`pingrasp.analysis.cones` and their sum, whose support points are computed in closed form.
There the set is curved, so the polytope refines towards the nearest boundary point; a cone
section is flat (a disc in a plane of wrench space), so a facet in whose plane the new point lies
to 1e-13 counts as seen, and the steps whose new facets would not be sound (a flat facet, a ridge
not shared by exactly two of them, a facet nearer than the nearest one: a sliver of rounding) are
tried again with strict visibility, then left undone, the polytope returned as it stood with
status :data:`LIMIT`. Its bounds do not need convexity: the facets are a closed surface of exact
support points around the origin, so the nearest facet's offset bounds epsilon from below, and
the support in its normal bounds it from above. In gauge mode the polytope, shifted by a point c
inside the set, finds where the ray from c through the origin leaves the set (force closure).

Compiled with ``cache=True``: about 7 s the first time in a fresh environment (4 s more for the
parallel batch), then loaded from the cache.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..core._jit import run
from ..tolerances import EPA_COPLANAR, EPA_EXACT, EPA_FLAT, EPA_TOL, ROUNDING

__all__ = [
    "CONES",
    "CONE_SUMS",
    "DEGENERATE",
    "LIMIT",
    "MINKOWSKI",
    "NOT_INSIDE",
    "OK",
    "POINTS",
    "batch_epa_epsilon",
    "epa_epsilon",
    "expand",
    "set_size",
]

#: Statuses of :func:`expand` and :func:`epa_epsilon` (their own decade, as every kernel family's:
#: see :mod:`pingrasp.analysis._simplex`).
OK, NOT_INSIDE, DEGENERATE, LIMIT = 50, 51, 52, 53

#: Sets :func:`expand` grows into: the hull of points, the Minkowski sum of groups of points (each
#: with the origin), the hull of exact friction-cone sections, the Minkowski sum of the sections.
POINTS, MINKOWSKI, CONES, CONE_SUMS = 0, 1, 2, 3

# Distance (relative to the set's size) within which a support point counts as in a facet's plane.
_COPLANAR = EPA_COPLANAR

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
        if alpha <= ROUNDING * scale:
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
def _norm3(x, y, z):
    """:math:`\\sqrt{x^2 + y^2 + z^2}` without over- or underflow (max-norm first)."""
    big = max(abs(x), abs(y), abs(z))
    if big == 0.0 or not np.isfinite(big):
        return big
    x, y, z = x / big, y / big, z / big
    return big * np.sqrt(x * x + y * y + z * z)


@njit(cache=True)
def _cone_support(C, i, u, out, force):
    """Support of contact i's cone section (row i of the cone table C) in direction u: writes the
    wrench into ``out`` (6,) and its force and torsion into ``force`` (4,); returns :math:`u^T` out.

    With :math:`v = u_f + u_\\tau \\times p` (so that :math:`u^T [f; p \\times f] = v^T f`), the
    section :math:`\\{a n + t : t \\perp n, |t| \\le r\\} \\times [-g, g]` has the support
    :math:`a\\, v^T n + r \\|v - (v^T n) n\\| + g\\, |u_\\tau^T n|`, attained at
    :math:`f = a n + r\\, v_t / \\|v_t\\|` and the torsion :math:`g \\operatorname{sign}(u_\\tau^T n)`.
    """
    px, py, pz = C[i, 0], C[i, 1], C[i, 2]
    nx, ny, nz = C[i, 3], C[i, 4], C[i, 5]
    a, r, g = C[i, 6], C[i, 7], C[i, 8]
    vx = u[0] + u[4] * pz - u[5] * py
    vy = u[1] + u[5] * px - u[3] * pz
    vz = u[2] + u[3] * py - u[4] * px
    vn = vx * nx + vy * ny + vz * nz
    tx, ty, tz = vx - vn * nx, vy - vn * ny, vz - vn * nz
    # Once more: where v is nearly along n, t is mostly rounding and not yet tangent (any point
    # of the circle is then a support point, but it must be on the circle).
    tn = tx * nx + ty * ny + tz * nz
    tx, ty, tz = tx - tn * nx, ty - tn * ny, tz - tn * nz
    length = _norm3(tx, ty, tz)
    fx, fy, fz = a * nx, a * ny, a * nz
    if r > 0.0 and length > 0.0:
        fx += r * tx / length
        fy += r * ty / length
        fz += r * tz / length
    q = u[3] * nx + u[4] * ny + u[5] * nz
    s = 0.0
    if g > 0.0 and q != 0.0:
        s = g if q > 0.0 else -g
    out[0], out[1], out[2] = fx, fy, fz
    out[3] = py * fz - pz * fy + s * nx
    out[4] = pz * fx - px * fz + s * ny
    out[5] = px * fy - py * fx + s * nz
    force[0], force[1], force[2], force[3] = fx, fy, fz, s
    total = 0.0
    for j in range(6):
        total += u[j] * out[j]
    return total


@njit(cache=True)
def _support(W, starts, mode, shift, u, out, source):
    """The support point of the set in direction u, less ``shift``, into ``out``; returns
    :math:`u^T` out. ``source`` (5,) receives, for the cone hull, the contact and its force.

    :data:`POINTS`: the row of W farthest along u. :data:`MINKOWSKI`: the Minkowski sum of the
    groups ``W[starts[i]:starts[i+1]]`` (each with the origin), the sum of each group's farthest row
    (or of nothing when none is ahead). :data:`CONES`: W is the cone table (one row per contact:
    point, unit normal, normal force a, friction radius r, torsion g) and the set the hull of the
    sections, the farthest section's support point. :data:`CONE_SUMS`: the Minkowski sum of the
    hulls of each section with the origin.
    """
    d = out.shape[0]
    for j in range(d):
        out[j] = 0.0
    if mode == POINTS:
        best, pick = -np.inf, 0
        for i in range(W.shape[0]):
            value = 0.0
            for j in range(d):
                value += u[j] * W[i, j]
            if value > best:
                best, pick = value, i
        for j in range(d):
            out[j] = W[pick, j]
    elif mode == MINKOWSKI:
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
    else:
        point = np.empty(6)
        force = np.empty(4)
        best = -np.inf
        for i in range(W.shape[0]):
            value = _cone_support(W, i, u, point, force)
            if mode == CONES:
                if value > best:
                    best = value
                    for j in range(6):
                        out[j] = point[j]
                    source[0] = i
                    for j in range(4):
                        source[j + 1] = force[j]
            elif value > 0.0:
                for j in range(6):
                    out[j] += point[j]
    total = 0.0
    for j in range(d):
        out[j] -= shift[j]
        total += u[j] * out[j]
    return total


@njit(cache=True)
def _initial_simplex(W, starts, mode, shift, d, V, VS, scale):
    """A d-simplex of support points into ``V[:d + 1]``: each new vertex is the support point, in
    +u or -u, farther from the affine hull so far, u the coordinate axis with the largest part
    orthogonal to that hull. False when the hull is flat (no width in some such u)."""
    basis = np.zeros((d, d))
    u = np.zeros(d)
    plus = np.empty(d)
    minus = np.empty(d)
    plus_source = np.zeros(5)
    minus_source = np.zeros(5)
    u[0] = 1.0
    _support(W, starts, mode, shift, u, V[0], VS[0])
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
        high = _support(W, starts, mode, shift, u, plus, plus_source)
        for j in range(d):
            u[j] = -u[j]
        low = -_support(W, starts, mode, shift, u, minus, minus_source)
        if max(high - base, base - low) <= EPA_FLAT * scale:
            return False
        chosen = plus if high - base >= base - low else minus
        chosen_source = plus_source if high - base >= base - low else minus_source
        for j in range(5):
            VS[k + 1, j] = chosen_source[j]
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
        if norm <= EPA_FLAT * scale:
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
def set_size(W, starts, mode):
    """The size s of the set that the tolerances are relative to: max |W| (points), the sum of the
    groups' max |W| (Minkowski sums), or the largest section's :math:`(a + r)(1 + |p|) + g` (cones;
    their sum for :data:`CONE_SUMS`)."""
    scale = 0.0
    if mode == MINKOWSKI:
        for g in range(starts.shape[0] - 1):
            group = 0.0
            for i in range(starts[g], starts[g + 1]):
                for j in range(W.shape[1]):
                    group = max(group, abs(W[i, j]))
            scale += group
    elif mode == POINTS:
        for i in range(W.shape[0]):
            for j in range(W.shape[1]):
                scale = max(scale, abs(W[i, j]))
    else:
        for i in range(W.shape[0]):
            lever = 1.0 + _norm3(W[i, 0], W[i, 1], W[i, 2])
            value = (abs(W[i, 6]) + abs(W[i, 7])) * lever + abs(W[i, 8])
            scale = scale + value if mode == CONE_SUMS else max(scale, value)
    return scale


@njit(cache=True)
def epa_epsilon(W, starts, minkowski, tol, certify, normal_out):
    """Epsilon of a point hull (or Minkowski sum) about the origin: :func:`expand` without the
    bounds. Returns ``(epsilon, facets built, status)``; epsilon is 0 unless the status is
    :data:`OK`."""
    d = W.shape[1]
    low, _, built, status, _, _, _, _ = expand(
        W,
        starts,
        MINKOWSKI if minkowski else POINTS,
        d,
        np.zeros(d),
        False,
        tol,
        certify,
        normal_out,
    )
    return (low if status == OK else 0.0), built, status


@njit(cache=True)
def expand(W, starts, mode, d, shift, gauge, tol, certify, normal_out):
    """The expanding polytope (module docstring) on a set given by its support function.

    Args:
        W: the points (N, d), 2 <= d <= 6, or the cone table (n, 9) of :func:`_support`.
        starts: group boundaries of the Minkowski sum (n + 1,), read only for :data:`MINKOWSKI`.
        mode: :data:`POINTS`, :data:`MINKOWSKI`, :data:`CONES` or :data:`CONE_SUMS`.
        d: the dimension of the wrench space (6 for the cone modes).
        shift: a point c (d,) the set is translated by (-c); the zero vector but in gauge mode.
        gauge: find where the ray from c towards the origin leaves the set instead of the facet
            nearest c: once c is inside the polytope, the facet taken is the one the ray meets.
        tol: relative tolerance :math:`\\tau / s` of the support test (s of :func:`set_size`).
        certify: check every vertex of the final polytope against every facet.
        normal_out: receives the unit normal of the deciding facet (d,).

    Returns:
        ``(low, high, facets built, status, vertices, their sources, vertex count, the deciding
        facet's vertices)``. Nearest mode: the signed distance ``low`` of the nearest facet
        (:math:`\\epsilon` when OK) and ``high``, the set's support in its normal, so that
        :math:`\\epsilon \\in [low, high]` once the origin is inside. Gauge mode: the ray parameters
        :math:`t_{low} \\le t^\\star \\le t_{high}` where the ray :math:`c - t c` leaves the set (the
        origin is at t = 1; ``inf`` when c is the origin). :data:`LIMIT`: the polytope stopped
        growing (a support point repeated, or 2,048 vertices) before the tolerance; the bounds hold
        and are certified. Sources (cone hull only): the contact of each vertex and its force.
    """
    N = W.shape[0]
    scale = set_size(W, starts, mode)
    nothing = np.zeros((1, d))
    no_source = np.zeros((1, 5))
    no_facet = np.zeros(d, dtype=np.int64)
    if d < 2 or d > 6 or N == 0 or not scale > 0.0 or not np.isfinite(scale):
        return 0.0, 0.0, 0, DEGENERATE, nothing, no_source, 0, no_facet
    # Work on the set divided by its size (no square over- or underflows at 1e+-200); the answer
    # is multiplied back at the end. Cone sections scale with (a, r, g); the points stay.
    size = scale
    normalised = np.empty((N, W.shape[1]))
    for i in range(N):
        for j in range(W.shape[1]):
            normalised[i, j] = W[i, j] if (mode >= CONES and j < 6) else W[i, j] / size
    W = normalised
    shift = shift / size
    scale = 1.0
    tau = tol
    ray = -shift
    ray_length = 0.0
    for j in range(d):
        ray_length += ray[j] * ray[j]
    cap_v = 64
    V = np.empty((cap_v, d))
    VS = np.zeros((cap_v, 5))
    if not _initial_simplex(W, starts, mode, shift, d, V, VS, scale):
        return 0.0, 0.0, 0, DEGENERATE, nothing, no_source, 0, no_facet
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
            return 0.0, 0.0, 0, DEGENERATE, nothing, no_source, 0, no_facet
        alive[f] = True
    count = d + 1
    built = count
    stack = np.empty(cap, dtype=np.int64)
    visible = np.empty(cap, dtype=np.int64)
    h_facet = np.empty(cap, dtype=np.int64)
    h_pos = np.empty(cap, dtype=np.int64)
    h_other = np.empty(cap, dtype=np.int64)
    max_steps = N + 1 if mode == POINTS else 4096
    # A cone section is flat (a disc in a plane of wrench space), so its support points are
    # coplanar: a facet in whose plane the new point lies (to the tolerance) is taken as seen,
    # and the face is triangulated afresh, instead of joining 4 points of one disc into a flat
    # facet. Point sets keep strict visibility.
    visible_above = tau if mode < CONES else -_COPLANAR
    source = np.zeros(5)
    unsound = False
    for step in range(max_steps):
        nearest, low, _ = _pick(normals, offsets, alive, count, gauge, ray)
        high_value = _support(W, starts, mode, shift, normals[nearest], point, source)
        inside = gauge and low > 0.0  # c inside Q: the ray's facet, in ray parameters
        if inside and ray_length == 0.0:  # c is the origin
            return np.inf, np.inf, built, OK, V[:n_v], VS[:n_v], n_v, verts[nearest].copy()
        along = 0.0
        if inside:
            for j in range(d):
                along += normals[nearest, j] * ray[j]
        done = high_value - offsets[nearest] <= tau
        if inside and high_value < along * (1.0 - tau):
            done = True  # the ray leaves the set before the origin: the origin is outside
        stalled = n_v >= _MAX_POINTS
        for i in range(n_v):  # a support point already a vertex: no growth is left
            same = True
            for j in range(d):
                if V[i, j] != point[j]:
                    same = False
                    break
            if same:
                stalled = True
                break
        if done or stalled or unsound or step == max_steps - 1:
            return _finish(
                V,
                VS,
                n_v,
                verts,
                normals,
                offsets,
                alive,
                count,
                nearest,
                high_value,
                along,
                inside,
                gauge,
                mode,
                done,
                certify,
                tau,
                size,
                built,
                normal_out,
            )
        if n_v == cap_v:
            cap_v *= 2
            V = _grow_rows(V, cap_v)
            VS = _grow_rows(VS, cap_v)
        for j in range(d):
            V[n_v, j] = point[j]
        for j in range(5):
            VS[n_v, j] = source[j]
        s = n_v
        n_v += 1
        # A step is tried with the visibility rule of the set, then, if its new facets are not
        # sound, once more with strict visibility (coplanar facets kept).
        for attempt in range(2):
            threshold = visible_above if attempt == 0 else tau
            seen_step = 2 * step + attempt
            # The facets s sees, by a search from the nearest one over neighbours; the ridges
            # between a seen and an unseen facet are the horizon.
            n_visible, n_horizon, top = 0, 0, 0
            seen[nearest] = seen_step
            side[nearest] = high_value - offsets[nearest]
            stack[top] = nearest
            top += 1
            while top > 0:
                top -= 1
                f = stack[top]
                visible[n_visible] = f
                n_visible += 1
                for k in range(d):
                    g = nbr[f, k]
                    if seen[g] != seen_step:
                        seen[g] = seen_step
                        value = -offsets[g]
                        for j in range(d):
                            value += normals[g, j] * point[j]
                        side[g] = value
                        if value > threshold:
                            stack[top] = g
                            top += 1
                    if side[g] <= threshold:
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
            # The new facets, written after the live ones and committed only once they are sound
            # (no flat facet, every new ridge shared by exactly two of them); otherwise the polytope
            # stands as it was, without s.
            first = count
            sound = True
            for h in range(n_horizon):
                f, k, g = h_facet[h], h_pos[h], h_other[h]
                nf = first + h
                m = 0
                for q in range(d):
                    if q != k:
                        verts[nf, m] = verts[f, q]
                        m += 1
                verts[nf, d - 1] = s  # the newest id is the largest: the order stays ascending
                nbr[nf, d - 1] = g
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
                            exact = abs(value) <= EPA_EXACT * scale
                    offsets[nf] = offset
                if not exact:
                    offsets[nf] = _plane(V, verts[nf], c, normals[nf], work, beta, scale)
                    if np.isnan(offsets[nf]):
                        sound = False
                        break
                # Once the origin is inside, Q only grows, so no new facet is nearer than the nearest
                # old one: one that is was built from rounding (a sliver), not from the set.
                if low > 0.0 and offsets[nf] < low - _COPLANAR:
                    sound = False
                    break
            # Link the new facets to each other: across the ridge opposite vertex q of a new facet
            # (a ridge through s) lies the new facet with the same other d - 2 vertices.
            keys = np.empty(n_horizon * (d - 1), dtype=np.int64)
            order = np.empty(0, dtype=np.int64)
            if sound:
                for i in range(n_horizon):
                    for q in range(d - 1):
                        keys[i * (d - 1) + q] = _ridge_key(verts, first + i, q, d - 1, d)
                order = _argsort(keys)
                i = 0
                while i < order.shape[0]:
                    if i + 1 >= order.shape[0] or keys[order[i + 1]] != keys[order[i]]:
                        sound = False
                        break
                    if i + 2 < order.shape[0] and keys[order[i + 2]] == keys[order[i]]:
                        sound = False
                        break
                    i += 2
            if sound:
                break
        if not sound:  # stop with the polytope as it stood (the next pass returns it)
            n_v -= 1
            unsound = True
            continue
        for v in range(n_visible):
            alive[visible[v]] = False
        for h in range(n_horizon):
            f, g = h_facet[h], h_other[h]
            for q in range(d):
                if nbr[g, q] == f:
                    nbr[g, q] = first + h
            alive[first + h] = True
        i = 0
        while i < order.shape[0]:
            a_i, b_i = order[i], order[i + 1]
            nbr[first + a_i // (d - 1), a_i % (d - 1)] = first + b_i // (d - 1)
            nbr[first + b_i // (d - 1), b_i % (d - 1)] = first + a_i // (d - 1)
            i += 2
        count += n_horizon
        built += n_horizon
    return 0.0, 0.0, built, DEGENERATE, nothing, no_source, 0, no_facet


@njit(cache=True)
def _finish(
    V,
    VS,
    n_v,
    verts,
    normals,
    offsets,
    alive,
    count,
    nearest,
    high_value,
    along,
    inside,
    gauge,
    mode,
    done,
    certify,
    tau,
    size,
    built,
    normal_out,
):
    """The return value of :func:`expand` for the polytope as it stands (certified first)."""
    d = V.shape[1]
    for j in range(d):
        normal_out[j] = normals[nearest, j]
    if certify and mode < CONES:
        for f in range(count):
            if alive[f]:
                for i in range(n_v):
                    value = -offsets[f]
                    for j in range(d):
                        value += normals[f, j] * V[i, j]
                    if value > tau:
                        return 0.0, 0.0, built, DEGENERATE, V[:n_v], VS[:n_v], n_v, verts[nearest]
    facet = verts[nearest].copy()
    status = OK if done else LIMIT
    if mode < CONES and not done:
        status = DEGENERATE  # a polytope has finitely many vertices: mis-built
    if inside:
        low, high = offsets[nearest] / along, high_value / along
        return low, high, built, status, V[:n_v], VS[:n_v], n_v, facet
    if gauge:  # c never got inside: the set is flat, or c on its boundary
        return 0.0, 0.0, built, DEGENERATE, V[:n_v], VS[:n_v], n_v, facet
    low = offsets[nearest]
    if done and mode < CONES and low <= tau:
        status = NOT_INSIDE
    return low * size, high_value * size, built, status, V[:n_v], VS[:n_v], n_v, facet


@njit(cache=True)
def _pick(normals, offsets, alive, count, gauge, ray):
    """The facet to grow from: the one of smallest offset (nearest the origin of the shifted set,
    negative while that origin is outside); in gauge mode, once every offset is positive, the
    facet the ray meets first (smallest :math:`o / n^T r` over :math:`n^T r > 0`). Returns the
    facet, the smallest offset and its ray parameter (inf when not in gauge mode)."""
    nearest, low = -1, np.inf
    for f in range(count):
        if alive[f] and offsets[f] < low:
            nearest, low = f, offsets[f]
    if not gauge or low <= 0.0:
        return nearest, low, np.inf
    best, hit = np.inf, nearest
    for f in range(count):
        if alive[f]:
            along = 0.0
            for j in range(ray.shape[0]):
                along += normals[f, j] * ray[j]
            if along > 0.0 and offsets[f] < best * along:
                best, hit = offsets[f] / along, f
    return hit, low, best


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
    tol: float = EPA_TOL,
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
    kernel = _batch_parallel if parallel else _batch_serial
    run(kernel, W, starts, groups > 0, tol, certify, eps, normals, facets, status, work=B)
    return eps, normals, facets, status
