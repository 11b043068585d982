"""The closure ladder (internal): the one decision procedure of force closure, for one wrench set
or a batch of them (one grasp is a batch of one).

Each rung runs only on the sets that the rungs above it leave undecided:

1. **The compiled pass** (``solver="kernel"``, sets conditioned by their contacts):
   :func:`pingrasp.analysis._closure_kernel.batch_closure`, a rank screen, the exact simplex and
   the certificates of its answer, in one pass per set.
2. **The exact rank test** (:func:`~pingrasp.analysis._gauge.degenerate_outcomes`) on the
   conditioned sets that the screen doubts (on every set with ``solver="proxsuite"``):
   ``"degenerate"``.
3. **The simplex alone** (``solver="kernel"``) on the full-rank sets that the compiled pass did
   not run on (the ones its screen doubted), certified by :func:`~pingrasp.analysis._gauge.certify`.
4. **Screens without a number** (only when no witness is asked): a Gilbert separation proves a
   verdict of not force closure, and, with ``margin=False``, alternating projections prove force
   closure. Neither gives the gauge, so single-grasp callers, which report it, skip them.
5. **Proxsuite's gauge LPs**, solved in parallel, HiGHS's simplex where proxsuite fails,
   certified by :func:`~pingrasp.analysis._gauge.interpret_gauge`. A set that neither solves is
   ``"failed"``, with the error kept; the batch goes on.

With ``witnesses=True`` every decided set also gets its :class:`~pingrasp.analysis._gauge.GaugeOutcome`
(internal force or separating wrench and certificate), the separator mapped back to the wrenches'
own coordinates (:mod:`pingrasp.core._wrench`).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, field
from types import ModuleType

import numpy as np

from .._qp import DEFAULT_SETTINGS, SolverSettings, solve_lp_highs, solve_qps
from ..core._wrench import condition, condition_dual, conditioning
from ..errors import SolverError
from ..tolerances import ROUNDING
from ._gauge import (
    MARGIN_TOL,
    ClosureStatus,
    GaugeOutcome,
    degenerate_outcomes,
    gauge_problem,
    interpret_gauge,
    kernel_outcomes,
    smallest_singular_values,
)

__all__ = [
    "SEPARATION_STEPS",
    "Ladder",
    "closure_ladder",
    "closure_outcome",
    "gauge_outcome",
    "interior_certified",
    "separated",
    "statuses",
]

#: Gilbert steps of the separation pre-check (each is one pass over the wrenches).
SEPARATION_STEPS = 24


def statuses(num: int, fill: str) -> np.ndarray:
    """A per-grasp status array (num,) holding ``fill``: an object array whose entries are the
    status strings themselves (8 bytes a grasp, where a fixed-width unicode array took 68: 68 MB
    of a million grasps' scores)."""
    out = np.empty(num, dtype=object)
    out[:] = fill
    return out


@dataclass(frozen=True, eq=False)
class Ladder:
    """What the ladder decided, per set (internal).

    Attributes:
        status: ``ClosureStatus`` strings or ``"failed"`` (B,), an object array.
        margin: :math:`1 - \\gamma` of the force-closure sets, 0 elsewhere, NaN where closure was
            proved without its LP (``margin=False``) or nothing solved (B,) [-].
        outcomes: with ``witnesses=True``, each set's outcome (None where it failed).
        errors: the solver error of each failed set, by index.
        settled_by_rank: sets found degenerate.
        settled_by_certificate: sets settled by the screens of rung 4.
        solved: gauge LPs given to proxsuite.
        failed: sets no solver solved.
        solved_by_kernel: sets the compiled rungs (1 and 3) settled.
    """

    status: np.ndarray
    margin: np.ndarray
    outcomes: list[GaugeOutcome | None] = field(default_factory=list)
    errors: dict[int, SolverError] = field(default_factory=dict)
    settled_by_rank: int = 0
    settled_by_certificate: int = 0
    solved: int = 0
    failed: int = 0
    solved_by_kernel: int = 0


def closure_ladder(
    W: np.ndarray,
    centre: np.ndarray | None,
    scale: np.ndarray | None,
    *,
    planar: bool,
    tol: float,
    settings: SolverSettings,
    solver: str = "kernel",
    margin: bool = True,
    witnesses: bool = False,
) -> Ladder:
    """Decide force closure of wrench sets W (B, d, k) by the rungs of the module docstring.

    Args:
        W: the primitive wrenches of each set as built (torques about the object origin).
        centre: each set's conditioning centre (B, 3) [m] and ``scale`` (B,) [1/m]
            (:func:`pingrasp.core._wrench.conditioning`); both None for sets that are not wrenches
            (any dimension d, used as given, no compiled pass).
        scale: see ``centre``.
        planar: planar wrenches (d = 3).
        tol: closure margin tolerance [-].
        settings: proxsuite's settings.
        solver: ``"kernel"`` (rungs 1 and 3, proxsuite for the rest) or ``"proxsuite"``.
        margin: whether force-closure sets need their margin (else rung 4 may prove them).
        witnesses: build every set's :class:`GaugeOutcome` (and skip rung 4).
    """
    num = W.shape[0]
    wrenches = centre is not None and scale is not None
    if centre is None or scale is None:  # not wrenches: nothing is conditioned
        centre, scale = np.zeros((num, 3)), np.ones(num)
    kernel = _kernel() if solver == "kernel" and wrenches else None
    one = None
    if kernel is not None and num == 1:  # one set (a single call's microseconds): rung 1 on scalars
        one = kernel.closure_single(W[0], centre[0], float(scale[0]), tol)
        code1, margin1, certificate1, alpha1, y1 = one
        name = _kernel_names()[code1]
        if name is not None and (not witnesses or code1 == kernel.CLOSURE or y1 @ y1 > 0.0):
            witness = _kernel_witness(
                W[0], code1, margin1, certificate1, alpha1, y1, centre[0], scale[0], planar
            )
            return Ladder(
                statuses(1, name),
                np.array([margin1 if code1 == kernel.CLOSURE else 0.0]),
                [witness] if witnesses else [],
                solved_by_kernel=1,
            )

    status = statuses(num, "not_force_closure")
    margins = np.zeros(num)
    outcomes: list[GaugeOutcome | None] = [None] * num
    by_kernel = 0
    left = np.ones(num, dtype=bool)
    ran = np.zeros(num, dtype=bool)  # the compiled pass ran its simplex on the set
    doubtful = np.ones(num, dtype=bool)  # sets the rank test must see
    # The sets whose separator is in conditioned coordinates (mapped back at the end).
    conditioned: list[int] = []

    if kernel is not None:
        if one is not None:  # the one set the scalar rung above left
            code, kernel_margin, certificate, alpha, y = (np.array([v]) for v in one)
        else:
            code, kernel_margin, certificate, alpha, y = kernel.batch_closure(W, centre, scale, tol)
        CLOSURE = kernel.CLOSURE
        ran = code != kernel.RANK_DOUBTFUL
        doubtful = ~ran
        names = _kernel_names()[code]  # the verdict of each code, None where it did not decide
        chosen = names.astype(bool)  # None is False, a name True
        if witnesses:  # a verdict without a separator (a zero dual) is left to proxsuite
            chosen &= (code == CLOSURE) | (np.einsum("bd,bd->b", y, y) > 0.0)
        status[chosen] = names[chosen]
        left = ~chosen
        won = code == CLOSURE
        margins[won] = kernel_margin[won]
        by_kernel = int(chosen.sum())
        if witnesses:
            for b in np.flatnonzero(chosen).tolist():
                outcomes[b] = _kernel_witness(
                    W[b],
                    code[b],
                    kernel_margin[b],
                    certificate[b],
                    alpha[b],
                    y[b],
                    centre[b],
                    scale[b],
                    planar,
                )
        if not left.any():  # the common case: nothing left for the rungs above
            return Ladder(
                status, margins, outcomes if witnesses else [], solved_by_kernel=by_kernel
            )

    # The conditioned wrenches, only for the sets still left (np.empty reserves the rest).
    rest = np.flatnonzero(left)
    Wc = np.empty(W.shape)
    if wrenches:
        Wc[rest] = condition(W[rest], centre[rest], scale[rest], planar)
    else:
        Wc[rest] = W[rest]

    # Rung 2: the exact rank test.
    tested = np.flatnonzero(left & doubtful)
    flat = np.zeros(num, dtype=bool)
    for b, outcome in zip(tested.tolist(), degenerate_outcomes(Wc[tested]), strict=True):
        if outcome is not None:
            flat[b] = True
            status[b] = "degenerate"
            outcomes[b] = outcome
            conditioned.append(b)
    left &= ~flat
    settled_by_rank = int(flat.sum())

    # Rung 3: the simplex on the full-rank sets the compiled pass did not run on.
    if solver == "kernel":
        fresh = np.flatnonzero(left & ~ran)
        for b, outcome in zip(fresh.tolist(), kernel_outcomes(Wc[fresh], tol), strict=True):
            if outcome is None:
                continue
            _settle(b, outcome, status, margins)
            outcomes[b] = outcome
            conditioned.append(b)
            left[b] = False
            by_kernel += 1

    candidates = np.flatnonzero(left)
    settled = 0
    # Rung 4: verdicts without their numbers.
    if not witnesses and len(candidates):
        outside = separated(Wc[candidates])
        candidates = candidates[~outside]
        settled += int(outside.sum())
        if not margin and len(candidates):
            inside = interior_certified(Wc[candidates], tol=tol)
            status[candidates[inside]] = "force_closure"
            margins[candidates[inside]] = np.nan
            candidates = candidates[~inside]
            settled += int(inside.sum())

    # Rung 5: proxsuite in parallel, HiGHS where it fails.
    problems = [gauge_problem(Wc[b]) for b in candidates]
    solutions = solve_qps(problems, settings)
    sigma_min = smallest_singular_values(Wc[candidates]) if len(candidates) else np.zeros(0)
    errors: dict[int, SolverError] = {}
    for b, problem, solution, sigma in zip(
        candidates.tolist(), problems, solutions, sigma_min, strict=True
    ):
        if isinstance(solution, SolverError):
            try:
                solution = solve_lp_highs(problem, solution)
            except SolverError as error:
                status[b], margins[b] = "failed", np.nan
                errors[b] = error
                continue
        outcome = interpret_gauge(Wc[b], solution, tol, float(sigma))
        _settle(b, outcome, status, margins)
        outcomes[b] = outcome
        conditioned.append(b)

    if witnesses and wrenches:
        for b in conditioned:
            outcome = outcomes[b]
            if outcome is not None:
                outcomes[b] = _map_back(outcome, W[b], centre[b], scale[b], planar)
    return Ladder(
        status=status,
        margin=margins,
        outcomes=outcomes if witnesses else [],
        errors=errors,
        settled_by_rank=settled_by_rank,
        settled_by_certificate=settled,
        solved=len(candidates),
        failed=len(errors),
        solved_by_kernel=by_kernel,
    )


def closure_outcome(
    W: np.ndarray,
    points: np.ndarray,
    planar: bool,
    settings: SolverSettings = DEFAULT_SETTINGS,
    tol: float = MARGIN_TOL,
    solver: str = "kernel",
) -> GaugeOutcome:
    """The ladder's outcome of one wrench set W (d, k) of contacts at ``points`` (n, 3) [m],
    conditioned by them (:mod:`pingrasp.core._wrench`), its separator in W's coordinates.

    Raises:
        SolverError: neither proxsuite nor HiGHS solved its gauge LP.
    """
    centre, scale = conditioning(points)
    ladder = closure_ladder(
        W[None],
        centre[None],
        np.reshape(scale, (1,)),
        planar=planar,
        tol=tol,
        settings=settings,
        solver=solver,
        witnesses=True,
    )
    return _only(ladder)


def gauge_outcome(
    W: np.ndarray, settings: SolverSettings = DEFAULT_SETTINGS, tol: float = MARGIN_TOL
) -> GaugeOutcome:
    """The ladder's outcome of vectors W (d, k) of any dimension d, used as given (no
    conditioning, no compiled pass): whether they positively span R^d.

    Raises:
        SolverError: neither proxsuite nor HiGHS solved its gauge LP.
    """
    ladder = closure_ladder(
        W[None], None, None, planar=False, tol=tol, settings=settings, witnesses=True
    )
    return _only(ladder)


def _only(ladder: Ladder) -> GaugeOutcome:
    outcome = ladder.outcomes[0]
    if outcome is None:  # the one set failed: every rung that decides gives an outcome
        raise ladder.errors[0]
    return outcome


@functools.cache
def _kernel() -> ModuleType:
    """The compiled pass's module, imported when first used (numba loads with it)."""
    from . import _closure_kernel

    return _closure_kernel


@functools.cache
def _kernel_names() -> np.ndarray:
    """The verdict of each code of the compiled pass (None where it does not decide)."""
    k = _kernel()
    names = np.empty(
        1 + max(k.BOUNDARY, k.CLOSURE, k.NOT_CLOSURE, k.RANK_DOUBTFUL, k.UNDECIDED), dtype=object
    )
    names[k.CLOSURE] = "force_closure"
    names[k.NOT_CLOSURE] = "not_force_closure"
    names[k.BOUNDARY] = "boundary"
    return names


def _kernel_witness(
    W: np.ndarray,
    code: int,
    margin: float,
    certificate: float,
    alpha: np.ndarray,
    y: np.ndarray,
    centre: np.ndarray,
    scale: float,
    planar: bool,
) -> GaugeOutcome:
    """The outcome of a set the compiled pass settled: its polished internal force, or its
    separator -y/|y| mapped back to W's coordinates (and certified there)."""
    kernel = _kernel()
    if code == kernel.CLOSURE:
        return GaugeOutcome(
            "force_closure", 1.0 - margin, alpha, None, float(certificate), "KERNEL_OPTIMAL", 0
        )
    u = condition_dual(-y / float(np.linalg.norm(y)), centre, scale, planar)
    u /= np.linalg.norm(u)
    status: ClosureStatus = "not_force_closure" if code == kernel.NOT_CLOSURE else "boundary"
    return GaugeOutcome(status, 1.0 - margin, None, u, float((W.T @ u).min()), "KERNEL_OPTIMAL", 0)


def _settle(b: int, outcome: GaugeOutcome, status: np.ndarray, margins: np.ndarray) -> None:
    status[b] = outcome.status
    if outcome.status == "force_closure":
        margins[b] = 1.0 - outcome.gauge


def _map_back(
    outcome: GaugeOutcome, W: np.ndarray, centre: np.ndarray, scale: float, planar: bool
) -> GaugeOutcome:
    """The outcome with its separator in W's own coordinates, certified there."""
    if outcome.separator is None:
        return outcome
    u = condition_dual(outcome.separator, centre, scale, planar)
    u /= np.linalg.norm(u)
    return dataclasses.replace(outcome, separator=u, certificate=float((W.T @ u).min()))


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
        proven |= lowest > ROUNDING * scale * np.linalg.norm(x, axis=1)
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
