"""Grasp quality: Ferrari-Canny epsilon, the grasp wrench space volume, singular values of G
(MLS §5.5). The optimal contact forces are in :mod:`pingrasp.analysis.forces`.

**Torque scaling.** Forces [N] and torques [N m] are not commensurable, so every metric that mixes
them multiplies the torque rows of the wrenches by a torque scale [1/m] before measuring, resolved
by the one rule of :mod:`pingrasp.core.scaling`: ``torque_scale`` is a number, or ``"object"`` (the
default: 1 / the object's bounding-sphere radius when ``object_radius`` is given, else
1 / max |p| over the grasp). The value used is in each result. The closure margin of
:mod:`pingrasp.analysis.closure` needs no scaling: it is invariant under any linear map of wrench space.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._qp import DEFAULT_SETTINGS, SolverSettings
from .._validation import (
    check_bool,
    check_edge_count,
    check_settings,
    check_tolerance,
)
from ..core.contact import Contact, ContactModel, check_contacts
from ..core.grasp import grasp_map, planar_grasp_map, scale_torques
from ..core.scaling import TORQUE_SCALE_RULE, torque_scale_of
from ..errors import InvalidInputError, SolverError
from ._gauge import DEFAULT_CONE_EDGES, check_cone, wrench_set
from ._hull import (
    MAX_L1_WRENCHES,
    MAX_LINF_SUMS,
    check_hull_size,
    hull_epsilon,
    minkowski_epsilon,
    minkowski_vertices,
)
from ._ladder import closure_outcome
from .closure import MARGIN_TOL, RANK_TOL
from .cones import (
    EXACT_TOL,
    check_rel_gap,
    cone_support,
    cone_table,
    exact_closure,
    exact_epsilon,
)
from .conventions import CONVENTIONS, GRASPIT_QHULL, ObjectExtent, peer_epsilon, peer_wrenches

__all__ = [
    "MAX_L1_WRENCHES",
    "MAX_LINF_SUMS",
    "NORMS",
    "EpsilonResult",
    "ferrari_canny",
    "gws_volume",
    "hull_epsilon",
    "isotropy",
    "min_singular_value",
]


#: Norms of :func:`ferrari_canny`.
NORMS = ("L1", "Linf")


@dataclass(frozen=True, eq=False)
class EpsilonResult:
    """The Ferrari-Canny quality of a grasp.

    Attributes:
        epsilon: radius of the largest origin-centred ball in the grasp wrench space (torque rows
            scaled), 0 when the grasp is not force closure [N].
        weakest_wrench: the unit outward normal of the nearest facet (scaled wrench coordinates): the
            direction in which the grasp can push back least; when not force closure, a wrench the
            grasp cannot resist at all.
        norm: ``"L1"`` (total normal force 1 N) or ``"Linf"`` (each normal force at most 1 N).
        torque_scale: the scale applied to the torque rows [1/m].
        num_facets: facets built to find the nearest (the expanding polytope's, or all of qhull's
            hull where it declined; 0 when not force closure).
        convention: whose definition of epsilon (:data:`pingrasp.analysis.conventions.CONVENTIONS`).
        reported: the number that tool itself reports (its sentinel or transform, see
            :mod:`pingrasp.analysis.conventions`); epsilon for pingrasp's own.
        cone: ``"exact"`` (the Coulomb cones themselves, :mod:`pingrasp.analysis.cones`),
            ``"pyramid"`` (inscribed pyramids) or ``"planar"`` (the exact planar cones).
        upper_bound: with ``cone="exact"``, the certified upper end of the bracket whose lower end
            is ``epsilon`` (they meet to :data:`pingrasp.analysis.cones.EXACT_TOL` of the set's
            size); None for pyramids, whose epsilon is exact for the pyramid [N].
    """

    epsilon: float
    weakest_wrench: np.ndarray
    norm: str
    torque_scale: float
    num_facets: int
    convention: str = "pingrasp"
    reported: float | None = None
    cone: str = "pyramid"
    upper_bound: float | None = None


def ferrari_canny(
    contacts: Sequence[Contact],
    *,
    cone: str = "exact",
    cone_edges: int | None = None,
    norm: str = "L1",
    torque_scale: float | str = TORQUE_SCALE_RULE,
    object_radius: float | None = None,
    planar: bool = False,
    tol: float = MARGIN_TOL,
    settings: SolverSettings = DEFAULT_SETTINGS,
    convention: str = "pingrasp",
    extent: ObjectExtent | None = None,
    soft_finger_radius: float | None = None,
    rel_gap: float = EXACT_TOL,
) -> EpsilonResult:
    """The Ferrari-Canny metric :math:`\\epsilon`: the largest ball about the origin in the GWS.

    The grasp wrench space is, with the primitive wrenches :math:`w_{ij} = G_i e_{ij}` (torque rows
    multiplied by ``torque_scale``),

    .. math::

        \\mathrm{GWS}_{L_1} = \\mathrm{conv} \\bigcup_i \\{w_{ij}\\}_j, \\qquad
        \\mathrm{GWS}_{L_\\infty} = \\bigoplus_i \\mathrm{conv}(\\{0\\} \\cup \\{w_{ij}\\}_j),

    (total normal force at most 1 N, or each normal force at most 1 N) and
    :math:`\\epsilon = \\min_{\\text{facets}} \\operatorname{dist}(0, \\text{facet})`. Force closure is
    decided first (:func:`~pingrasp.force_closure`): a grasp that is not (including every degenerate
    grasp: one contact, a rank-deficient G, coplanar wrenches) has :math:`\\epsilon = 0` and no hull
    is built; otherwise the hull is full dimensional, and the compiled expanding polytope
    (:mod:`pingrasp.analysis._epa`) builds its facets near the origin, certified, with qhull where
    it declines. Linf never enumerates the Minkowski sum: the polytope reads its support function.

    Args:
        contacts: the contacts.
        cone: ``"exact"`` (the default): the GWS of the Coulomb (and soft-finger) cones
            themselves, with closure decided for them too, and no tangent axes at all
            (:mod:`pingrasp.analysis.cones`): rotating a contact frame about its normal cannot
            change it. ``"pyramid"``: the GWS of the inscribed pyramids above (a lower bound of
            the exact epsilon). Planar grasps use the exact planar cones either way.
        cone_edges: edges of each friction pyramid, with ``cone="pyramid"`` or a peer's
            ``convention`` only (default 8).
        norm: ``"L1"`` or ``"Linf"``.
        torque_scale: multiplies the torque rows [1/m], or ``"object"``
            (:mod:`pingrasp.core.scaling`); the value used is ``EpsilonResult.torque_scale``.
        object_radius: the object's bounding-sphere radius about its origin [m], for ``"object"``.
        planar: use the planar wrench space :math:`(f_x, f_y, \\tau_z)` and the exact planar cones.
        tol: closure margin tolerance, as in :func:`~pingrasp.force_closure`.
        settings: proxsuite tolerances and limits for the closure test.
        convention: ``"pingrasp"`` (this function's definition), or ``"dexnet"``, ``"graspit"``,
            ``"dexgraspbench"``: that tool's epsilon, exactly as its source builds and measures
            it (:mod:`pingrasp.analysis.conventions`; L1, spatial, one mu for all contacts; torque_scale
            is then the tool's own number, or derived from ``extent`` by its rule).
        extent: the object's centre of mass, bounding box and max radius, for the peers' rules.
        soft_finger_radius: Dex-Net's soft-finger model with this finger radius [m].
        rel_gap: with ``cone="exact"``, how close the certified bracket ``[epsilon,
            upper_bound]`` must close, relative to the wrench set's size [-] (from 1e-12 to
            1e-2; default :data:`~pingrasp.analysis.cones.EXACT_TOL`). A looser gap is faster
            (``benchmarks/bench_cones.py``: 1e-4 costs about a third of 1e-10) and ``epsilon``
            stays a certified lower bound.

    Returns:
        An :class:`EpsilonResult`.
    """
    if convention != "pingrasp":
        peer_edges = DEFAULT_CONE_EDGES if cone_edges is None else cone_edges
        return _peer_ferrari_canny(
            contacts, convention, peer_edges, norm, torque_scale, planar, extent, soft_finger_radius
        )
    contacts = check_contacts(contacts)
    points = np.array([c.oMc.translation for c in contacts])
    torque_scale = torque_scale_of(torque_scale, points, object_radius=object_radius)
    planar = check_bool(planar, "planar")
    cone, cone_edges = check_cone(cone, cone_edges, planar)
    tol = check_tolerance(tol)
    settings = check_settings(settings)
    if norm not in NORMS:
        raise InvalidInputError(f"norm must be one of {', '.join(NORMS)}, got {norm!r}")
    rel_gap = check_rel_gap(rel_gap)
    if cone == "exact" and not planar:
        return _exact_ferrari_canny(contacts, norm, torque_scale, tol, settings, rel_gap)
    W, edges = wrench_set(contacts, cone_edges, planar, False)
    check_hull_size([E.shape[1] for E in edges], norm)
    outcome = closure_outcome(W, points, planar, settings, tol)
    W = scale_torques(W, torque_scale, planar)
    if outcome.status != "force_closure" and outcome.separator is not None:
        separator = scale_torques(outcome.separator, 1.0 / torque_scale, planar)
        label = "planar" if planar else "pyramid"
        return EpsilonResult(
            0.0, separator / np.linalg.norm(separator), norm, torque_scale, 0, cone=label
        )
    if norm == "L1":
        epsilon, normal, facets = hull_epsilon(W.T)
    else:
        sizes = np.cumsum([0] + [E.shape[1] for E in edges])
        epsilon, normal, facets = minkowski_epsilon(
            [W[:, a:b] for a, b in itertools.pairwise(sizes)]
        )
    return EpsilonResult(
        epsilon, normal, norm, torque_scale, facets, cone="planar" if planar else "pyramid"
    )


def _exact_ferrari_canny(
    contacts: list[Contact],
    norm: str,
    torque_scale: float,
    tol: float,
    settings: SolverSettings,
    rel_gap: float = EXACT_TOL,
) -> EpsilonResult:
    """:func:`ferrari_canny` with ``cone="exact"``: closure for the exact cones, then epsilon.

    The inscribed 8-edge pyramids decide first where they can, since their wrench set lies inside
    the exact one (with the same centre, the mean of a regular pyramid's edges): pyramids in force
    closure (margin above ``tol``) make the exact cones so too, and a pyramid separator u on which
    every exact section's support is negative, :math:`h_i(-u) < 0` in closed form, makes the exact
    grasp not force closure. Only the grasps between the two take the exact closure test
    (:func:`~pingrasp.analysis.cones.exact_closure`, about 2 ms).
    """
    W, _ = wrench_set(contacts, 8, False, False)
    points = np.array([c.oMc.translation for c in contacts])
    pyramid = closure_outcome(W, points, False, settings, tol)
    if pyramid.status == "force_closure":
        return _exact_epsilon_result(contacts, norm, torque_scale, rel_gap)
    unresisted = pyramid.separator
    if unresisted is not None and cone_support(cone_table(contacts), -unresisted).max() < 0.0:
        return _unresisted_result(unresisted, norm, torque_scale)
    outcome, _, _ = exact_closure(contacts, tol)
    if outcome.status != "force_closure":
        # a flat set has no exact separator: the pyramids' rank test gives the unresisted wrench
        separator = unresisted if outcome.separator is None else outcome.separator
        if separator is None:  # pragma: no cover - a flat set always has its normal
            raise SolverError("exact-cone closure", "EXACT_CONES_FLAT", 0, 0.0, 0.0)
        return _unresisted_result(separator, norm, torque_scale)
    return _exact_epsilon_result(contacts, norm, torque_scale, rel_gap)


def _unresisted_result(separator: np.ndarray, norm: str, torque_scale: float) -> EpsilonResult:
    """Epsilon 0 of a grasp that is not force closure for the exact cones, with its unresisted
    wrench (object coordinates) as the weakest direction in scaled wrench coordinates."""
    weakest = scale_torques(separator, 1.0 / torque_scale, False)
    weakest = weakest / np.linalg.norm(weakest)
    return EpsilonResult(0.0, weakest, norm, torque_scale, 0, cone="exact", upper_bound=0.0)


def _exact_epsilon_result(
    contacts: list[Contact], norm: str, torque_scale: float, rel_gap: float
) -> EpsilonResult:
    """Epsilon of the exact cones of a grasp known to be force closure, as an EpsilonResult."""
    bounds = exact_epsilon(contacts, norm, torque_scale, rel_gap)
    return EpsilonResult(
        bounds.low,
        bounds.normal,
        norm,
        torque_scale,
        bounds.facets,
        cone="exact",
        upper_bound=bounds.high,
    )


def _peer_ferrari_canny(
    contacts: Sequence[Contact],
    convention: str,
    cone_edges: int,
    norm: str,
    torque_scale: float | str | None,
    planar: bool,
    extent: ObjectExtent | None,
    soft_finger_radius: float | None,
) -> EpsilonResult:
    if convention not in CONVENTIONS:
        raise InvalidInputError(
            f"convention must be one of {', '.join(CONVENTIONS)}, got {convention!r}"
        )
    contacts = check_contacts(contacts)
    if norm != "L1" or planar:
        raise InvalidInputError(f"the {convention} convention is the spatial L1 epsilon only")
    if len({c.mu for c in contacts}) != 1 or any(
        c.contact_model is not ContactModel.POINT_FRICTION for c in contacts
    ):
        raise InvalidInputError(
            f"the {convention} convention takes point contacts with friction, one mu for all "
            "(Dex-Net's soft fingers: soft_finger_radius=)"
        )
    scale = None if isinstance(torque_scale, str) else torque_scale
    peer = peer_epsilon(
        np.array([c.point for c in contacts]),
        np.array([c.normal for c in contacts]),
        convention,
        mu=contacts[0].mu,
        cone_edges=cone_edges,
        soft_finger_radius=soft_finger_radius,
        extent=extent,
        torque_scale=scale,
    )
    return EpsilonResult(
        peer.epsilon,
        peer.weakest_wrench,
        "L1",
        peer.torque_scale,
        peer.num_facets,
        convention,
        peer.reported,
    )


def gws_volume(
    contacts: Sequence[Contact],
    *,
    cone_edges: int = 8,
    norm: str = "L1",
    torque_scale: float | str = TORQUE_SCALE_RULE,
    object_radius: float | None = None,
    planar: bool = False,
    convention: str = "pingrasp",
    extent: ObjectExtent | None = None,
) -> float:
    """The volume of the grasp wrench space, GraspIt!'s second quality measure (Miller and Allen,
    1999): the d-dimensional volume of the hull of :func:`ferrari_canny`'s GWS for the inscribed
    pyramids of ``cone_edges`` edges (``cone="pyramid"``; the exact cones' curved set has no such
    hull) (torque rows scaled, :mod:`pingrasp.core.scaling`) [N^3 (N m s)^3 with s the torque
    scale, i.e. N^d in scaled units].

    Unlike epsilon it is positive for any grasp whose wrenches span the space, force closure or
    not (a large volume says the grasp resists many wrenches well, not that it resists all); it is
    0 when the hull is flat. Scaling the torques by s multiplies it by :math:`s^3` (spatial) or s
    (planar). With ``convention="graspit"`` (or another peer of :mod:`pingrasp.analysis.conventions`) it is
    the volume of that tool's wrench hull (GraspIt!: qhull's ``totvol`` with ``Qx QJ C-0.0001``).
    """
    from scipy.spatial import ConvexHull, QhullError

    if convention != "pingrasp":
        contacts = check_contacts(contacts)
        if norm != "L1" or planar or len({c.mu for c in contacts}) != 1:
            raise InvalidInputError(f"the {convention} volume is the spatial L1 one, one mu")
        scale = None if isinstance(torque_scale, str) else torque_scale
        W, _ = peer_wrenches(
            np.array([c.point for c in contacts]),
            np.array([c.normal for c in contacts]),
            convention,
            mu=contacts[0].mu,
            cone_edges=cone_edges,
            extent=extent,
            torque_scale=scale,
        )
        options = GRASPIT_QHULL if convention == "graspit" else None
        try:
            return float(ConvexHull(W.T, qhull_options=options).volume)
        except QhullError:  # a flat set: GraspIt!'s "0 volume, quick exit"
            return 0.0
    contacts = check_contacts(contacts)
    cone_edges = check_edge_count(cone_edges)
    planar = check_bool(planar, "planar")
    if norm not in NORMS:
        raise InvalidInputError(f"norm must be one of {', '.join(NORMS)}, got {norm!r}")
    points = np.array([c.oMc.translation for c in contacts])
    scale = torque_scale_of(torque_scale, points, object_radius=object_radius)
    W, edges = wrench_set(contacts, cone_edges, planar, False)
    check_hull_size([E.shape[1] for E in edges], norm, volume=True)
    # Scaling the torque rows by s multiplies the volume by s^r (r torque rows): the hull is built
    # at the grasp's own scale 1 / max |p| (well conditioned), and the factor applied after, so a
    # scale of 1e-300 does not flatten the hull to rounding (it returned 0.0).
    spread = float(np.abs(points).max())
    built = 1.0 / spread if spread > 0.0 else 1.0
    rows = 1 if planar else 3
    factor = (scale / built) ** rows
    W = scale_torques(W, built, planar)
    if norm == "L1":
        hull_points = W.T
    else:
        sizes = np.cumsum([0] + [E.shape[1] for E in edges])
        hull_points = minkowski_vertices([W[:, a:b] for a, b in itertools.pairwise(sizes)])
    centred = hull_points - hull_points.mean(axis=0)
    sigma = np.linalg.svd(centred, compute_uv=False)
    if len(sigma) < W.shape[0] or sigma[-1] <= RANK_TOL * sigma[0]:
        return 0.0  # a flat hull
    try:
        volume = float(ConvexHull(hull_points).volume)
    except QhullError:
        volume = float(ConvexHull(hull_points, qhull_options="QJ").volume)
    with np.errstate(over="ignore", under="ignore"):
        scaled = volume * factor
    if not 0.0 < scaled < np.inf:
        raise InvalidInputError(
            f"the GWS volume at torque_scale {scale:g} is {volume:.3g} x {scale / built:.3g}^"
            f"{rows}, beyond the range of a float: give a torque scale near 1 / the grasp's size "
            f"({built:.3g} 1/m)"
        )
    return scaled


def _singular_values(
    contacts: Sequence[Contact],
    torque_scale: float | str,
    object_radius: float | None,
    planar: bool,
) -> np.ndarray:
    contacts = check_contacts(contacts)
    points = np.array([c.oMc.translation for c in contacts])
    scale = torque_scale_of(torque_scale, points, object_radius=object_radius)
    G = planar_grasp_map(contacts) if planar else grasp_map(contacts)
    G = scale_torques(G, scale, planar)
    sigma = np.linalg.svd(G, compute_uv=False)
    return np.pad(sigma, (0, G.shape[0] - sigma.size))  # fewer columns than rows: zeros


def min_singular_value(
    contacts: Sequence[Contact],
    *,
    torque_scale: float | str = TORQUE_SCALE_RULE,
    object_radius: float | None = None,
    planar: bool = False,
) -> float:
    """:math:`\\sigma_{\\min}(G)` with scaled torque rows (:mod:`pingrasp.core.scaling`): 0 when G is
    rank deficient (MLS §5.5) [N per unit force]."""
    return float(_singular_values(contacts, torque_scale, object_radius, planar)[-1])


def isotropy(
    contacts: Sequence[Contact],
    *,
    torque_scale: float | str = TORQUE_SCALE_RULE,
    object_radius: float | None = None,
    planar: bool = False,
) -> float:
    """:math:`\\sigma_{\\min}(G) / \\sigma_{\\max}(G)` in [0, 1], with scaled torque rows
    (:mod:`pingrasp.core.scaling`)."""
    sigma = _singular_values(contacts, torque_scale, object_radius, planar)
    return float(sigma[-1] / sigma[0]) if sigma[0] > 0 else 0.0
