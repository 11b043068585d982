"""The force QP's formulations, solvers and result, shared by :func:`~pingrasp.analysis.forces.optimal_contact_forces` and the batch (internal)."""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .._qp import DenseQP, QPSolution, SolverSettings, solve_qp
from ..core._wrench import condition, condition_dual, conditioning
from ..core.contact import Contact, ContactModel, check_contacts
from ..errors import SolverError
from ..tolerances import CERTIFICATE_TOL
from ._gauge import contact_edge_list, planar_tangents

__all__ = [
    "CERTIFICATE_TOL",
    "FORCE_QP_ITERATIONS",
    "FORCE_SOLVERS",
    "ForceResult",
    "block_diag",
    "block_halfspaces",
    "certificate_problem",
    "certified",
    "cone_halfspaces",
    "daqp_forces",
    "daqp_forces_many",
    "failed_forces",
    "force_problem",
    "forces_result",
    "kernel_certificates",
    "scaled_norms",
    "solve_forces",
]


def cone_halfspaces(
    contact_model: ContactModel,
    mu: float,
    num_edges: int,
    torsion_mu: float = 0.0,
    *,
    tangent: np.ndarray | None = None,
) -> np.ndarray:
    """Unit rows c with :math:`c^T f \\ge 0` describing one contact's inscribed friction cone.

    Built from the cone's parameters, not from its edges, so that it stays exact at :math:`\\mu = 0`:

    - point contact, pyramid with k edges :math:`e_j = [\\mu\\cos\\theta_j, \\mu\\sin\\theta_j, 1]`: the
      facet between :math:`e_j` and :math:`e_{j+1}` has the inward normal
      :math:`(e_j \\times e_{j+1}) / \\mu = [\\sin\\theta_j - \\sin\\theta_{j+1},\\
      \\cos\\theta_{j+1} - \\cos\\theta_j,\\ \\mu \\sin(2\\pi/k)]`;
    - planar cone (``tangent`` t given, in contact coordinates): :math:`\\mu f_3 \\mp t^T f \\ge 0` (the
      out-of-plane force is left free; it does no planar work and is 0 at the optimum);
    - at :math:`\\mu = 0` those rows only force the tangential force to 0, so :math:`f_3 \\ge 0` is
      added (for :math:`\\mu > 0` it is implied);
    - soft finger: those rows and :math:`\\gamma f_3 \\mp f_4 \\ge 0`; frictionless: :math:`f \\ge 0`.

    Args:
        contact_model: the contact model.
        mu: Coulomb friction coefficient [-].
        num_edges: edges k of the pyramid (unused for the planar cone).
        torsion_mu: torsional friction coefficient [m] (soft finger).
        tangent: the planar tangent (3,), for the planar cone; ``None`` for the spatial pyramid.

    Returns:
        Shape (r, m).
    """
    if tangent is None:
        return _spatial_halfspaces(contact_model, float(mu), int(num_edges), float(torsion_mu))
    return _halfspaces(contact_model, mu, num_edges, torsion_mu, tangent)


@functools.lru_cache(maxsize=256)
def _spatial_halfspaces(
    contact_model: ContactModel, mu: float, num_edges: int, torsion_mu: float
) -> np.ndarray:
    rows = _halfspaces(contact_model, mu, num_edges, torsion_mu, None)
    rows.flags.writeable = False  # shared by every caller
    return rows


def _halfspaces(
    contact_model: ContactModel,
    mu: float,
    num_edges: int,
    torsion_mu: float,
    tangent: np.ndarray | None,
) -> np.ndarray:
    if contact_model is ContactModel.FRICTIONLESS:
        return np.ones((1, 1))
    e3 = np.array([0.0, 0.0, 1.0])
    if tangent is None:
        theta = 2.0 * np.pi * np.arange(num_edges) / num_edges
        step = 2.0 * np.pi / num_edges
        rows = np.column_stack(
            [
                np.sin(theta) - np.sin(theta + step),
                np.cos(theta + step) - np.cos(theta),
                np.full(num_edges, mu * np.sin(step)),
            ]
        )
    else:
        rows = np.array([mu * e3 - tangent, mu * e3 + tangent])
    if mu == 0.0:
        rows = np.vstack([rows, e3])
    rows /= np.linalg.norm(rows, axis=1, keepdims=True)
    if contact_model is ContactModel.POINT_FRICTION:
        return rows
    rows = np.hstack([rows, np.zeros((rows.shape[0], 1))])
    torsion = np.array([[0.0, 0.0, torsion_mu, -1.0], [0.0, 0.0, torsion_mu, 1.0]])
    return np.vstack([rows, torsion / np.linalg.norm(torsion, axis=1, keepdims=True)])


@dataclass(frozen=True, eq=False)
class ForceResult:
    """The outcome of :func:`optimal_contact_forces`.

    Attributes:
        feasible: whether contact forces in the (inscribed) cones balance the external wrench.
        forces: the minimum-norm contact forces (contact coordinates, stacked in contact order) when
            feasible; otherwise the admissible forces that come closest to balancing it (closest
            in the conditioned wrench coordinates of :mod:`pingrasp.core._wrench`) [N, N m].
        norm: :math:`\\|f\\|_2` of the stacked forces [N].
        residual: :math:`\\|G f + F_{ext}\\|` [N, N m]: at solver accuracy when feasible; otherwise the
            part of the external wrench that those closest forces leave unbalanced.
        certificate: when infeasible, a unit wrench u with :math:`u^T G f \\ge 0` for every admissible
            f and :math:`u^T F_{ext} > 0`: proof that no admissible f balances :math:`F_{ext}`.
        solver_status: the deciding solver's status (``"DAQP_OPTIMAL"``, ``"PROXQP_SOLVED"``, ...).
        iterations: proxsuite iterations, summed.
        status: ``"feasible"``, ``"infeasible"`` (with a certificate), or, in a batch only,
            ``"failed"``: no solve decided this grasp (``feasible`` is then False and means nothing,
            ``forces`` are NaN, and ``error`` says why).
        error: the solver's message when ``status="failed"``.
    """

    feasible: bool
    forces: np.ndarray
    norm: float
    residual: float
    certificate: np.ndarray | None
    solver_status: str
    iterations: int
    error: str | None = None

    @property
    def status(self) -> Literal["feasible", "infeasible", "failed"]:
        """``"feasible"``, ``"infeasible"`` or ``"failed"``."""
        if self.error is not None:
            return "failed"
        return "feasible" if self.feasible else "infeasible"


def failed_forces(num_forces: int, error: SolverError) -> ForceResult:
    """The :class:`ForceResult` of a batch grasp that no solve decided (NaN forces, the error)."""
    nan = np.full(num_forces, np.nan)
    return ForceResult(False, nan, np.nan, np.nan, None, error.status, error.iterations, str(error))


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


def forces_result(
    G: np.ndarray,
    external_wrench: np.ndarray,
    solution: QPSolution,
    magnitude: float,
    problem: DenseQP,
) -> ForceResult:
    """The feasible :class:`ForceResult` from the force QP ``problem`` (conditioned G and F_ext /
    magnitude) and its solution; the forces are scaled back by ``magnitude``, and the result is
    measured with the original G and wrench."""
    # Polish onto {G_s f = -F_s} by the least-norm correction in the conditioned coordinates (of the
    # size of the solver's residual): the forces then balance to rounding, and the cones hold to
    # that residual's size. (In the original coordinates G can be ill-conditioned far from the
    # object origin, and the correction would be amplified.)
    A, b = np.asarray(problem.A), np.asarray(problem.b)
    x = solution.x - np.linalg.lstsq(A, A @ solution.x - b, rcond=None)[0]
    f = magnitude * x
    residual = _scaled_norm(G @ f + external_wrench)
    return ForceResult(
        True, f, _scaled_norm(f), residual, None, solution.status, solution.iterations
    )


def _scaled_norm(v: np.ndarray) -> float:
    """:math:`\\|v\\|_2` without overflow or underflow of the squares (v of any size)."""
    return math.hypot(*np.ravel(v).tolist())  # scaled internally (exact to about 1 ulp)


def scaled_norms(v: np.ndarray) -> list[float]:
    """Row 2-norms of v (B, n) without overflow or underflow of the squares."""
    largest = np.abs(v).max(axis=1) if v.size else np.zeros(len(v))
    usable = (largest > 0) & np.isfinite(largest)
    safe = np.where(usable, largest, 1.0)
    out = safe * np.linalg.norm(v / safe[:, None], axis=1)
    return np.where(usable, out, largest).tolist()


#: Solvers of the force QP.
FORCE_SOLVERS = ("kernel", "daqp", "proxsuite")


#: The force QP gets this many iterations before the certificate QP is asked whether it is feasible.
FORCE_QP_ITERATIONS = 300


def certified(
    W_s: np.ndarray, F_s: np.ndarray, u_s: np.ndarray, feasibility_tol: float
) -> tuple[np.ndarray, np.ndarray]:
    r"""Which candidate certificates u (..., d) of wrenches F (..., d) that no forces balance hold,
    for primitive wrenches W (..., d, k), all conditioned: ``(holds (...), u / |u|)``.

    A certificate holds when :math:`\|u\|` exceeds ``feasibility_tol`` :math:`\|F\|` (F is
    farther from the cone than the tolerance), every primitive wrench has a component along
    :math:`\hat u` of at least -:data:`CERTIFICATE_TOL` :math:`\|w_j\|`, and
    :math:`F^T \hat u` exceeds the same threshold.
    """
    distance = np.linalg.norm(u_s, axis=-1)
    threshold = feasibility_tol * np.linalg.norm(F_s, axis=-1)
    unit = u_s / np.where(distance > 0.0, distance, 1.0)[..., None]
    slack = np.einsum("...dk,...d->...k", W_s, unit) / np.maximum(
        np.linalg.norm(W_s, axis=-2), 1e-300
    )
    holds = (
        (distance > threshold)
        & (slack.min(axis=-1) >= -CERTIFICATE_TOL)
        & (np.einsum("...d,...d->...", F_s, unit) > threshold)
    )
    return holds, unit


def kernel_certificates(
    G_s: np.ndarray, edges: np.ndarray, F_s: np.ndarray, feasibility_tol: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Infeasibility certificates of many conditioned force problems (G_s (B, d, m), block edges
    (B, m, k), or (m, k) shared by all, F_s (B, d)) by the compiled projection onto the dual cone
    (:func:`pingrasp.analysis._nnls.dual_cone_projections`, the certificate QP's solution):
    ``(holds (B,), unit certificates u_s (B, d), multipliers alpha (B, k), NNLS changes (B,))``;
    where one does not hold, the caller asks the certificate QP of record."""
    from ._nnls import dual_cone_projections

    W_s = G_s @ edges
    changes, alpha = dual_cone_projections(W_s, F_s)
    u_s = F_s + np.einsum("bdk,bk->bd", W_s, alpha)
    holds, unit = certified(W_s, F_s, u_s, feasibility_tol)
    return holds & (changes >= 0), unit, alpha, changes


def block_edges(contacts: Sequence[Contact], cone_edges: int, planar: bool) -> np.ndarray:
    """Block-diagonal edges E (:math:`f = E\alpha`) of the contacts' friction cones."""
    return block_diag(contact_edge_list(contacts, cone_edges, planar=planar))


def block_diag(blocks: Sequence[np.ndarray]) -> np.ndarray:
    """The block-diagonal matrix of 2-D blocks, as ``scipy.linalg.block_diag`` (which the tests
    compare it with). Written out because scipy's takes 40 us for three 8 x 3 blocks here, against
    3 us for these slices (and ``np.kron`` 15 us), and it ran twice in every one-grasp force solve."""
    out = np.zeros((sum(b.shape[0] for b in blocks), sum(b.shape[1] for b in blocks)))
    r = c = 0
    for b in blocks:
        out[r : r + b.shape[0], c : c + b.shape[1]] = b
        r += b.shape[0]
        c += b.shape[1]
    return out


def block_halfspaces(contacts: Sequence[Contact], cone_edges: int, planar: bool) -> np.ndarray:
    """Block-diagonal halfspace matrix C (C f >= 0) of all the contacts' cones."""
    return block_diag(
        [
            cone_halfspaces(
                c.contact_model,
                c.mu,
                cone_edges,
                c.torsion_mu,
                tangent=planar_tangents(c.oMc.rotation) if planar else None,
            )
            for c in check_contacts(contacts)
        ]
    )


#: daqp's exit flag for an optimum.
_DAQP_OPTIMAL = 1


def daqp_forces(G_s: np.ndarray, C: np.ndarray, F_s: np.ndarray) -> QPSolution | None:
    """The minimum-norm force QP (:func:`force_problem`) by daqp; None unless daqp found the optimum.

    daqp (Arnström, Bemporad and Axehill, 2022) is a dual active-set QP solver: for this strictly
    convex QP (H = I) it ends in finitely many active-set changes with an exact KKT point.
    """
    return daqp_forces_many(G_s[None], [C], F_s[None], np.ones(1, dtype=bool))[0]


def daqp_forces_many(
    G_s: np.ndarray, C_all: Sequence[np.ndarray], F_s: np.ndarray, run: np.ndarray
) -> list[QPSolution | None]:
    """:func:`daqp_forces` for every grasp b where ``run[b]`` (G_s (B, d, m), F_s (B, d)), with the
    constant parts (H, the bounds of the cone rows, the senses) built once per distinct cone matrix."""
    import daqp

    num, d, m = G_s.shape
    H, zero = np.eye(m), np.zeros(m)
    cache: dict[int, tuple] = {}
    out: list[QPSolution | None] = [None] * num
    for b in np.flatnonzero(run):
        C = C_all[int(b)]
        if id(C) not in cache:
            rows = C.shape[0]
            sense = np.concatenate([np.full(d, 5, dtype=np.int32), np.zeros(rows, dtype=np.int32)])
            A = np.empty((d + rows, m))
            A[d:] = C
            cache[id(C)] = (A, np.full(d + rows, 1e30), np.zeros(d + rows), sense, rows)
        A, upper, lower, sense, rows = cache[id(C)]
        A[:d] = G_s[b]
        upper[:d] = lower[:d] = -F_s[b]
        x, _, flag, info = daqp.solve(H, zero, A, upper, lower, sense)
        if flag == _DAQP_OPTIMAL and np.all(np.isfinite(x)):
            out[b] = QPSolution(
                np.asarray(x),
                np.zeros(d),
                np.zeros(rows),
                "DAQP_OPTIMAL",
                int(info["iterations"]),
                0.0,
                0.0,
            )
    return out


def solve_forces(
    G: np.ndarray,
    C: np.ndarray,
    edges: np.ndarray | Callable[[], np.ndarray],
    external_wrench: np.ndarray,
    points: np.ndarray,
    planar: bool,
    feasibility_tol: float,
    settings: SolverSettings,
    solver: str = "kernel",
) -> ForceResult:
    r"""Decide and solve one force problem (G, halfspaces C, block edges E, F_ext).

    ``edges`` may be a function that builds E: only the certificate needs it, so a single call
    whose QP solves never builds it.

    With ``solver="kernel"`` the force QP goes first to the compiled least-distance NNLS
    (:func:`pingrasp.analysis._nnls.min_norm_forces_single`), with ``solver="daqp"`` to daqp, a dual
    active-set method (:func:`daqp_forces`); both end in finitely many steps. An optimum is polished
    and returned, and any other outcome (infeasible, a limit) goes on as below, with proxsuite, the
    solver of record.

    G and F_ext are conditioned (:mod:`pingrasp.core._wrench`: torques about the contacts' centroid,
    scaled by their spread) and F_ext is divided by :math:`\|F_{ext}\|_\infty`: the cones are cones,
    so the optimal forces for :math:`\lambda F` are :math:`\lambda f^\star`, and a wrench of 1e300 N
    is solved as one of 1 N, then scaled back. A zero wrench needs no forces.

    The force QP runs first, for at most :data:`FORCE_QP_ITERATIONS` and with proxsuite's
    infeasibility test on. If it does not solve, the certificate QP decides: the wrench is declared
    unbalanceable only when the distance :math:`\|u^\star\|` from :math:`-F_{ext}` to the cone exceeds
    ``feasibility_tol`` :math:`\|F_{ext}\|` (in the normalised problem) and :math:`\hat u` checks
    (:math:`w_j^T \hat u \ge` -:data:`CERTIFICATE_TOL` :math:`\|w_j\|` for every primitive
    wrench); otherwise the force QP runs again with the full budget and no early stop, and its
    failure is a :class:`~pingrasp.errors.SolverError`.
    """
    first = float(np.abs(external_wrench).max())
    if first == 0.0:
        f = np.zeros(G.shape[1])
        return ForceResult(True, f, 0.0, 0.0, None, "not run (zero wrench)", 0)
    centre, scale = conditioning(points)
    # Normalised in the conditioned coordinates, where the solver's tolerances apply (first in the
    # original ones, so that conditioning a wrench of 1e300 cannot overflow).
    F_s = condition(external_wrench / first, centre, scale, planar)
    second = float(np.abs(F_s).max())
    F_s /= second
    magnitude = first * second
    if solver == "kernel":
        from ._nnls import INFEASIBLE as KERNEL_INFEASIBLE
        from ._nnls import SOLVED as KERNEL_OK
        from ._nnls import min_norm_forces_single

        status, x = min_norm_forces_single(G, centre, float(scale), C, F_s)
        if status == KERNEL_INFEASIBLE:
            if callable(edges):
                edges = edges()
            G_s = condition(G, centre, scale, planar)
            holds, unit, alpha, changes = kernel_certificates(
                G_s[None], edges[None], F_s[None], feasibility_tol
            )
            if holds[0]:
                u = condition_dual(unit[0], centre, scale, planar)
                f = magnitude * (edges @ alpha[0])
                return ForceResult(
                    feasible=False,
                    forces=f,
                    norm=_scaled_norm(f),
                    residual=_scaled_norm(G @ f + external_wrench),
                    certificate=u / np.linalg.norm(u),
                    solver_status="KERNEL_CERTIFICATE",
                    iterations=int(changes[0]),
                )
        if status == KERNEL_OK:
            f = magnitude * x
            return ForceResult(
                True,
                f,
                _scaled_norm(f),
                _scaled_norm(G @ f + external_wrench),
                None,
                "KERNEL_OPTIMAL",
                0,
            )
    G_s = condition(G, centre, scale, planar)
    forces_qp = force_problem(G_s, C, F_s)
    if solver == "daqp":
        solution = daqp_forces(G_s, C, F_s)
        if solution is not None:
            return forces_result(G, external_wrench, solution, magnitude, forces_qp)
    short = dataclasses.replace(settings, max_iter=min(settings.max_iter, FORCE_QP_ITERATIONS))
    try:
        return forces_result(G, external_wrench, solve_qp(forces_qp, short), magnitude, forces_qp)
    except SolverError:
        pass
    if callable(edges):
        edges = edges()
    W_s = G_s @ edges
    certificate = solve_qp(certificate_problem(W_s, F_s), settings)
    holds, u_s = certified(W_s, F_s, certificate.x, feasibility_tol)
    if holds:
        u = condition_dual(u_s, centre, scale, planar)
        u /= np.linalg.norm(u)
        alpha = np.maximum(-certificate.z, 0.0)  # lower bounds are active: z <= 0
        f = magnitude * (edges @ alpha)
        return ForceResult(
            feasible=False,
            forces=f,
            norm=_scaled_norm(f),
            residual=_scaled_norm(G @ f + external_wrench),
            certificate=u,
            solver_status=certificate.status,
            iterations=certificate.iterations,
        )
    retry = dataclasses.replace(forces_qp, feasible_by_construction=True)
    return forces_result(G, external_wrench, solve_qp(retry, settings), magnitude, retry)
