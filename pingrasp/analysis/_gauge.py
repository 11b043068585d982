"""The gauge LP of force closure and the primitive wrench sets it reads (internal).

Shared by :mod:`~pingrasp.analysis.closure` (the verdict), :mod:`~pingrasp.analysis.quality`,
:mod:`~pingrasp.analysis.forces`, :mod:`~pingrasp.analysis.batch`, the peers' conventions and the
plots: the friction-cone edges of each contact, the wrench set, the LP (solved by the compiled
simplex or by proxsuite), the degenerate and rank checks and the certificates. The mathematics is
in the docstring of :mod:`pingrasp.analysis.closure`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .._qp import DenseQP, QPSolution
from .._validation import check_edge_count
from ..core.contact import Contact, ContactModel, friction_cone_edges
from ..core.grasp import grasp_map, planar_grasp_map
from ..errors import InvalidInputError
from ..tolerances import GRAM_FULL_RANK, GRAM_TRUSTED, MARGIN_TOL, RANK_TOL

__all__ = [
    "CONES",
    "DEFAULT_CONE_EDGES",
    "MARGIN_TOL",
    "RANK_TOL",
    "SOLVERS",
    "ClosureStatus",
    "GaugeOutcome",
    "certify",
    "check_cone",
    "check_solver",
    "contact_edge_list",
    "contact_edges",
    "degenerate_outcomes",
    "gauge_problem",
    "interpret_gauge",
    "kernel_outcomes",
    "planar_edges",
    "planar_tangents",
    "smallest_singular_values",
    "wrench_set",
]


#: Cone choices of :func:`force_closure`.
CONES = ("exact", "pyramid")

#: Edges of each friction pyramid where none are asked for [-].
DEFAULT_CONE_EDGES = 8


def check_cone(cone: object, cone_edges: object, planar: bool) -> tuple[str, int]:
    """The cone and the pyramids' edge count: ``cone_edges`` (default 8) is for ``cone="pyramid"``.

    With ``cone="exact"`` (the default) there are no pyramid edges to set, so an explicit
    ``cone_edges`` is refused instead of being ignored (planar grasps use the exact planar cone
    whatever is passed, as before).
    """
    if cone not in CONES:
        raise InvalidInputError(f"cone must be one of {', '.join(CONES)}, got {cone!r}")
    if cone_edges is None:
        return str(cone), DEFAULT_CONE_EDGES
    edges = check_edge_count(cone_edges)
    if cone == "exact" and not planar:
        raise InvalidInputError(
            f"cone_edges={edges} sets the edges of friction pyramids, and cone='exact' (the "
            "default) has none: pass cone='pyramid' with it"
        )
    return str(cone), edges


def planar_edges(rotations: np.ndarray, contact_model: ContactModel, mu: float) -> np.ndarray:
    """Edges of the exact planar friction cone, in contact-frame coordinates, for unit normal force.

    In a planar grasp the in-plane tangent of a contact with inward normal n is
    :math:`t = e_z \\times n`, and the planar Coulomb cone :math:`|f_t| \\le \\mu f_n` has the two
    edges :math:`n \\pm \\mu t`, exactly. Expressed in the contact frame they are
    :math:`e_3 \\pm \\mu R^T t`; a soft finger's moment about an in-plane normal does no planar work
    and gets 0.

    Args:
        rotations: contact-frame rotations, shape (..., 3, 3).
        contact_model: the contact model (all contacts alike).
        mu: Coulomb friction coefficient [-].

    Returns:
        Shape (..., m, 2), the edges as columns (FRICTIONLESS: (..., 1, 1), the normal force).
    """
    shape = rotations.shape[:-2]
    if contact_model is ContactModel.FRICTIONLESS:
        return np.ones((*shape, 1, 1))
    tangent = np.zeros((*shape, contact_model.m))
    tangent[..., :3] = planar_tangents(rotations)
    base = np.zeros((*shape, contact_model.m))
    base[..., 2] = 1.0
    return np.stack([base + mu * tangent, base - mu * tangent], axis=-1)


def planar_tangents(rotations: np.ndarray) -> np.ndarray:
    """The in-plane unit tangent :math:`t = e_z \\times n` of contact frames (..., 3, 3), in contact
    coordinates :math:`R^T t`, shape (..., 3)."""
    normal = rotations[..., :, 2]
    tangent_o = np.stack([-normal[..., 1], normal[..., 0], np.zeros_like(normal[..., 0])], axis=-1)
    return np.einsum("...ji,...j->...i", rotations, tangent_o)


def contact_edges(
    contact: Contact, cone_edges: int = 8, *, planar: bool = False, outer: bool = False
) -> np.ndarray:
    """Edges of the contact's (polyhedral or planar) friction cone in contact coordinates, (m, k_i)."""
    if not planar:
        return friction_cone_edges(
            contact.contact_model, contact.mu, cone_edges, contact.torsion_mu, outer=outer
        )
    return planar_edges(contact.oMc.rotation, contact.contact_model, contact.mu)


def contact_edge_list(
    contacts: Sequence[Contact], cone_edges: int, *, planar: bool, outer: bool = False
) -> list[np.ndarray]:
    """:func:`contact_edges` of each contact; in space, contacts that share model and coefficients
    share one array (built once: a single grasp call pays per distinct cone, not per contact)."""
    if planar:
        return [contact_edges(c, cone_edges, planar=True, outer=outer) for c in contacts]
    built: dict[tuple, np.ndarray] = {}
    edges = []
    for c in contacts:
        key = (c.contact_model._value_, c.mu, c.torsion_mu)  # (a str hashes faster than an Enum)
        if key not in built:
            built[key] = contact_edges(c, cone_edges, outer=outer)
        edges.append(built[key])
    return edges


def wrench_set(
    contacts: list[Contact], cone_edges: int, planar: bool, outer: bool
) -> tuple[np.ndarray, list[np.ndarray]]:
    """Primitive wrenches W (d, k) and the per-contact edge matrices E_i (m_i, k_i)."""
    G = planar_grasp_map(contacts) if planar else grasp_map(contacts)
    edges = contact_edge_list(contacts, cone_edges, planar=planar, outer=outer)
    first = edges[0]
    if all(E is first for E in edges):  # one cone for all (the common case): one batched product
        n, (m, k) = len(contacts), first.shape
        blocks = G.reshape(G.shape[0], n, m).transpose(1, 0, 2) @ first  # (n, d, k): G_i E
        return blocks.transpose(1, 0, 2).reshape(G.shape[0], n * k), edges
    columns, start = [], 0
    for contact, E in zip(contacts, edges, strict=True):
        columns.append(G[:, start : start + contact.m] @ E)
        start += contact.m
    return np.hstack(columns), edges


#: The statuses of a closure verdict (:attr:`ClosureResult.status`).
ClosureStatus = Literal["force_closure", "not_force_closure", "boundary", "degenerate", "undecided"]


@dataclass(frozen=True, eq=False)
class GaugeOutcome:
    """What the gauge LP says of one wrench set (internal; :class:`ClosureResult` is public)."""

    status: ClosureStatus
    gauge: float
    alpha: np.ndarray | None
    separator: np.ndarray | None
    certificate: float
    solver_status: str
    iterations: int


def _row_norms(centred_t: np.ndarray) -> np.ndarray:
    norms = np.linalg.norm(centred_t, axis=-1)
    return np.where(norms > 0.0, norms, 1.0)


def gauge_problem(W: np.ndarray) -> DenseQP:
    r"""The compact dual LP of the module docstring, for wrenches W (d, k).

    Each constraint row is divided by its norm, :math:`(v_j / \|v_j\|)^T y \le 1 / (k \|v_j\|)`,
    which conditions the LP as well as proxsuite's Ruiz equilibration does, at no cost; so the
    preconditioner is not run. :func:`interpret_gauge` undoes the scaling of the multipliers.
    """
    d, k = W.shape
    centroid = W.mean(axis=1)
    rows = (W - centroid[:, None]).T
    norms = _row_norms(rows)
    return DenseQP(
        H=np.zeros((d, d)),
        g=centroid,
        C=rows / norms[:, None],
        l=np.full(k, -np.inf),
        u=1.0 / (k * norms),
        name="force-closure gauge LP",
        precondition=False,
    )


def degenerate_outcomes(W: np.ndarray, rank_tol: float = RANK_TOL) -> list[GaugeOutcome | None]:
    """For wrench sets W (B, d, k): the outcome of those whose hull is not full dimensional.

    The hull of the :math:`w_j` is full dimensional iff the centred wrenches :math:`w_j - \\bar c` have
    rank d, tested as :math:`\\sigma_d > ` ``rank_tol`` :math:`\\sigma_1` (scale invariant). When they do not, a unit u with :math:`(w_j - \\bar c)^T u = 0` exists; oriented so that
    :math:`\\bar c^T u \\ge 0`, every :math:`w_j^T u = \\bar c^T u \\ge 0`: u cannot be resisted.

    Returns:
        A list of length B: a ``"degenerate"`` outcome, or ``None`` where the hull is full dimensional.
    """
    num, d, k = W.shape
    centroid = W.mean(axis=2)
    centred = W - centroid[:, :, None]
    if k < d + 1:
        # Fewer than d + 1 points never span a full-dimensional hull (seed problem 4.4).
        left = np.linalg.svd(centred, full_matrices=True)[0]
        flat = np.ones(num, dtype=bool)
        normals = left[:, :, -1]
    else:
        # Relative to the largest singular value, so that the test does not depend on the wrenches'
        # unit or size (a zero set is flat too). The eigenvalues of the d x d Gram matrix settle
        # the clearly full-rank sets cheaply (sigma_d / sigma_1 > 1e-6, far above rank_tol); the
        # SVD decides the others exactly.
        gram = centred @ np.swapaxes(centred, 1, 2)
        lam = np.linalg.eigvalsh(gram)
        clear = lam[:, 0] > GRAM_FULL_RANK * lam[:, -1]
        flat = np.zeros(num, dtype=bool)
        normals = np.zeros((num, d))
        doubtful = np.flatnonzero(~clear)
        if len(doubtful):
            left, sigma, _ = np.linalg.svd(centred[doubtful], full_matrices=False)
            flat[doubtful] = sigma[:, -1] <= rank_tol * sigma[:, 0]
            normals[doubtful] = left[:, :, -1]
    outcomes: list[GaugeOutcome | None] = [None] * num
    for b in np.flatnonzero(flat):
        u = normals[b] * (1.0 if centroid[b] @ normals[b] >= 0 else -1.0)
        outcomes[b] = GaugeOutcome(
            status="degenerate",
            gauge=np.inf,
            alpha=None,
            separator=u,
            certificate=float((W[b].T @ u).min()),
            solver_status="not run",
            iterations=0,
        )
    return outcomes


def interpret_gauge(
    W: np.ndarray,
    solution: QPSolution,
    tol: float = MARGIN_TOL,
    sigma_min: float | None = None,
) -> GaugeOutcome:
    r"""Verdict, witness and certificate from a solved gauge LP (see the module docstring).

    Args:
        W: the wrenches (d, k).
        solution: proxsuite's (or HiGHS's) solution of :func:`gauge_problem` (W).
        tol: margin tolerance [-].
        sigma_min: :math:`\sigma_{\min}(W)` if already known (batches compute it at once).
    """
    _d, k = W.shape
    y = solution.x
    centroid = W.mean(axis=1)
    margin = 1.0 + k * float(centroid @ y)  # = k t* = 1 - gamma
    alpha = None
    if margin > tol:
        # Multipliers of the unscaled rows: z_j = z'_j / |v_j|.
        z = np.maximum(solution.z, 0.0) / _row_norms((W - centroid[:, None]).T)
        alpha = z + (1.0 - z.sum()) / k
    return certify(W, margin, alpha, y, tol, sigma_min, solution.status, solution.iterations)


def certify(
    W: np.ndarray,
    margin: float,
    alpha: np.ndarray | None,
    y: np.ndarray,
    tol: float,
    sigma_min: float | None,
    solver_status: str,
    iterations: int,
) -> GaugeOutcome:
    r"""Certify a gauge-LP answer, whichever solver gave it (see the module docstring), by the one
    certifier, :func:`pingrasp.analysis._closure_kernel.certify_answer`, which the compiled pass
    runs too.

    Closure (``margin > tol``): the internal force ``alpha`` is polished onto
    :math:`\{W\alpha = 0, \mathbf 1^T\alpha = 1\}` and certified by
    :math:`\min_j \alpha_j > \|W\alpha\| / \sigma_{\min}(W)`. Otherwise the separator
    :math:`u = -y / \|y\|` (y: the compact dual's solution, any positive multiple) is certified by
    :math:`\min_j w_j^T u > 0`. What neither certifies is ``"boundary"``.
    """
    from ..core._jit import run
    from ._closure_kernel import CLOSURE, NOT_CLOSURE, certify_answer

    _d, k = W.shape
    W = np.ascontiguousarray(W, dtype=np.float64)
    y = np.ascontiguousarray(y, dtype=np.float64)
    if margin > tol:
        alpha = np.array(np.zeros(k) if alpha is None else alpha, dtype=np.float64)  # polished
        if sigma_min is None:
            sigma_min = float(smallest_singular_values(W[None])[0])
        code, certificate = run(certify_answer, W, margin, alpha, y, tol, sigma_min)
        status: ClosureStatus = "force_closure" if code == CLOSURE else "boundary"
        return GaugeOutcome(
            status, 1.0 - margin, alpha, None, float(certificate), solver_status, iterations
        )
    code, certificate = run(certify_answer, W, margin, np.zeros(k), y, tol, 1.0)
    norm = float(np.linalg.norm(y))
    u = -y / norm if norm > 0 else np.zeros_like(y)
    verdict: ClosureStatus = "not_force_closure" if code == NOT_CLOSURE else "boundary"
    return GaugeOutcome(
        verdict, 1.0 - margin, None, u, float(certificate), solver_status, iterations
    )


def smallest_singular_values(W: np.ndarray) -> np.ndarray:
    """:math:`\\sigma_{\\min}` of each W (B, d, k), k >= d: from the eigenvalues of :math:`WW^T` where
    they are well above rounding, by an SVD elsewhere."""
    lam = np.linalg.eigvalsh(W @ np.swapaxes(W, 1, 2))
    sigma = np.sqrt(np.maximum(lam[:, 0], 0.0))
    doubtful = np.flatnonzero(lam[:, 0] <= GRAM_TRUSTED * lam[:, -1])
    if len(doubtful):
        sigma[doubtful] = np.linalg.svd(W[doubtful], compute_uv=False)[:, -1]
    return sigma


def kernel_outcomes(W: np.ndarray, tol: float) -> list[GaugeOutcome | None]:
    """The compiled simplex's answers as certified :class:`GaugeOutcome` objects (with witnesses,
    the rules of :func:`certify`), for single calls.

    Returns, per set, its certified outcome, or None where proxsuite has to decide.
    """
    from ._simplex import SOLVED, batch_gauge

    if W.shape[0] == 0:
        return []
    code, beta, y = batch_gauge(np.ascontiguousarray(W))
    sigma_min = smallest_singular_values(W)
    k = W.shape[2]
    out: list[GaugeOutcome | None] = []
    for b in range(W.shape[0]):
        if code[b] != SOLVED:
            out.append(None)
            continue
        margin = 1.0 - float(beta[b].sum())
        outcome = certify(
            W[b], margin, beta[b] + margin / k, y[b], tol, float(sigma_min[b]), "KERNEL_OPTIMAL", 0
        )
        out.append(None if outcome.status == "boundary" and abs(margin) > tol else outcome)
    return out


#: Solvers of the gauge LP: the compiled exact simplex (falling back on proxsuite), or proxsuite.
SOLVERS = ("kernel", "proxsuite")


def check_solver(solver: object) -> str:
    if solver not in SOLVERS:
        raise InvalidInputError(f"solver must be one of {', '.join(SOLVERS)}, got {solver!r}")
    return str(solver)
