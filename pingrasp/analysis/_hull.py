"""The convex hulls of grasp wrench spaces (qhull), shared by the metrics and the batch (internal): the epsilon of a hull, Minkowski sums of cone edges, the size limits."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from ..errors import HullError, InvalidInputError

__all__ = [
    "MAX_L1_WRENCHES",
    "MAX_LINF_SUMS",
    "check_hull_size",
    "hull_epsilon",
    "minkowski_vertices",
]


def hull_epsilon(points: np.ndarray) -> tuple[float, np.ndarray, int]:
    """Inradius about the origin of the hull of ``points`` (N, d) that contains it in its interior.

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
            if slack.max() <= 1e-12 * max(1.0, float(np.abs(points).max())):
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


#: Most primitive wrenches of an L1 grasp wrench space: qhull's 6-D hull of 1,024 points (128
#: contacts of 8 edges) takes about 3 s here; 8,000 points took 6 minutes.
MAX_L1_WRENCHES = 1024


#: Most vertex sums of an Linf grasp wrench space, :math:`\\prod_i (k_i + 1)`: 4 contacts of 8
#: edges (6,561) take about 16 s.
MAX_LINF_SUMS = 9**4


def check_hull_size(edge_counts: Sequence[int], norm: str) -> None:
    """Refuse, before any work, a grasp wrench space too large for qhull in reasonable time.

    Raises:
        InvalidInputError: the L1 hull has more than :data:`MAX_L1_WRENCHES` points, or the Linf
            Minkowski sum more than :data:`MAX_LINF_SUMS` candidate vertices.
    """
    if norm == "L1" and sum(edge_counts) > MAX_L1_WRENCHES:
        raise InvalidInputError(
            f"the L1 grasp wrench space would have {sum(edge_counts)} primitive wrenches, more than "
            f"{MAX_L1_WRENCHES} (about 3 s of qhull); use fewer contacts or cone_edges"
        )
    sums = math.prod(k + 1 for k in edge_counts)
    if norm == "Linf" and sums > MAX_LINF_SUMS:
        raise InvalidInputError(
            f"the Linf grasp wrench space is a Minkowski sum of {len(edge_counts)} contacts' cones with "
            f"{sums} candidate vertices, more than {MAX_LINF_SUMS} (4 contacts of 8 edges, about 16 s); "
            "use norm='L1', fewer contacts or fewer cone_edges"
        )
