"""Scoring many candidate grasps at once: closure, margin and epsilon; optimal forces in batches.

The batch functions give the same verdicts and numbers as the one-grasp functions
(:func:`~pingrasp.force_closure`, :func:`~pingrasp.ferrari_canny`,
:func:`~pingrasp.optimal_contact_forces`), and are faster because

1. the grasp maps and primitive wrenches of all grasps are built with array operations;
2. grasps whose wrench hull is not full dimensional are settled by one batched SVD;
3. grasps that are clearly not force closure are settled by a certificate: a few vectorised
   Gilbert (Frank-Wolfe) steps towards the point of the hull nearest the origin give a candidate u,
   and :math:`\\min_j w_j^T u > 0`, checked exactly, proves the origin is outside the hull (so the
   margin and epsilon are 0). A candidate that fails the check proves nothing and the grasp goes on;
4. every other grasp gets the gauge LP of :mod:`pingrasp.closure`, all of them solved together by
   proxsuite's ``solve_in_parallel``;
5. qhull runs only for the grasps that are force closure.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._qp import DEFAULT_SETTINGS, SolverSettings, solve_qps
from ._validation import as_array, check_edge_count, check_friction, check_positive
from .closure import (
    MARGIN_TOL,
    conditioning_scale,
    degenerate_outcomes,
    gauge_problem,
    interpret_gauge,
    planar_edges,
)
from .contact import ContactModel, friction_cone_edges, tangent_basis
from .errors import InvalidInputError, ShapeError, SolverError
from .grasp import batch_grasp_map, scale_torques
from .quality import (
    NORMS,
    ForceResult,
    block_diagonal,
    cone_halfspaces,
    force_problem,
    forces_result,
    hull_epsilon,
    minkowski_vertices,
    solve_forces,
)

#: Gilbert steps of the separation pre-check (each is one pass over the wrenches).
SEPARATION_STEPS = 24


def batch_primitive_wrenches(
    points: np.ndarray,
    inward_normals: np.ndarray,
    *,
    mu: float,
    model: ContactModel | str = ContactModel.POINT_FRICTION,
    cone_edges: int = 8,
    torsion_mu: float = 0.0,
    planar: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """Grasp maps (B, d, n m) and primitive wrenches (B, d, n k) of many grasps of one contact model.

    Equal, grasp by grasp, to :func:`~pingrasp.grasp_map` and
    :func:`~pingrasp.closure.primitive_wrenches` of the contacts
    ``Contact.from_point_normal(points[b, i], inward_normals[b, i], model, mu, torsion_mu)``.
    """
    model = ContactModel.parse(model)
    mu = check_friction(mu, "mu")
    torsion_mu = check_friction(torsion_mu, "torsion_mu")
    cone_edges = check_edge_count(cone_edges)
    G = batch_grasp_map(points, inward_normals, model, planar=planar)
    num, d, _ = G.shape
    n, m = np.asarray(points).shape[1], model.m
    blocks = G.reshape(num, d, n, m)
    if not planar:
        E = friction_cone_edges(model, mu, cone_edges, torsion_mu)
        return G, (blocks @ E).reshape(num, d, n * E.shape[1])
    E = _planar_edge_blocks(inward_normals, model, mu)
    return G, np.einsum("bdnm,bnmk->bdnk", blocks, E).reshape(num, d, n * E.shape[-1])


def _planar_edge_blocks(inward_normals: np.ndarray, model: ContactModel, mu: float) -> np.ndarray:
    """Planar cone edges (B, n, m, k) in the contact frames of :func:`~pingrasp.batch_grasp_map`."""
    normals = np.asarray(inward_normals, dtype=np.float64)
    normals = normals / np.linalg.norm(normals, axis=-1, keepdims=True)
    return planar_edges(tangent_basis(normals), model, mu)


def separated(W: np.ndarray, steps: int = SEPARATION_STEPS) -> np.ndarray:
    """Which wrench sets W (B, d, k) provably miss the origin: :math:`\\exists u: W^T u > 0`.

    Gilbert's algorithm from the centroid; after each step the current point u is tested with
    :math:`\\min_j w_j^T u > \\delta` (:math:`\\delta` covers rounding in the products). True is a
    proof; False proves nothing.
    """
    num = W.shape[0]
    rows = np.arange(num)
    x = W.mean(axis=2)
    proven = np.zeros(num, dtype=bool)
    scale = np.abs(W).max(axis=(1, 2))
    for _ in range(steps):
        dots = (x[:, None, :] @ W)[:, 0]
        j = np.argmin(dots, axis=1)
        lowest = dots[rows, j]
        proven |= lowest > 1e-12 * scale * np.linalg.norm(x, axis=1)
        support = W[rows, :, j]
        step = x - support
        denom = np.einsum("bd,bd->b", step, step)
        lam = np.clip(np.einsum("bd,bd->b", x, step) / np.where(denom > 0, denom, 1.0), 0.0, 1.0)
        x = x - lam[:, None] * step
    return proven


def interior_certified(
    W: np.ndarray, steps: int = SEPARATION_STEPS, tol: float = MARGIN_TOL
) -> np.ndarray:
    """Which wrench sets W (B, d, k), of full rank d, provably have the origin inside their hull.

    Alternating projections between the affine set :math:`\\{W\\alpha = 0, \\mathbf 1^T \\alpha = 1\\}`
    and :math:`\\{\\alpha \\ge \\delta\\}` (:math:`\\delta = 0.2 / k`) look for a strictly positive
    internal force. An iterate :math:`\\alpha` is a proof when
    :math:`\\min_j \\alpha_j - \\|W\\alpha\\| / \\sigma_{\\min}(W) > \\mathrm{tol} / k`: an exact null
    vector with all entries above tol/k then exists, so the closure margin exceeds ``tol`` and
    :func:`~pingrasp.force_closure` says force closure too. False proves nothing.
    """
    num, d, k = W.shape
    A = np.concatenate([W, np.ones((num, 1, k))], axis=1)
    pinv = np.swapaxes(A, 1, 2) @ np.linalg.inv(A @ np.swapaxes(A, 1, 2))
    alpha0 = pinv[:, :, d]  # the least-norm alpha with W alpha = 0, sum alpha = 1
    projector = np.eye(k) - pinv @ A
    sigma_min = np.linalg.svd(W, compute_uv=False)[:, -1]
    alpha = alpha0
    proven = np.zeros(num, dtype=bool)
    delta = 0.2 / k
    for _ in range(steps):
        residual = np.linalg.norm((W @ alpha[:, :, None])[:, :, 0], axis=1)
        proven |= alpha.min(axis=1) - residual / sigma_min > tol / k
        alpha = alpha0 + (projector @ np.maximum(alpha, delta)[:, :, None])[:, :, 0]
    return proven


@dataclass(frozen=True, eq=False)
class GraspScores:
    r"""Scores of a batch of grasps, one entry per grasp.

    Attributes:
        is_force_closure: the verdicts, as :func:`~pingrasp.force_closure` gives them (B,).
        margin: the closure margins :math:`1 - \gamma`, 0 when not force closure, NaN where not
            computed (``margin=False`` and certified force closure) (B,) [-].
        epsilon: Ferrari-Canny epsilon, 0 when not force closure, NaN if not asked for (B,) [N].
        settled_by_rank: grasps settled by the rank check (no solve).
        settled_by_certificate: grasps settled by a separation or interior certificate (no solve).
        solved: grasps that went to proxsuite.
    """

    is_force_closure: np.ndarray
    margin: np.ndarray
    epsilon: np.ndarray
    settled_by_rank: int
    settled_by_certificate: int
    solved: int


def score_grasps(
    points: np.ndarray,
    inward_normals: np.ndarray,
    *,
    mu: float,
    model: ContactModel | str = ContactModel.POINT_FRICTION,
    cone_edges: int = 8,
    torque_scale: float = 1.0,
    torsion_mu: float = 0.0,
    planar: bool = False,
    norm: str = "L1",
    margin: bool = True,
    epsilon: bool = True,
    tol: float = MARGIN_TOL,
    settings: SolverSettings = DEFAULT_SETTINGS,
) -> GraspScores:
    """Closure, margin and epsilon of many grasps of one contact model.

    Args:
        points: contact points in the object frame, shape (B, n, 3) [m].
        inward_normals: unit inward normals, shape (B, n, 3) [-].
        mu: Coulomb friction coefficient [-].
        model: the contact model of every contact.
        cone_edges: edges of each friction pyramid (inscribed).
        torque_scale: multiplies the torque rows for epsilon [1/m].
        torsion_mu: torsional friction coefficient [m] (soft fingers).
        planar: planar wrench space and exact planar cones.
        norm: epsilon's norm, ``"L1"`` or ``"Linf"``.
        margin: compute the margin of every force-closure grasp (one gauge LP each). With False,
            grasps whose closure an interior certificate proves get no LP and a NaN margin: the
            fastest screening of candidates.
        epsilon: compute epsilon (qhull, for the force-closure grasps only).
        tol: closure margin tolerance [-].
        settings: proxsuite tolerances, limits and threads.

    Returns:
        A :class:`GraspScores`.

    Raises:
        SolverError: a gauge LP did not solve.
    """
    if norm not in NORMS:
        raise InvalidInputError(f"norm must be one of {', '.join(NORMS)}, got {norm!r}")
    tol = check_positive(tol, "tol")
    torque_scale = check_positive(torque_scale, "torque_scale", "[1/m]")
    _, raw = batch_primitive_wrenches(
        points,
        inward_normals,
        mu=mu,
        model=model,
        cone_edges=cone_edges,
        torsion_mu=torsion_mu,
        planar=planar,
    )
    # Closure is decided on conditioned wrenches (torques / max |p|, as the one-grasp functions do);
    # epsilon is measured on the wrenches scaled by the caller's torque_scale.
    conditioning = conditioning_scale(points)
    W = scale_torques(np.swapaxes(raw, 0, 1), conditioning[:, None], planar).swapaxes(0, 1)
    num = W.shape[0]
    closure = np.zeros(num, dtype=bool)
    margins = np.zeros(num)
    eps = np.zeros(num) if epsilon else np.full(num, np.nan)

    flat = np.array([o is not None for o in degenerate_outcomes(W)], dtype=bool)
    candidates = np.flatnonzero(~flat)
    outside = separated(W[candidates])
    candidates = candidates[~outside]
    settled = int(outside.sum())
    if not margin:
        inside = interior_certified(W[candidates], tol=tol)
        closure[candidates[inside]] = True
        margins[candidates[inside]] = np.nan
        candidates = candidates[~inside]
        settled += int(inside.sum())
    solutions = solve_qps([gauge_problem(W[b]) for b in candidates], settings)
    sigma_min = np.linalg.svd(W[candidates], compute_uv=False)[:, -1] if len(candidates) else []
    for b, solution, sigma in zip(candidates, solutions, sigma_min, strict=True):
        if isinstance(solution, SolverError):
            raise solution
        outcome = interpret_gauge(W[b], solution, tol, sigma)
        if outcome.status == "force_closure":
            closure[b] = True
            margins[b] = 1.0 - outcome.gauge
    if epsilon:
        n = np.asarray(points).shape[1]
        for b in np.flatnonzero(closure):
            scaled = scale_torques(raw[b], torque_scale, planar)
            if norm == "L1":
                hull_points = scaled.T
            else:
                hull_points = minkowski_vertices(np.split(scaled, n, axis=1))
            eps[b] = hull_epsilon(hull_points)[0]
    return GraspScores(
        is_force_closure=closure,
        margin=margins,
        epsilon=eps,
        settled_by_rank=int(flat.sum()),
        settled_by_certificate=settled,
        solved=len(candidates),
    )


def batch_optimal_contact_forces(
    points: np.ndarray,
    inward_normals: np.ndarray,
    external_wrenches: np.ndarray,
    *,
    mu: float,
    model: ContactModel | str = ContactModel.POINT_FRICTION,
    cone_edges: int = 8,
    torsion_mu: float = 0.0,
    planar: bool = False,
    feasibility_tol: float = 1e-6,
    settings: SolverSettings = DEFAULT_SETTINGS,
) -> list[ForceResult]:
    """:func:`~pingrasp.optimal_contact_forces` for many grasps, the force QPs solved in parallel.

    Args:
        points: contact points, shape (B, n, 3) [m].
        inward_normals: unit inward normals, shape (B, n, 3) [-].
        external_wrenches: one external wrench per grasp, shape (B, 6) (or (B, 3) planar), or one
            wrench for all, shape (6,) [N, N m].
        mu, model, cone_edges, torsion_mu, planar: as in :func:`score_grasps`.
        feasibility_tol: as in :func:`~pingrasp.optimal_contact_forces` [-].
        settings: proxsuite tolerances, limits and threads.

    Returns:
        One :class:`~pingrasp.quality.ForceResult` per grasp. Grasps whose force QP does not solve in
        the parallel pass are decided one by one as in the one-grasp function.
    """
    model = ContactModel.parse(model)
    G, _ = batch_primitive_wrenches(
        points,
        inward_normals,
        mu=mu,
        model=model,
        cone_edges=cone_edges,
        torsion_mu=torsion_mu,
        planar=planar,
    )
    num, d, _ = G.shape
    wrenches = as_array(
        external_wrenches, (None,) * np.ndim(external_wrenches), "external_wrenches"
    )
    if wrenches.shape == (d,):
        wrenches = np.broadcast_to(wrenches, (num, d))
    if wrenches.shape != (num, d):
        raise ShapeError("external_wrenches", f"({d},) or ({num}, {d})", wrenches.shape)
    n = np.asarray(points).shape[1]
    C_all, E_all = _batch_cones(inward_normals, model, mu, cone_edges, torsion_mu, planar, n)
    scales = conditioning_scale(points)
    problems = [
        force_problem(
            scale_torques(G[b], scales[b], planar),
            C_all[b],
            scale_torques(wrenches[b], scales[b], planar),
        )
        for b in range(num)
    ]
    results = []
    for b, solution in enumerate(solve_qps(problems, settings)):
        if isinstance(solution, SolverError):
            # Infeasible or hard: decided alone, with the certificate QP, as the one-grasp function.
            results.append(
                solve_forces(
                    G[b],
                    C_all[b],
                    E_all[b],
                    wrenches[b],
                    scales[b],
                    planar,
                    feasibility_tol,
                    settings,
                )
            )
        else:
            results.append(forces_result(G[b], wrenches[b], solution))
    return results


def _batch_cones(
    inward_normals: np.ndarray,
    model: ContactModel,
    mu: float,
    cone_edges: int,
    torsion_mu: float,
    planar: bool,
    n: int,
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Block-diagonal cone halfspaces C and edges E of each grasp (frames of batch_grasp_map)."""
    num = np.asarray(inward_normals).shape[0]
    if not planar:
        edges = friction_cone_edges(model, mu, cone_edges, torsion_mu)
        C = block_diagonal([cone_halfspaces(edges, model, torsion_mu)] * n)
        return [C] * num, [block_diagonal([edges] * n)] * num
    E = _planar_edge_blocks(inward_normals, model, mu)
    halfspaces, edges = [], []
    for b in range(num):
        blocks = [E[b, i] for i in range(n)]
        halfspaces.append(block_diagonal([cone_halfspaces(e, model, torsion_mu) for e in blocks]))
        edges.append(block_diagonal(blocks))
    return halfspaces, edges
