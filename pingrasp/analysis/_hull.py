"""The convex hulls of grasp wrench spaces, shared by the metrics and the batch (internal): the
epsilon of a hull (the compiled expanding polytope of :mod:`pingrasp.analysis._epa`, qhull where it
declines), Minkowski sums of cone edges, the size limits."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..errors import HullError, InvalidInputError
from ..tolerances import ROUNDING

__all__ = [
    "MAX_L1_WRENCHES",
    "MAX_LINF_SUMS",
    "batch_hull_epsilon",
    "check_hull_size",
    "hull_epsilon",
    "minkowski_epsilon",
    "minkowski_vertices",
]

#: Below this many hulls, :func:`batch_hull_epsilon` runs serially (a parallel launch costs about
#: 0.8 ms, the hull of 3-4 contacts 40-80 us).
PARALLEL_FROM = 32


def hull_epsilon(points: np.ndarray) -> tuple[float, np.ndarray, int]:
    """Inradius about the origin of the hull of ``points`` (N, d) that contains it in its interior.

    The compiled expanding polytope (:mod:`pingrasp.analysis._epa`) builds only the facets near
    the origin and certifies its answer; where it declines (a flat new facet, a failed check, more
    than 2,048 points) qhull decides (:func:`_qhull_epsilon`).

    Returns:
        ``(epsilon, unit normal of the nearest facet, number of facets built)``.

    Raises:
        HullError: qhull failed even on joggled input.
    """
    from ._epa import OK, batch_epa_epsilon

    eps, normals, facets, status = batch_epa_epsilon(points[None])
    if status[0] == OK:
        return float(eps[0]), normals[0], int(facets[0])
    return _qhull_epsilon(points)


def batch_hull_epsilon(points: np.ndarray, groups: int = 0) -> np.ndarray:
    """:func:`hull_epsilon` of each point set (B, N, d), or with ``groups`` n > 0
    :func:`minkowski_epsilon` of each set split into n equal consecutive groups: epsilons (B,)."""
    from ._epa import OK, batch_epa_epsilon

    eps, _, _, status = batch_epa_epsilon(
        points, groups=groups, parallel=points.shape[0] >= PARALLEL_FROM
    )
    for b in np.flatnonzero(status != OK):
        if groups:  # (the polytope declined it already: straight to qhull)
            eps[b] = _qhull_minkowski_epsilon(np.split(points[b].T, groups, axis=1))[0]
        else:
            eps[b] = _qhull_epsilon(points[b])[0]
    return eps


def minkowski_epsilon(sets: Sequence[np.ndarray]) -> tuple[float, np.ndarray, int]:
    """Inradius about the origin of the Minkowski sum of the hulls of ``{0} ∪ columns of each
    set`` (d, k_i): the Linf grasp wrench space.

    The expanding polytope needs only the sum's support function,
    :math:`h(u) = \\sum_i \\max(0, \\max_j u^T w_{ij})`, so the sum's vertices (up to
    :math:`\\prod_i (k_i + 1)`) are never enumerated. Where it declines, qhull builds the sum's hull
    (:func:`minkowski_vertices`), refused above :data:`MAX_LINF_SUMS` candidate vertices.

    Returns:
        ``(epsilon, unit normal of the nearest facet, number of facets built)``.

    Raises:
        HullError: the expanding polytope declined and the sum is too large for qhull, or qhull
            failed.
    """
    from ._epa import OK, batch_epa_epsilon

    points = np.hstack(sets).T
    sizes = [s.shape[1] for s in sets]
    if len(set(sizes)) == 1:
        eps, normals, facets, status = batch_epa_epsilon(points[None], groups=len(sets))
        if status[0] == OK:
            return float(eps[0]), normals[0], int(facets[0])
    return _qhull_minkowski_epsilon(sets)


def _qhull_minkowski_epsilon(sets: Sequence[np.ndarray]) -> tuple[float, np.ndarray, int]:
    """:func:`minkowski_epsilon` by qhull on the sum's enumerated vertices, refused above
    :data:`MAX_LINF_SUMS` of them."""
    sums = math.prod(k + 1 for k in (s.shape[1] for s in sets))
    if sums > MAX_LINF_SUMS:
        raise HullError(
            f"the expanding polytope could not measure this Linf grasp wrench space (contacts of "
            f"unequal edge counts, or a degenerate sum), and its {sums} candidate vertices are more "
            f"than qhull's limit of {MAX_LINF_SUMS}; use norm='L1' or fewer contacts"
        )
    return _qhull_epsilon(minkowski_vertices(sets))


def _qhull_epsilon(points: np.ndarray) -> tuple[float, np.ndarray, int]:
    """:func:`hull_epsilon` by qhull.

    Uses qhull (scipy's ``ConvexHull``): each facet is :math:`a^T x + b \\le 0` with unit a, so its
    distance from the origin is :math:`-b`; the radius is the smallest. In 5-D and up qhull first
    runs without pre-merging (``Q0``, about 3x faster), and that answer is kept only when every
    facet supports all the points to rounding. Repeated points are merged
    first. Wrench sets of many coplanar contacts (a pad along a face, several phalanges on one
    cylinder) can be too degenerate for qhull's exact merging ("wide merge" errors): then the hull is
    built from joggled input (``QJ``) and each of its facet normals a is measured against the
    *original* points, :math:`h(a) = \\max_j a^T w_j`: every h(a) bounds epsilon from above and the
    smallest is exact to the joggle's size (about 1e-11 relative).

    Returns:
        ``(epsilon, unit normal of the nearest facet, number of facets)``.

    Raises:
        HullError: qhull failed even on joggled input.
    """
    from scipy.spatial import ConvexHull, QhullError

    points = np.unique(points, axis=0)
    if points.shape[1] >= 5:
        # Without qhull's exact pre-merging (Q0) a 6-D hull of 32 wrenches takes about a third of
        # the time. Its answer is kept only if every facet supports the points (none lies beyond
        # it by more than rounding): then every facet plane is at least epsilon from the origin,
        # the one through the nearest boundary point exactly epsilon. Otherwise qhull runs again
        # with its default (merging) options.
        try:
            hull = ConvexHull(points, qhull_options="Q0")
            equations = hull.equations
            slack = points @ equations[:, :-1].T + equations[:, -1]
            if slack.max() <= ROUNDING * max(1.0, float(np.abs(points).max())):
                offsets = -equations[:, -1]
                nearest = int(np.argmin(offsets))
                return float(offsets[nearest]), equations[nearest, :-1].copy(), len(offsets)
        except QhullError:
            pass
    try:
        hull = ConvexHull(points)
        offsets = -hull.equations[:, -1]
    except QhullError:
        try:
            hull = ConvexHull(points, qhull_options="QJ")
        # pragma: no cover - the callers establish a full-dimensional hull
        except QhullError as exc:
            raise HullError(str(exc).strip().splitlines()[0]) from exc
        offsets = (points @ hull.equations[:, :-1].T).max(axis=0)
    nearest = int(np.argmin(offsets))
    return float(offsets[nearest]), hull.equations[nearest, :-1].copy(), len(offsets)


def minkowski_vertices(sets: Sequence[np.ndarray]) -> np.ndarray:
    """Points (N, d) whose hull is the Minkowski sum of the hulls of ``{0} ∪ columns of each set``.

    Sums are pruned to hull vertices after each step where the partial sum is full dimensional.
    """
    from scipy.spatial import ConvexHull, QhullError

    points = np.zeros((1, sets[0].shape[0]))
    for wrenches in sets:
        candidates = np.vstack([np.zeros((1, wrenches.shape[0])), wrenches.T])
        points = (points[:, None, :] + candidates[None, :, :]).reshape(-1, wrenches.shape[0])
        if (
            points.shape[0] > 4 * points.shape[1]
            and np.linalg.matrix_rank(points - points.mean(axis=0)) == points.shape[1]
        ):
            try:
                points = points[ConvexHull(points).vertices]
            except QhullError:  # pragma: no cover - nearly flat partial sum: keep every point
                pass
    return points


#: Most primitive wrenches of a grasp wrench space: qhull's 6-D hull of 1,024 points (128 contacts
#: of 8 edges, the fallback of the expanding polytope) takes about 3 s here; 8,000 points took 6
#: minutes.
MAX_L1_WRENCHES = 1024


#: Most vertex sums of an Linf grasp wrench space that qhull builds, :math:`\\prod_i (k_i + 1)`
#: (the volume, and the fallback of the expanding polytope): 4 contacts of 8 edges (6,561) take
#: about 12-16 s. The expanding polytope's epsilon never enumerates them (24 contacts: 0.1 s).
MAX_LINF_SUMS = 9**4


def check_hull_size(edge_counts: Sequence[int], norm: str, *, volume: bool = False) -> None:
    """Refuse, before any work, a grasp wrench space too large to measure in reasonable time.

    Args:
        edge_counts: the primitive wrenches of each contact.
        norm: ``"L1"`` or ``"Linf"``.
        volume: the whole hull is needed (the GWS volume), not only its facets near the origin.

    Raises:
        InvalidInputError: more than :data:`MAX_L1_WRENCHES` primitive wrenches, or for the Linf
            volume a Minkowski sum of more than :data:`MAX_LINF_SUMS` candidate vertices.
    """
    if sum(edge_counts) > MAX_L1_WRENCHES:
        raise InvalidInputError(
            f"the {norm} grasp wrench space would have {sum(edge_counts)} primitive wrenches, more "
            f"than {MAX_L1_WRENCHES} (about 3 s of qhull); use fewer contacts or cone_edges"
        )
    sums = math.prod(k + 1 for k in edge_counts)
    if norm == "Linf" and volume and sums > MAX_LINF_SUMS:
        raise InvalidInputError(
            f"the Linf grasp wrench space is a Minkowski sum of {len(edge_counts)} contacts' cones with "
            f"{sums} candidate vertices, more than {MAX_LINF_SUMS} (4 contacts of 8 edges, about 16 s "
            "of qhull for its volume); use norm='L1', fewer contacts or fewer cone_edges"
        )
