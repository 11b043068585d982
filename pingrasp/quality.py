"""Grasp quality: Ferrari-Canny epsilon, singular values of G, optimal contact forces (MLS §5.5).

**Torque scaling.** Forces [N] and torques [N m] are not commensurable, so every metric that mixes
them takes an explicit ``torque_scale`` [1/m]: the torque rows of the wrenches are multiplied by it
before measuring. ``torque_scale = 1 / L`` with L a characteristic length of the object (e.g. the
largest distance of a contact from the object origin, :func:`characteristic_length`) makes the
metrics invariant to the choice of length unit; :func:`torque_scale_for` computes it. The closure
margin of :mod:`pingrasp.closure` needs no scaling: it is invariant under any linear map of wrench
space.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from ._qp import DEFAULT_SETTINGS, DenseQP, QPSolution, SolverSettings, solve_qp
from ._validation import as_array, check_edge_count, check_positive
from .closure import (
    MARGIN_TOL,
    _wrench_set,
    closure_outcome,
    conditioning_scale,
    contact_edges,
)
from .contact import Contact, ContactModel
from .errors import HullError, InvalidInputError, SolverError
from .grasp import _check_contacts, grasp_map, planar_grasp_map, scale_torques

#: Norms of :func:`ferrari_canny`.
NORMS = ("L1", "Linf")


def characteristic_length(contacts: Sequence[Contact]) -> float:
    """The largest distance of a contact point from the object origin [m] (> 0)."""
    contacts = _check_contacts(contacts)
    length = max(float(np.linalg.norm(c.oMc.translation)) for c in contacts)
    if length == 0.0:
        raise InvalidInputError(
            "every contact is at the object origin, so no characteristic length exists; "
            "pass torque_scale explicitly"
        )
    return length


def torque_scale_for(contacts: Sequence[Contact]) -> float:
    """``1 / characteristic_length(contacts)`` [1/m]: torques become forces at that lever arm."""
    return 1.0 / characteristic_length(contacts)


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
        num_facets: facets of the hull (0 when not force closure).
    """

    epsilon: float
    weakest_wrench: np.ndarray
    norm: str
    torque_scale: float
    num_facets: int


def hull_epsilon(points: np.ndarray) -> tuple[float, np.ndarray, int]:
    """Inradius about the origin of the hull of ``points`` (N, d) that contains it in its interior.

    Uses qhull (scipy's ``ConvexHull``): each facet is :math:`a^T x + b \\le 0` with unit a, so its
    distance from the origin is :math:`-b`; the radius is the smallest.

    Returns:
        ``(epsilon, unit normal of the nearest facet, number of facets)``.

    Raises:
        HullError: qhull failed.
    """
    try:
        hull = ConvexHull(points)
    except QhullError as exc:  # pragma: no cover - the callers establish a full-dimensional hull
        raise HullError(str(exc).strip().splitlines()[0]) from exc
    offsets = -hull.equations[:, -1]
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


def ferrari_canny(
    contacts: Sequence[Contact],
    *,
    cone_edges: int = 8,
    norm: str = "L1",
    torque_scale: float = 1.0,
    planar: bool = False,
    tol: float = MARGIN_TOL,
    settings: SolverSettings = DEFAULT_SETTINGS,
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
    grasp: one contact, a rank-deficient G, coplanar wrenches) has :math:`\\epsilon = 0` and qhull is
    not called; otherwise the hull is full dimensional and qhull gives its facets.

    Args:
        contacts: the contacts.
        cone_edges: edges of each friction pyramid (inscribed).
        norm: ``"L1"`` or ``"Linf"``.
        torque_scale: multiplies the torque rows [1/m] (see :func:`torque_scale_for`).
        planar: use the planar wrench space :math:`(f_x, f_y, \\tau_z)` and the exact planar cones.
        tol: closure margin tolerance, as in :func:`~pingrasp.force_closure`.
        settings: proxsuite tolerances and limits for the closure test.

    Returns:
        An :class:`EpsilonResult`.
    """
    contacts = _check_contacts(contacts)
    cone_edges = check_edge_count(cone_edges)
    torque_scale = check_positive(torque_scale, "torque_scale", "[1/m]")
    if norm not in NORMS:
        raise InvalidInputError(f"norm must be one of {', '.join(NORMS)}, got {norm!r}")
    W, edges = _wrench_set(contacts, cone_edges, planar, False)
    points = np.array([c.oMc.translation for c in contacts])
    outcome = closure_outcome(W, points, planar, settings, check_positive(tol, "tol"))
    W = scale_torques(W, torque_scale, planar)
    if outcome.status != "force_closure":
        separator = scale_torques(outcome.separator, 1.0 / torque_scale, planar)
        return EpsilonResult(0.0, separator / np.linalg.norm(separator), norm, torque_scale, 0)
    if norm == "L1":
        points = W.T
    else:
        sizes = np.cumsum([0] + [E.shape[1] for E in edges])
        points = minkowski_vertices([W[:, a:b] for a, b in itertools.pairwise(sizes)])
    epsilon, normal, facets = hull_epsilon(points)
    return EpsilonResult(epsilon, normal, norm, torque_scale, facets)


def _singular_values(contacts: Sequence[Contact], torque_scale: float, planar: bool) -> np.ndarray:
    contacts = _check_contacts(contacts)
    G = planar_grasp_map(contacts) if planar else grasp_map(contacts)
    G = scale_torques(G, check_positive(torque_scale, "torque_scale", "[1/m]"), planar)
    sigma = np.linalg.svd(G, compute_uv=False)
    return np.pad(sigma, (0, G.shape[0] - sigma.size))  # fewer columns than rows: zeros


def min_singular_value(
    contacts: Sequence[Contact], *, torque_scale: float = 1.0, planar: bool = False
) -> float:
    """:math:`\\sigma_{\\min}(G)` with scaled torque rows: 0 when G is rank deficient (MLS §5.5)."""
    return float(_singular_values(contacts, torque_scale, planar)[-1])


def isotropy(
    contacts: Sequence[Contact], *, torque_scale: float = 1.0, planar: bool = False
) -> float:
    """:math:`\\sigma_{\\min}(G) / \\sigma_{\\max}(G)` in [0, 1], with scaled torque rows."""
    sigma = _singular_values(contacts, torque_scale, planar)
    return float(sigma[-1] / sigma[0]) if sigma[0] > 0 else 0.0


# --- Optimal contact forces ----------------------------------------------------------------------


def cone_halfspaces(edges: np.ndarray, model: ContactModel, torsion_mu: float) -> np.ndarray:
    """Rows c with :math:`c^T f \\ge 0` describing the cone spanned by ``edges`` (m, k) of one contact.

    Point contact: the facet between consecutive edges :math:`e_j, e_{j+1}` has inward normal
    :math:`e_j \\times e_{j+1}`. Soft finger: those facets (torsion coefficient 0) and
    :math:`\\gamma f_3 \\mp f_4 \\ge 0`. Planar edges :math:`e_3 \\pm \\mu t`: the two planar facets
    :math:`\\mu f_3 \\pm t^T f \\ge 0` (the out-of-plane force is left free; it is 0 at the optimum).
    Frictionless: :math:`f \\ge 0`.
    """
    if model is ContactModel.FRICTIONLESS:
        return np.ones((1, 1))
    force_edges = edges[:3]
    k = force_edges.shape[1]
    if k == 2:  # planar: e3 + mu t, e3 - mu t
        mu_t = (force_edges[:, 0] - force_edges[:, 1]) / 2.0
        mu = float(np.linalg.norm(mu_t))
        t = mu_t / mu if mu > 0 else np.zeros(3)
        rows = np.array([mu * np.eye(3)[2] - t, mu * np.eye(3)[2] + t])
    else:
        unique = force_edges[:, : k // 2] if model is ContactModel.SOFT_FINGER else force_edges
        rows = np.cross(unique.T, np.roll(unique, -1, axis=1).T)
        rows /= np.linalg.norm(rows, axis=1, keepdims=True)
    if model is ContactModel.POINT_FRICTION:
        return rows
    rows = np.hstack([rows, np.zeros((rows.shape[0], 1))])
    torsion = np.array([[0.0, 0.0, torsion_mu, -1.0], [0.0, 0.0, torsion_mu, 1.0]])
    return np.vstack([rows, torsion])


@dataclass(frozen=True, eq=False)
class ForceResult:
    """The outcome of :func:`optimal_contact_forces`.

    Attributes:
        feasible: whether contact forces in the (inscribed) cones balance the external wrench.
        forces: the minimum-norm contact forces (contact coordinates, stacked in contact order) when
            feasible; otherwise the admissible forces that come closest to balancing it (closest
            with torques scaled by :func:`~pingrasp.closure.conditioning_scale`) [N, N m].
        norm: :math:`\\|f\\|_2` of the stacked forces [N].
        residual: :math:`\\|G f + F_{ext}\\|` [N, N m]: at solver accuracy when feasible; otherwise the
            part of the external wrench that those closest forces leave unbalanced.
        certificate: when infeasible, a unit wrench u with :math:`u^T G f \\ge 0` for every admissible
            f and :math:`u^T F_{ext} > 0`: proof that no admissible f balances :math:`F_{ext}`.
        solver_status: proxsuite's status of the deciding solve.
        iterations: proxsuite iterations, summed.
    """

    feasible: bool
    forces: np.ndarray
    norm: float
    residual: float
    certificate: np.ndarray | None
    solver_status: str
    iterations: int


def force_problem(G: np.ndarray, halfspaces: np.ndarray, external_wrench: np.ndarray) -> DenseQP:
    r"""The minimum-norm force QP, :math:`\min_f \tfrac12 \|f\|^2` s.t.
    :math:`G f = -F_{ext}` and :math:`C f \ge 0`. It may be infeasible: proxsuite's own
    infeasibility test is left on, to stop early."""
    m = G.shape[1]
    return DenseQP(
        H=np.eye(m),
        g=np.zeros(m),
        A=G,
        b=-external_wrench,
        C=halfspaces,
        l=np.zeros(halfspaces.shape[0]),
        u=np.full(halfspaces.shape[0], np.inf),
        name="minimum-norm contact force QP",
        feasible_by_construction=False,
        precondition=False,
    )


def certificate_problem(W: np.ndarray, external_wrench: np.ndarray) -> DenseQP:
    r"""The projection of :math:`F_{ext}` onto the dual cone :math:`K^* = \{u : W^T u \ge 0\}`.

    .. math::

        u^\star = \arg\min_u \tfrac12 \|u - F_{ext}\|^2 \quad \text{s.t.} \quad W^T u \ge 0.

    By Moreau's decomposition :math:`F_{ext} = u^\star - W\alpha` with :math:`\alpha \ge 0` (the
    multipliers), :math:`u^{\star T} W\alpha = 0`: so :math:`u^\star = 0` exactly when
    :math:`-F_{ext} = W\alpha` can be balanced, and otherwise :math:`\|u^\star\|` is the distance from
    :math:`-F_{ext}` to the cone :math:`G(FC)` and :math:`u^\star / \|u^\star\|` the certificate. A
    strongly convex QP in d variables, always feasible (u = 0).
    """
    d, k = W.shape
    return DenseQP(
        H=np.eye(d),
        g=-external_wrench,
        C=W.T,
        l=np.zeros(k),
        u=np.full(k, np.inf),
        name="contact force certificate QP",
    )


def forces_result(G: np.ndarray, external_wrench: np.ndarray, solution: QPSolution) -> ForceResult:
    """The feasible :class:`ForceResult` from a solved force QP (original G and wrench)."""
    f = solution.x
    residual = float(np.linalg.norm(G @ f + external_wrench))
    return ForceResult(
        True, f, float(np.linalg.norm(f)), residual, None, solution.status, solution.iterations
    )


#: Relative tolerance of an infeasibility certificate: :math:`w_j^T \hat u \ge -` tol :math:`\|w_j\|`.
CERTIFICATE_TOL = 1e-6

#: The force QP gets this many iterations before the certificate QP is asked whether it is feasible.
FORCE_QP_ITERATIONS = 300


def optimal_contact_forces(
    contacts: Sequence[Contact],
    external_wrench: np.ndarray,
    *,
    cone_edges: int = 8,
    planar: bool = False,
    feasibility_tol: float = 1e-6,
    settings: SolverSettings = DEFAULT_SETTINGS,
) -> ForceResult:
    """The smallest contact forces in the friction cones that balance an external wrench.

    Solves, with proxsuite, :math:`\\min \\tfrac12 \\|f\\|_2^2` (the Euclidean norm of the stacked
    contact forces, in contact coordinates) subject to :math:`G f + F_{ext} = 0` and each
    :math:`f_i` in its inscribed friction pyramid (so inside the true cone). When no such forces exist,
    the projection of :math:`F_{ext}` onto the dual cone (:func:`certificate_problem`) gives the
    certificate (see :class:`ForceResult` and :func:`solve_forces`).

    Args:
        contacts: the contacts.
        external_wrench: the wrench applied to the object by everything but the fingers (e.g.
            gravity :math:`[0, 0, -m g, 0, 0, 0]`), object frame, shape (6,), or (3,) when planar
            [N, N m].
        cone_edges: edges of each friction pyramid.
        planar: planar wrench space and exact planar cones.
        feasibility_tol: relative distance from :math:`-F_{ext}` to the cone :math:`G(FC)`
            (divided by :math:`\\max(1, \\|F_{ext}\\|)`) above which the wrench counts as impossible
            to balance [-].
        settings: proxsuite tolerances and limits.

    Raises:
        SolverError: a QP did not solve (never reported as "infeasible").
    """
    contacts = _check_contacts(contacts)
    cone_edges = check_edge_count(cone_edges)
    d = 3 if planar else 6
    external_wrench = as_array(external_wrench, (d,), "external_wrench")
    G = planar_grasp_map(contacts) if planar else grasp_map(contacts)
    C, E = cone_matrices(contacts, cone_edges, planar)
    points = np.array([c.oMc.translation for c in contacts])
    return solve_forces(
        G,
        C,
        E,
        external_wrench,
        conditioning_scale(points),
        planar,
        feasibility_tol,
        settings,
    )


def cone_matrices(
    contacts: Sequence[Contact], cone_edges: int, planar: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Block-diagonal halfspaces C (:math:`C f \\ge 0`) and edges E (:math:`f = E\\alpha`) of the
    contacts' (inscribed or planar) friction cones."""
    contacts = _check_contacts(contacts)
    edges = [contact_edges(c, cone_edges, planar=planar) for c in contacts]
    halfspaces = [
        cone_halfspaces(E, c.model, c.torsion_mu) for E, c in zip(edges, contacts, strict=True)
    ]
    return block_diagonal(halfspaces), block_diagonal(edges)


def block_halfspaces(contacts: Sequence[Contact], cone_edges: int, planar: bool) -> np.ndarray:
    """Block-diagonal halfspace matrix C (C f >= 0) of all the contacts' cones."""
    return cone_matrices(contacts, cone_edges, planar)[0]


def block_diagonal(blocks: Sequence[np.ndarray]) -> np.ndarray:
    """The block-diagonal matrix of 2-D ``blocks``."""
    rows, cols = sum(b.shape[0] for b in blocks), sum(b.shape[1] for b in blocks)
    out = np.zeros((rows, cols))
    r = c = 0
    for block in blocks:
        out[r : r + block.shape[0], c : c + block.shape[1]] = block
        r, c = r + block.shape[0], c + block.shape[1]
    return out


def solve_forces(
    G: np.ndarray,
    C: np.ndarray,
    edges: np.ndarray,
    external_wrench: np.ndarray,
    scale: float,
    planar: bool,
    feasibility_tol: float,
    settings: SolverSettings,
) -> ForceResult:
    r"""Decide and solve one force problem (G, halfspaces C, block edges E, F_ext).

    The torque rows of G and F_ext are multiplied by ``scale`` (see
    :func:`~pingrasp.closure.conditioning_scale`) for the solves. The force QP runs first, for at
    most :data:`FORCE_QP_ITERATIONS` and with proxsuite's infeasibility test on. If it does not
    solve, the certificate QP decides: the wrench is declared unbalanceable only when the distance
    :math:`\|u^\star\|` from :math:`-F_{ext}` to the cone exceeds ``feasibility_tol``
    :math:`\max(1, \|F_{ext}\|)` and :math:`\hat u` checks (:math:`w_j^T \hat u \ge`
    -:data:`CERTIFICATE_TOL` :math:`\|w_j\|` for every primitive wrench); otherwise the force QP
    runs again with the full budget and no early stop, and its failure is a
    :class:`~pingrasp.errors.SolverError`.
    """
    G_s = scale_torques(G, scale, planar)
    F_s = scale_torques(external_wrench, scale, planar)
    short = dataclasses.replace(settings, max_iter=min(settings.max_iter, FORCE_QP_ITERATIONS))
    forces_qp = force_problem(G_s, C, F_s)
    try:
        return forces_result(G, external_wrench, solve_qp(forces_qp, short))
    except SolverError:
        pass
    W_s = G_s @ edges
    certificate = solve_qp(certificate_problem(W_s, F_s), settings)
    distance = float(np.linalg.norm(certificate.x))
    threshold = feasibility_tol * max(1.0, float(np.linalg.norm(F_s)))
    if distance > threshold:
        u_s = certificate.x / distance
        # The certificate must hold to CERTIFICATE_TOL, relative: every admissible wrench has a
        # component along u of at least -CERTIFICATE_TOL |w|.
        slack = (W_s.T @ u_s) / np.maximum(np.linalg.norm(W_s, axis=0), 1e-300)
        if slack.min() >= -CERTIFICATE_TOL and F_s @ u_s > threshold:
            u = scale_torques(u_s, scale, planar)
            u /= np.linalg.norm(u)
            alpha = np.maximum(-certificate.z, 0.0)  # lower bounds are active: z <= 0
            f = edges @ alpha
            return ForceResult(
                feasible=False,
                forces=f,
                norm=float(np.linalg.norm(f)),
                residual=float(np.linalg.norm(G @ f + external_wrench)),
                certificate=u,
                solver_status=certificate.status,
                iterations=certificate.iterations,
            )
    retry = dataclasses.replace(forces_qp, feasible_by_construction=True)
    return forces_result(G, external_wrench, solve_qp(retry, settings))
