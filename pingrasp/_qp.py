"""The proxsuite layer: dense QPs are built as plain data, then solved here, one or many at once.

A problem is :class:`DenseQP`, in proxsuite's form

.. math::

    \\min_x \\tfrac12 x^T H x + g^T x \\quad \\text{s.t.} \\quad A x = b, \\quad l \\le C x \\le u,

and proxsuite's sign convention for the multipliers holds throughout pingrasp:
:math:`H x + g + A^T y + C^T z = 0`, with :math:`z_i \\ge 0` where the upper bound :math:`u_i` is
active and :math:`z_i \\le 0` where the lower bound :math:`l_i` is.

Every solve checks proxsuite's status: anything but ``PROXQP_SOLVED`` raises
:class:`~pingrasp.errors.SolverError`, so a solver failure is never read as a property of the grasp.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import InvalidInputError, InvalidTypeError, SolverError
from .tolerances import QP_EPS, QP_INFEASIBILITY_EPS

__all__ = [
    "DEFAULT_SETTINGS",
    "DenseQP",
    "QPSolution",
    "SolverSettings",
    "solve_lp_highs",
    "solve_qp",
    "solve_qps",
]


@dataclass(frozen=True)
class SolverSettings:
    """Tolerances and limits passed to proxsuite, explicitly, for every solve.

    Attributes:
        eps_abs: absolute tolerance on the primal and dual residuals (infinity norm).
        eps_rel: relative tolerance, on the residuals scaled by the size of the problem data.
        max_iter: iteration limit; reaching it raises :class:`~pingrasp.errors.SolverError`.
        num_threads: threads for batches of QPs (``proxqp.dense.solve_in_parallel``).
    """

    eps_abs: float = QP_EPS
    eps_rel: float = QP_EPS
    max_iter: int = 10_000
    num_threads: int = 2

    def __post_init__(self) -> None:
        for name in ("eps_abs", "eps_rel"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InvalidTypeError(f"SolverSettings.{name}", "a number", value)
            if not (np.isfinite(value) and value >= 0):
                raise InvalidInputError(f"SolverSettings.{name} must be a finite number >= 0")
        if self.eps_abs == 0 and self.eps_rel == 0:
            raise InvalidInputError("SolverSettings needs eps_abs > 0 or eps_rel > 0")
        for name in ("max_iter", "num_threads"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise InvalidTypeError(f"SolverSettings.{name}", "an integer", value)
            if value < 1:
                raise InvalidInputError(f"SolverSettings.{name} must be an integer >= 1")


DEFAULT_SETTINGS = SolverSettings()

# proxsuite's infeasibility tests (default threshold 1e-4) misfire on the small, feasible LPs of
# pingrasp (seen: PROXQP_PRIMAL_INFEASIBLE on a bounded, feasible gauge LP). Every problem built here
# is feasible by construction, so the tests are made strict enough never to fire on them.
_INFEASIBILITY_EPS = QP_INFEASIBILITY_EPS


@dataclass(frozen=True, eq=False)
class DenseQP:
    """A dense QP as plain arrays (any of ``A, b`` and ``C, l, u`` may be ``None``).

    Attributes:
        name: what the problem is, for error messages.
    """

    H: np.ndarray | None
    g: np.ndarray
    A: np.ndarray | None = None
    b: np.ndarray | None = None
    C: np.ndarray | None = None
    l: np.ndarray | None = None  # noqa: E741
    u: np.ndarray | None = None
    name: str = "QP"
    #: False for a problem that may be infeasible: proxsuite's own infeasibility test then runs
    #: (at its default thresholds) and stops the solve early with PROXQP_PRIMAL_INFEASIBLE.
    feasible_by_construction: bool = True
    #: Run proxsuite's Ruiz equilibration at init (costly for tiny problems; a problem that is
    #: already well scaled turns it off).
    precondition: bool = True

    @property
    def dims(self) -> tuple[int, int, int]:
        """(number of variables, of equalities, of inequalities)."""
        n_eq = 0 if self.A is None else self.A.shape[0]
        n_in = 0 if self.C is None else self.C.shape[0]
        return self.g.shape[0], n_eq, n_in

    def arrays(self) -> dict:
        return {
            "H": self.H,
            "g": self.g,
            "A": self.A,
            "b": self.b,
            "C": self.C,
            "l": self.l,
            "u": self.u,
        }


@dataclass(frozen=True, eq=False)
class QPSolution:
    """A solved QP: primal ``x``, multipliers ``y`` (equalities) and ``z`` (inequalities)."""

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    status: str
    iterations: int
    primal_residual: float
    dual_residual: float


def _configure(qp: Any, settings: SolverSettings, problem: DenseQP) -> None:
    s = qp.settings
    s.eps_abs = settings.eps_abs
    s.eps_rel = settings.eps_rel
    s.max_iter = settings.max_iter
    if problem.feasible_by_construction:
        s.eps_primal_inf = _INFEASIBILITY_EPS
        s.eps_dual_inf = _INFEASIBILITY_EPS
    s.verbose = False


def _init(qp: Any, problem: DenseQP) -> None:
    qp.init(
        problem.H,
        problem.g,
        problem.A,
        problem.b,
        problem.C,
        problem.l,
        problem.u,
        compute_preconditioner=problem.precondition,
    )


def _outcome(qp: Any, problem: DenseQP) -> QPSolution | SolverError:
    from proxsuite import proxqp

    info = qp.results.info
    status = info.status.name
    if info.status != proxqp.PROXQP_SOLVED:
        return SolverError(
            problem.name,
            status,
            info.iter_ext,
            info.pri_res,
            info.dua_res,
            data=problem.arrays(),
            inner_iterations=info.iter,
        )
    return QPSolution(
        x=np.array(qp.results.x),
        y=np.array(qp.results.y),
        z=np.array(qp.results.z),
        status=status,
        iterations=int(info.iter_ext),
        primal_residual=float(info.pri_res),
        dual_residual=float(info.dua_res),
    )


def solve_qp(problem: DenseQP, settings: SolverSettings = DEFAULT_SETTINGS) -> QPSolution:
    """Solve one QP with proxsuite's dense ProxQP (PrimalLDLT backend, cold start).

    Raises:
        SolverError: proxsuite did not report ``PROXQP_SOLVED``.
    """
    from proxsuite import proxqp

    n, n_eq, n_in = problem.dims
    qp = proxqp.dense.QP(
        n, n_eq, n_in, False, proxqp.dense.HessianType.Dense, proxqp.dense.DenseBackend.PrimalLDLT
    )
    _configure(qp, settings, problem)
    _init(qp, problem)
    qp.solve()
    outcome = _outcome(qp, problem)
    if isinstance(outcome, SolverError):
        raise outcome
    return outcome


def solve_qps(
    problems: Sequence[DenseQP], settings: SolverSettings = DEFAULT_SETTINGS
) -> list[QPSolution | SolverError]:
    """Solve many QPs at once with ``proxqp.dense.solve_in_parallel`` on ``settings.num_threads``.

    Returns:
        For each problem, its solution, or the :class:`~pingrasp.errors.SolverError` that says why
        it did not solve (returned, not raised, so that one failure does not lose the others).
    """
    from proxsuite import proxqp

    if not problems:
        return []
    batch = proxqp.dense.BatchQP()
    for problem in problems:
        qp = batch.init_qp_in_place(*problem.dims)
        _configure(qp, settings, problem)
        _init(qp, problem)
    proxqp.dense.solve_in_parallel(batch, num_threads=settings.num_threads)
    return [_outcome(batch.get(i), problem) for i, problem in enumerate(problems)]


def solve_lp_highs(problem: DenseQP, failure: SolverError | None = None) -> QPSolution:
    """Solve an LP (``H`` zero or ``None``; ``A x = b``, ``C x <= u``, ``l = -inf``) with HiGHS.

    HiGHS (through ``scipy.optimize.linprog``) runs an exact simplex: it ends in finitely many
    pivots. Its multipliers are returned in proxsuite's convention (:math:`g + A^T y + C^T z = 0`,
    :math:`z \\ge 0` on active upper bounds), so callers read them as they read proxsuite's.

    Args:
        problem: the LP.
        failure: the proxsuite error that led here, re-raised (with HiGHS's status) if HiGHS fails too.

    Raises:
        SolverError: HiGHS did not find an optimum.
    """
    from scipy.optimize import linprog

    if problem.H is not None and np.any(problem.H):
        raise InvalidInputError(f"{problem.name} is a QP, not an LP; HiGHS is used for LPs only")
    if problem.C is not None and problem.l is not None and np.isfinite(problem.l).any():
        raise InvalidInputError(f"{problem.name} has lower bounds on C x; not supported here")
    n = problem.g.shape[0]
    result = linprog(
        problem.g,
        A_ub=problem.C,
        b_ub=problem.u,
        A_eq=problem.A,
        b_eq=problem.b,
        bounds=[(None, None)] * n,
        method="highs",
    )
    if result.status != 0:
        error = failure or SolverError(problem.name, "not run", 0, np.nan, np.nan)
        error.add_note(f"HiGHS did not solve it either: {result.message}")
        error.fallback_status = f"HIGHS_{result.status}"
        raise error
    y = -np.asarray(result.eqlin.marginals) if problem.A is not None else np.zeros(0)
    z = -np.asarray(result.ineqlin.marginals) if problem.C is not None else np.zeros(0)
    return QPSolution(
        x=np.asarray(result.x, dtype=np.float64),
        y=y,
        z=z,
        status="HIGHS_OPTIMAL",
        iterations=int(result.nit),
        primal_residual=0.0,
        dual_residual=0.0,
    )
