"""Force closure and positive span (seed problem 4; MLS §5.3-5.4), posed as proxsuite problems.

:func:`force_closure` decides for the exact friction cones by default
(:mod:`pingrasp.analysis.cones`); what follows is its ``cone="pyramid"`` form, which is also the
exact form's fallback and what :func:`positively_spans` solves.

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

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._qp import DEFAULT_SETTINGS, SolverSettings
from .._validation import as_array, check_bool, check_edge_count, check_settings, check_tolerance
from ..core.contact import Contact, ContactModel, check_contacts
from ..errors import InvalidInputError
from ._gauge import (
    CONES,
    MARGIN_TOL,
    RANK_TOL,
    SOLVERS,
    ClosureStatus,
    GaugeOutcome,
    check_cone,
    check_solver,
    planar_edges,
    wrench_set,
)
from ._ladder import closure_outcome, gauge_outcome
from .cones import exact_closure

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
    return wrench_set(check_contacts(contacts), cone_edges, planar, outer)[0]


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


def _closure_with(
    contacts: list[Contact],
    cone_edges: int,
    planar: bool,
    outer: bool,
    settings: SolverSettings,
    tol: float,
    solver: str = "kernel",
) -> tuple[GaugeOutcome, list[np.ndarray]]:
    W, edges = wrench_set(contacts, cone_edges, planar, outer)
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
    cone: str = "exact",
    cone_edges: int | None = None,
    planar: bool = False,
    max_cone_edges: int = 256,
    tol: float = MARGIN_TOL,
    settings: SolverSettings = DEFAULT_SETTINGS,
    solver: str = "kernel",
) -> ClosureResult:
    """Whether a grasp is force closure, :math:`G(FC) = \\mathbb{R}^d` (seed eq. 21).

    By default for the Coulomb (and soft-finger) cones themselves: the origin is inside the hull of
    the contacts' cone sections (:mod:`pingrasp.analysis.cones`), decided with no tangent axes, so
    turning a contact frame about its normal cannot change the verdict or the margin. With
    ``cone="pyramid"`` it implements the positive-span theorem (seed problem 4.3; MLS §5.3-5.4,
    Prop. 5.3) for the inscribed pyramids: force closure iff the primitive wrenches positively span
    the wrench space, decided by the gauge LP of the module docstring, solved in its compact
    d-variable dual by proxsuite (or the compiled simplex), and certified afterwards.

    Args:
        contacts: the contacts (any mix of models), frames in the object frame.
        cone: ``"exact"`` (the default): the verdict for the true quadratic cones (seed eq. 18),
            with no tangent axes, by the exact-cone gauge of :mod:`pingrasp.analysis.cones` (the
            margin is the exact gauge, the limit of the pyramid margins; ``"boundary"`` within
            ``tol``; ``solver_status="EXACT_CONES"``, ``cone_edges=0``). Where that cannot be
            settled (a flat set of sections), pyramids decide: the inscribed one certifies
            closure, the circumscribed one non-closure, k doubling from 8 up to
            ``max_cone_edges`` (then ``status="undecided"``). ``"pyramid"``: the inscribed
            pyramid with ``cone_edges`` edges (a conservative verdict for the Coulomb cones).
        cone_edges: edges k of each friction pyramid, with ``cone="pyramid"`` only (default 8).
        planar: decide closure in the planar wrench space :math:`(f_x, f_y, \\tau_z)`: the contacts
            must lie in the object's x-y plane with in-plane normals; the planar Coulomb cone is
            used exactly (2 edges), ``cone_edges`` is then unused.
        max_cone_edges: the refinement limit of that fallback.
        tol: margin within which the grasp counts as on the boundary [-].
        settings: proxsuite tolerances and limits.
        solver: ``"kernel"``: the compiled exact simplex (:mod:`pingrasp.analysis._simplex`), certified like
            any answer, with proxsuite where it does not certify; ``"proxsuite"``: proxsuite only
            (the solver of record; the tests check one against the other).

    Returns:
        A :class:`ClosureResult`.

    Raises:
        SolverError: proxsuite did not solve a problem (never reported as "not force closure").
    """
    contacts = check_contacts(contacts)
    tol = check_tolerance(tol)
    planar = check_bool(planar, "planar")
    cone, cone_edges = check_cone(cone, cone_edges, planar)
    settings = check_settings(settings)
    solver = check_solver(solver)
    wrench_dim = 3 if planar else 6
    frictional = any(c.contact_model is not ContactModel.FRICTIONLESS for c in contacts)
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
    outcome, forces, _ = exact_closure(contacts, tol)
    if outcome.status == "degenerate":
        flat, edges = _closure_with(contacts, cone_edges, False, False, settings, tol, solver)
        if flat.status == "degenerate":  # the pyramids span the sections' affine hull
            return _result(flat, edges, cone="exact", cone_edges=0, wrench_dim=6, iterations=0)
    elif outcome.status != "force_closure" or forces is not None:
        return ClosureResult(
            is_force_closure=outcome.status == "force_closure",
            margin=1.0 - outcome.gauge if outcome.status == "force_closure" else 0.0,
            status=outcome.status,
            internal_forces=forces,
            unresisted_wrench=outcome.separator,
            certificate=outcome.certificate,
            gauge=outcome.gauge,
            solver_status=outcome.solver_status,
            iterations=0,
            cone="exact",
            cone_edges=0,
            wrench_dim=6,
        )
    return _refined_closure(contacts, cone_edges, max_cone_edges, settings, tol, solver)


def _refined_closure(
    contacts: list[Contact],
    cone_edges: int,
    max_cone_edges: int,
    settings: SolverSettings,
    tol: float,
    solver: str,
) -> ClosureResult:
    """The exact-cone verdict by pyramids, where the exact polytope could not be built: the
    inscribed pyramid certifies closure, the circumscribed one non-closure, k doubling up to
    ``max_cone_edges`` (then ``"undecided"``)."""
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
