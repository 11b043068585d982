"""Force closure and positive span (seed problem 4; MLS §5.3-5.4), posed as proxsuite problems.

**Primitive wrenches.** Each friction cone is replaced by a polyhedral cone with edges
:math:`e_{i1}, \\dots, e_{ik_i}` (unit normal force each, see
:func:`~pingrasp.friction_cone_edges`); the *primitive wrenches* are the images of the edges,
:math:`w_{ij} = G_i e_{ij}`, the columns of :math:`W = [G_1 E_1, \\dots, G_n E_n] \\in
\\mathbb{R}^{d \\times k}` (d = 6, or 3 for a planar grasp). Every admissible contact force is
:math:`f = E\\alpha` with :math:`\\alpha \\ge 0`, so :math:`G(FC) = \\{W\\alpha : \\alpha \\ge 0\\}`.

**The theorem.** The grasp is force closure, :math:`G(FC) = \\mathbb{R}^d` (seed eq. 21), if and only
if the primitive wrenches positively span :math:`\\mathbb{R}^d` (seed problem 4.3), if and only if the
origin lies in the interior of their convex hull, if and only if W has rank d and some strictly
positive :math:`\\alpha` has :math:`W\\alpha = 0` (MLS Prop. 5.3: a full-rank grasp map and an internal
force in the interior of the cones). pingrasp decides it with the linear program

.. math::

    t^\\star = \\max_{\\alpha, t}\\ t \\quad \\text{s.t.} \\quad W\\alpha = 0,\\ \\mathbf 1^T\\alpha = 1,\\
    \\alpha \\ge t \\mathbf 1,

whose value is :math:`t^\\star = (1 - \\gamma)/k`, with :math:`\\gamma` the gauge (Minkowski functional)
of the origin in :math:`\\mathrm{conv}\\{w_j\\}` seen from the centroid :math:`\\bar c` of the
:math:`w_j`. The grasp is force closure exactly when :math:`1 - \\gamma > 0`: this is the **margin**,
dimensionless, at most 1 (origin at the centroid), and invariant under any invertible linear map of
wrench space (a change of object frame, a torque scaling).

**The compact dual that is solved.** proxsuite solves the dual of that LP, a problem in the d
wrench-space variables :math:`y` only (the structure Boyd & Wegbreit 2007 exploit):

.. math::

    \\min_{y \\in \\mathbb{R}^d}\\ \\bar c^T y \\quad \\text{s.t.} \\quad (w_j - \\bar c)^T y \\le 1/k,
    \\quad j = 1, \\dots, k,

with :math:`t^\\star = 1/k + \\bar c^T y^\\star`. It always has a solution when the hull is full
dimensional (y = 0 is feasible and the feasible set is bounded), which is checked first: a hull of
lower dimension (rank-deficient grasp, too few wrenches) is never force closure and needs no solve. The
multipliers :math:`z \\ge 0` of the constraints give the internal force,
:math:`\\alpha = z + t^\\star \\mathbf 1` (all entries :math:`\\ge t^\\star`); when :math:`t^\\star < 0`,
:math:`u = -y^\\star / \\|y^\\star\\|` has :math:`w_j^T u > 0` for every j, so no admissible contact
forces produce a wrench with a negative component along u: the external wrench u cannot be resisted.

**Certified verdicts.** Both outcomes are checked after the solve. The internal force is first
projected onto :math:`\\{W\\alpha = 0, \\mathbf 1^T\\alpha = 1\\}` (a correction of the size of the
solver's residuals); closure is then certified when
:math:`\\min_j \\alpha_j > \\|W\\alpha\\| / \\sigma_{\\min}(W)` (then an exact, strictly positive null
vector of W exists next to :math:`\\alpha`); non-closure when :math:`\\min_j w_j^T u > 0`. A grasp that
passes neither, or whose margin is within ``tol`` of 0, lies on the boundary of force closure to
numerical precision and is reported as ``status="boundary"``, not force closure.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .._qp import DEFAULT_SETTINGS, DenseQP, QPSolution, SolverSettings, solve_lp_highs, solve_qp
from .._validation import as_array, check_bool, check_edge_count, check_settings, check_tolerance
from ..core._wrench import condition, condition_dual, conditioning
from ..core.contact import Contact, ContactModel, friction_cone_edges
from ..core.grasp import _check_contacts, grasp_map, planar_grasp_map
from ..errors import InvalidInputError, SolverError

__all__ = [
    "CONES",
    "MARGIN_TOL",
    "RANK_TOL",
    "SOLVERS",
    "ClosureResult",
    "ClosureStatus",
    "force_closure",
    "planar_edges",
    "positively_spans",
    "primitive_wrenches",
]

#: Margin below which a grasp counts as on the boundary of force closure [-].
MARGIN_TOL = 1e-6

#: Relative singular-value threshold under which a wrench set counts as rank deficient [-].
RANK_TOL = 1e-9

#: Cone choices of :func:`force_closure`.
CONES = ("pyramid", "exact")


def planar_edges(rotations: np.ndarray, model: ContactModel, mu: float) -> np.ndarray:
    """Edges of the exact planar friction cone, in contact-frame coordinates, for unit normal force.

    In a planar grasp the in-plane tangent of a contact with inward normal n is
    :math:`t = e_z \\times n`, and the planar Coulomb cone :math:`|f_t| \\le \\mu f_n` has the two
    edges :math:`n \\pm \\mu t`, exactly. Expressed in the contact frame they are
    :math:`e_3 \\pm \\mu R^T t`; a soft finger's moment about an in-plane normal does no planar work
    and gets 0.

    Args:
        rotations: contact-frame rotations, shape (..., 3, 3).
        model: the contact model (all contacts alike).
        mu: Coulomb friction coefficient [-].

    Returns:
        Shape (..., m, 2), the edges as columns (FRICTIONLESS: (..., 1, 1), the normal force).
    """
    shape = rotations.shape[:-2]
    if model is ContactModel.FRICTIONLESS:
        return np.ones((*shape, 1, 1))
    tangent = np.zeros((*shape, model.m))
    tangent[..., :3] = planar_tangents(rotations)
    base = np.zeros((*shape, model.m))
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
            contact.model, contact.mu, cone_edges, contact.torsion_mu, outer=outer
        )
    return planar_edges(contact.oMc.rotation, contact.model, contact.mu)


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
        key = (c.model._value_, c.mu, c.torsion_mu)  # (a str hashes faster than an Enum)
        if key not in built:
            built[key] = contact_edges(c, cone_edges, outer=outer)
        edges.append(built[key])
    return edges


def _wrench_set(
    contacts: list[Contact], cone_edges: int, planar: bool, outer: bool
) -> tuple[np.ndarray, list[np.ndarray]]:
    """Primitive wrenches W (d, k) and the per-contact edge matrices E_i (m_i, k_i)."""
    G = planar_grasp_map(contacts) if planar else grasp_map(contacts)
    edges = contact_edge_list(contacts, cone_edges, planar=planar, outer=outer)
    columns, start = [], 0
    for contact, E in zip(contacts, edges, strict=True):
        columns.append(G[:, start : start + contact.m] @ E)
        start += contact.m
    return np.hstack(columns), edges


def primitive_wrenches(
    contacts: Sequence[Contact],
    *,
    cone_edges: int = 8,
    planar: bool = False,
    outer: bool = False,
) -> np.ndarray:
    """The primitive wrenches :math:`w_{ij} = G_i e_{ij}` of a grasp, one per column.

    Args:
        contacts: the contacts.
        cone_edges: edges k of each friction pyramid (ignored when ``planar``: the planar cone is
            exact, with 2 edges).
        planar: use the planar wrench space :math:`(f_x, f_y, \\tau_z)`.
        outer: use the circumscribed pyramids instead of the inscribed ones.

    Returns:
        Array of shape (6, k) or (3, k) [N, N m] for unit normal force along each edge.
    """
    return _wrench_set(_check_contacts(contacts), cone_edges, planar, outer)[0]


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
        clear = lam[:, 0] > 1e-12 * lam[:, -1]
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
    """Certify a gauge-LP answer, whichever solver gave it (see the module docstring).

    Closure (``margin > tol``): the internal force ``alpha`` is polished onto
    :math:`\\{W\alpha = 0, \\mathbf 1^T\alpha = 1\\}` and certified by
    :math:`\\min_j \alpha_j > \\|W\alpha\\| / \\sigma_{\\min}(W)`. Otherwise the separator
    :math:`u = -y / \\|y\\|` (y: the compact dual's solution, any positive multiple) is certified by
    :math:`\\min_j w_j^T u > 0`. What neither certifies is ``"boundary"``.
    """
    _d, k = W.shape
    if margin > tol and alpha is not None:
        # Polish onto {W a = 0, 1^T a = 1} (a least-norm correction of the size of the solver's
        # residuals), so that the witness balances to rounding; the certificate below still holds.
        A = np.vstack([W, np.ones((1, k))])
        defect = A @ alpha
        defect[-1] -= 1.0
        try:  # the least-norm correction A^T (A A^T)^-1 defect (A has full row rank here)
            alpha = alpha - A.T @ np.linalg.solve(A @ A.T, defect)
        except np.linalg.LinAlgError:  # pragma: no cover - a rank-deficient A is degenerate first
            alpha = alpha - np.linalg.lstsq(A, defect, rcond=None)[0]
        if sigma_min is None:
            sigma_min = float(smallest_singular_values(W[None])[0])
        certificate = float(alpha.min() - np.linalg.norm(W @ alpha) / sigma_min)
        status: ClosureStatus = "force_closure" if certificate > 0.0 else "boundary"
        return GaugeOutcome(
            status, 1.0 - margin, alpha, None, certificate, solver_status, iterations
        )
    norm = float(np.linalg.norm(y))
    u = -y / norm if norm > 0 else np.zeros_like(y)
    certificate = float((W.T @ u).min()) if norm > 0 else -np.inf
    verdict: ClosureStatus = (
        "not_force_closure" if margin < -tol and certificate > 0.0 else "boundary"
    )
    return GaugeOutcome(verdict, 1.0 - margin, None, u, certificate, solver_status, iterations)


def smallest_singular_values(W: np.ndarray) -> np.ndarray:
    """:math:`\\sigma_{\\min}` of each W (B, d, k), k >= d: from the eigenvalues of :math:`WW^T` where
    they are well above rounding, by an SVD elsewhere."""
    lam = np.linalg.eigvalsh(W @ np.swapaxes(W, 1, 2))
    sigma = np.sqrt(np.maximum(lam[:, 0], 0.0))
    doubtful = np.flatnonzero(lam[:, 0] <= 1e-10 * lam[:, -1])
    if len(doubtful):
        sigma[doubtful] = np.linalg.svd(W[doubtful], compute_uv=False)[:, -1]
    return sigma


def kernel_outcomes(W: np.ndarray, tol: float) -> list[GaugeOutcome | None]:
    """The compiled simplex's answers as certified :class:`GaugeOutcome` objects (with witnesses,
    the rules of :func:`certify`), for single calls.

    Returns, per set, its certified outcome, or None where proxsuite has to decide.
    """
    from ._kernels import OK, batch_gauge

    if W.shape[0] == 0:
        return []
    code, beta, y = batch_gauge(np.ascontiguousarray(W))
    sigma_min = smallest_singular_values(W)
    k = W.shape[2]
    out: list[GaugeOutcome | None] = []
    for b in range(W.shape[0]):
        if code[b] != OK:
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


def gauge_outcome(
    W: np.ndarray,
    settings: SolverSettings = DEFAULT_SETTINGS,
    tol: float = MARGIN_TOL,
    rank_tol: float = RANK_TOL,
    solver: str = "kernel",
) -> GaugeOutcome:
    """Decide whether the columns of W (d, k) positively span R^d: rank check, then the gauge LP
    (the compiled simplex, or proxsuite; proxsuite also when the simplex does not certify)."""
    degenerate = degenerate_outcomes(W[None], rank_tol)[0]
    if degenerate is not None:
        return degenerate
    if solver == "kernel":
        outcome = kernel_outcomes(W[None], tol)[0]
        if outcome is not None:
            return outcome
    return interpret_gauge(W, solve_gauge(gauge_problem(W), settings), tol)


def solve_gauge(problem: DenseQP, settings: SolverSettings) -> QPSolution:
    """Solve a gauge LP with proxsuite; if proxsuite does not converge, with HiGHS's simplex.

    The LP always has a solution (see the module docstring), so a proxsuite failure (seen near the
    boundary of force closure, where the LP is degenerate) says nothing about the grasp: HiGHS, an
    exact simplex, then solves it, and the verdict is certified afterwards exactly as for proxsuite.

    Raises:
        SolverError: neither solver solved it (the error is proxsuite's, with HiGHS's status added).
    """
    try:
        return solve_qp(problem, settings)
    except SolverError as error:
        return solve_lp_highs(problem, error)


@dataclass(frozen=True, eq=False)
class ClosureResult:
    """The verdict of :func:`force_closure`.

    Attributes:
        is_force_closure: whether :math:`G(FC) = \\mathbb{R}^d`, certified (see the module docstring).
        margin: :math:`1 - \\gamma` when force closure, in (0, 1]; 0 otherwise [-].
        status: ``"force_closure"``, ``"not_force_closure"`` (the origin is strictly outside the
            hull of the primitive wrenches), ``"boundary"`` (on its boundary to numerical precision),
            ``"degenerate"`` (the hull is not full dimensional) or, with ``cone="exact"``,
            ``"undecided"`` (inner and outer pyramids still disagree at ``max_cone_edges``).
        internal_forces: when force closure, stacked contact forces f (contact coordinates, blocks in
            contact order, total normal force 1 N) with :math:`G f = 0` strictly inside the cones;
            otherwise ``None`` [N, N m].
        unresisted_wrench: when not force closure, a unit external wrench on the object (object frame,
            :math:`[f; \\tau]`, or :math:`(f_x, f_y, \\tau_z)` when planar) that no admissible contact
            forces can balance; ``None`` when force closure or undecided.
        certificate: closure: :math:`\\min_j \\alpha_j - \\|W\\alpha\\| / \\sigma_{\\min}(W) > 0`;
            otherwise :math:`\\min_j w_j^T u` (> 0 for a strict separation, >= 0 up to rounding on the
            boundary).
        gauge: :math:`\\gamma` of the module docstring (< 1 iff force closure; ``inf`` if degenerate).
        solver_status: the deciding solver's status: ``"KERNEL_OPTIMAL"`` (the compiled simplex),
            ``"PROXQP_SOLVED"``, ``"HIGHS_OPTIMAL"`` (proxsuite's fallback), ``"not run"`` (degenerate).
        iterations: proxsuite iterations, summed over all solves (0 for the kernel).
        cone: ``"pyramid"``, ``"exact"`` or ``"planar"`` (the planar cone is always exact).
        cone_edges: edges per friction pyramid of the deciding test (2 in the planar cone).
        wrench_dim: 6, or 3 for a planar grasp.
    """

    is_force_closure: bool
    margin: float
    status: ClosureStatus
    internal_forces: np.ndarray | None
    unresisted_wrench: np.ndarray | None
    certificate: float
    gauge: float
    solver_status: str
    iterations: int
    cone: str
    cone_edges: int
    wrench_dim: int


def _kernel_outcome(
    W: np.ndarray, centre: np.ndarray, scale: np.ndarray | float, tol: float
) -> tuple[GaugeOutcome | None, bool]:
    """One compiled pass (:func:`pingrasp.analysis._kernels.batch_closure`: conditioning, rank screen,
    simplex, certificate checks) for one wrench set W (d, k) as built: its outcome, or None where
    it does not decide, and whether the simplex ran (the rank screen passed)."""
    from ._kernels import BOUNDARY, CLOSURE, NOT_CLOSURE, RANK_DOUBTFUL, batch_closure

    code, margin, certificate, alpha, y = batch_closure(
        W[None], np.reshape(centre, (1, 3)), np.reshape(scale, 1), tol
    )
    verdict, m = int(code[0]), float(margin[0])
    ran = verdict != RANK_DOUBTFUL
    if verdict == CLOSURE:
        return GaugeOutcome(
            "force_closure", 1.0 - m, alpha[0], None, float(certificate[0]), "KERNEL_OPTIMAL", 0
        ), ran
    norm = float(np.linalg.norm(y[0]))
    if verdict not in (NOT_CLOSURE, BOUNDARY) or norm == 0.0:
        return None, ran
    u = condition_dual(-y[0] / norm, centre, scale, W.shape[0] == 3)
    u /= np.linalg.norm(u)
    status: ClosureStatus = "not_force_closure" if verdict == NOT_CLOSURE else "boundary"
    return GaugeOutcome(status, 1.0 - m, None, u, float((W.T @ u).min()), "KERNEL_OPTIMAL", 0), ran


def closure_outcome(
    W: np.ndarray,
    points: np.ndarray,
    planar: bool,
    settings: SolverSettings = DEFAULT_SETTINGS,
    tol: float = MARGIN_TOL,
    solver: str = "kernel",
) -> GaugeOutcome:
    """:func:`gauge_outcome` on the conditioned wrenches (:mod:`pingrasp.core._wrench`: torques about
    the contacts' centroid, scaled by their spread), with the separator mapped back to W's."""
    centre, scale = conditioning(points)
    if solver == "kernel":
        outcome, ran = _kernel_outcome(W, centre, scale, tol)
        if outcome is not None:
            return outcome
        if ran:  # the simplex ran and did not certify: running it again would not either
            solver = "proxsuite"
    outcome = gauge_outcome(condition(W, centre, scale, planar), settings, tol, solver=solver)
    if outcome.separator is None:
        return outcome
    u = condition_dual(outcome.separator, centre, scale, planar)
    u /= np.linalg.norm(u)
    return dataclasses.replace(outcome, separator=u, certificate=float((W.T @ u).min()))


def _closure_with(
    contacts: list[Contact],
    cone_edges: int,
    planar: bool,
    outer: bool,
    settings: SolverSettings,
    tol: float,
    solver: str = "kernel",
) -> tuple[GaugeOutcome, list[np.ndarray]]:
    W, edges = _wrench_set(contacts, cone_edges, planar, outer)
    points = np.array([c.oMc.translation for c in contacts])
    return closure_outcome(W, points, planar, settings, tol, solver), edges


def _result(
    outcome: GaugeOutcome,
    edges: list[np.ndarray],
    *,
    cone: str,
    cone_edges: int,
    wrench_dim: int,
    iterations: int,
    status: ClosureStatus | None = None,
) -> ClosureResult:
    closure = outcome.status == "force_closure" and status is None
    forces = None
    if closure and outcome.alpha is not None:
        blocks, start = [], 0
        for E in edges:
            blocks.append(E @ outcome.alpha[start : start + E.shape[1]])
            start += E.shape[1]
        forces = np.concatenate(blocks)
    return ClosureResult(
        is_force_closure=closure,
        margin=1.0 - outcome.gauge if closure else 0.0,
        status=status or outcome.status,
        internal_forces=forces,
        unresisted_wrench=None if closure or status == "undecided" else outcome.separator,
        certificate=outcome.certificate,
        gauge=outcome.gauge,
        solver_status=outcome.solver_status,
        iterations=iterations,
        cone=cone,
        cone_edges=cone_edges,
        wrench_dim=wrench_dim,
    )


def force_closure(
    contacts: Sequence[Contact],
    *,
    cone_edges: int = 8,
    planar: bool = False,
    cone: str = "pyramid",
    max_cone_edges: int = 256,
    tol: float = MARGIN_TOL,
    settings: SolverSettings = DEFAULT_SETTINGS,
    solver: str = "kernel",
) -> ClosureResult:
    """Whether a grasp is force closure, :math:`G(FC) = \\mathbb{R}^d` (seed eq. 21).

    Implements the positive-span theorem (seed problem 4.3; MLS §5.3-5.4, Prop. 5.3): force closure
    iff the primitive wrenches positively span the wrench space, decided by the gauge LP of the module
    docstring, solved in its compact d-variable dual by proxsuite, and certified afterwards.

    Args:
        contacts: the contacts (any mix of models), frames in the object frame.
        cone_edges: edges k of each friction pyramid (the inscribed pyramid: a conservative verdict
            for the true Coulomb cones).
        planar: decide closure in the planar wrench space :math:`(f_x, f_y, \\tau_z)`: the contacts
            must lie in the object's x-y plane with in-plane normals; the planar Coulomb cone is
            used exactly (2 edges), ``cone_edges`` is then unused.
        cone: ``"pyramid"``: the inscribed pyramid with ``cone_edges`` edges. ``"exact"``: the verdict
            for the true quadratic cones (seed eq. 18): the inscribed pyramid certifies closure, the
            circumscribed one certifies non-closure; k doubles from ``cone_edges`` until one of them
            decides or ``max_cone_edges`` is passed (then ``status="undecided"``).
        max_cone_edges: the refinement limit for ``cone="exact"``.
        tol: margin within which the grasp counts as on the boundary [-].
        settings: proxsuite tolerances and limits.
        solver: ``"kernel"``: the compiled exact simplex (:mod:`pingrasp.analysis._kernels`), certified like
            any answer, with proxsuite where it does not certify; ``"proxsuite"``: proxsuite only
            (the solver of record; the tests check one against the other).

    Returns:
        A :class:`ClosureResult`.

    Raises:
        SolverError: proxsuite did not solve a problem (never reported as "not force closure").
    """
    contacts = _check_contacts(contacts)
    cone_edges = check_edge_count(cone_edges)
    tol = check_tolerance(tol)
    planar = check_bool(planar, "planar")
    settings = check_settings(settings)
    solver = check_solver(solver)
    if cone not in CONES:
        raise InvalidInputError(f"cone must be one of {', '.join(CONES)}, got {cone!r}")
    wrench_dim = 3 if planar else 6
    frictional = any(c.model is not ContactModel.FRICTIONLESS for c in contacts)
    if planar or cone == "pyramid" or not frictional:
        outcome, edges = _closure_with(contacts, cone_edges, planar, False, settings, tol, solver)
        label = "planar" if planar else ("exact" if cone == "exact" else "pyramid")
        return _result(
            outcome,
            edges,
            cone=label,
            cone_edges=2 if planar else cone_edges,
            wrench_dim=wrench_dim,
            iterations=outcome.iterations,
        )
    max_cone_edges = check_edge_count(max_cone_edges, "max_cone_edges")
    iterations, k = 0, cone_edges
    while True:
        inner, edges = _closure_with(contacts, k, False, False, settings, tol, solver)
        iterations += inner.iterations
        if inner.status == "force_closure":
            return _result(
                inner, edges, cone="exact", cone_edges=k, wrench_dim=6, iterations=iterations
            )
        outer, outer_edges = _closure_with(contacts, k, False, True, settings, tol, solver)
        iterations += outer.iterations
        if outer.status != "force_closure":
            return _result(
                outer, outer_edges, cone="exact", cone_edges=k, wrench_dim=6, iterations=iterations
            )
        if 2 * k > max_cone_edges:
            return _result(
                inner,
                edges,
                cone="exact",
                cone_edges=k,
                wrench_dim=6,
                iterations=iterations,
                status="undecided",
            )
        k *= 2


def positively_spans(
    vectors: np.ndarray, *, tol: float = MARGIN_TOL, settings: SolverSettings = DEFAULT_SETTINGS
) -> bool:
    """Whether vectors :math:`v_1, \\dots, v_k` positively span :math:`\\mathbb{R}^n` (seed eq. 24-25).

    That is, every :math:`v \\in \\mathbb{R}^n` is :math:`\\sum_i \\beta_i v_i` with
    :math:`\\beta_i \\ge 0`. Decided like :func:`force_closure` (rank, then the gauge LP). It needs
    :math:`k \\ge n + 1` (seed problem 4.4): fewer vectors have a hull of dimension < n. A positive
    span does not change when a vector is multiplied by a positive number, so the vectors are made
    unit first (zero vectors add nothing and are dropped): the answer is the same at any scale.

    Args:
        vectors: array of shape (k, n), one vector per row.
        tol: margin within which the answer counts as on the boundary (and so ``False``) [-].
        settings: proxsuite tolerances and limits.
    """
    vectors = as_array(vectors, (None, None), "vectors")
    if vectors.shape[0] == 0 or vectors.shape[1] == 0:
        raise InvalidInputError(f"vectors must be a non-empty (k, n) array, got {vectors.shape}")
    tol = check_tolerance(tol)
    settings = check_settings(settings)
    # Max-norm first, so that neither tiny nor huge vectors under- or overflow in the 2-norm.
    largest = np.abs(vectors).max(axis=1)
    vectors = vectors[largest > 0.0] / largest[largest > 0.0, None]
    if vectors.shape[0] == 0:
        return False
    vectors /= np.linalg.norm(vectors, axis=1, keepdims=True)
    return gauge_outcome(vectors.T, settings, tol).status == "force_closure"
