"""Scoring many candidate grasps at once: closure, margin and epsilon; optimal forces in batches.

The batch functions give the same verdicts and numbers as the one-grasp functions
(:func:`~pingrasp.force_closure`, :func:`~pingrasp.ferrari_canny`,
:func:`~pingrasp.optimal_contact_forces`). For the exact friction cones (``score_grasps``'s
default) the compiled pyramid kernel screens the batch and the grasps it leaves take the
one-grasp functions (:func:`_exact_chunk`). With ``cone="pyramid"``, and for the forces, they are
much faster because

1. the grasp maps and primitive wrenches of all grasps are built with array operations;
2. grasps whose wrench hull is not full dimensional are settled by one batched rank test;
3. with ``solver="kernel"`` (the default) every other grasp goes to the compiled exact simplex
   (:mod:`pingrasp.analysis._closure_kernel`), certified in one vectorised pass;
4. what the kernel leaves, or everything with ``solver="proxsuite"``: grasps that are clearly not
   force closure are settled by a certificate (a few vectorised Gilbert steps towards the point of
   the hull nearest the origin give a candidate u, and :math:`\\min_j w_j^T u > 0`, checked
   exactly, proves the origin is outside the hull), and the rest get the gauge LP of
   :mod:`pingrasp.analysis.closure`, solved together by proxsuite's ``solve_in_parallel`` (HiGHS where
   proxsuite fails);
5. epsilon is measured only for the grasps that are force closure, all at once by the compiled
   expanding polytope (:mod:`pingrasp.analysis._epa`; qhull for any it declines);
6. the grasps go through in chunks of :data:`CHUNK_SIZE`, serially or on an executor.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields
from types import SimpleNamespace
from typing import TYPE_CHECKING, Any, overload

import numpy as np
import numpy.typing as npt

from .._processes import Executor, chunk_slices, map_jobs
from .._qp import DEFAULT_SETTINGS, SolverSettings, solve_qps
from .._validation import (
    MAX_FRICTION,
    as_array,
    as_float_array,
    check_bool,
    check_edge_count,
    check_friction,
    check_int,
    check_settings,
    check_tolerance,
)
from ..core._wrench import condition, condition_dual, conditioning
from ..core.contact import Contact, ContactModel, friction_cone_edges
from ..core.grasp import batch_contact_rotations, batch_grasp_map, torque_rows
from ..core.grasp_batch import GraspBatch, refuse_given_twice, split_per_grasp
from ..core.scaling import TORQUE_SCALE_RULE, torque_scales
from ..errors import (
    InvalidFrictionError,
    InvalidInputError,
    ShapeError,
    SolverError,
    UnknownOptionError,
)
from ..tolerances import FEASIBILITY_TOL
from ._force_qp import (
    block_diag,
    daqp_forces_many,
    failed_forces,
    force_problem,
    kernel_certificates,
    scaled_norms,
    solve_forces,
)
from ._gauge import (
    DEFAULT_CONE_EDGES,
    check_cone,
    check_solver,
    planar_tangents,
)
from ._hull import batch_hull_epsilon, check_hull_size
from ._ladder import closure_ladder, statuses
from .closure import MARGIN_TOL, force_closure, planar_edges
from .cones import (
    EXACT_TOL,
    check_rel_gap,
    cone_tables,
    exact_epsilon,
    ray_bound,
    section_centres,
)
from .conventions import CONVENTIONS, ObjectExtent, peer_epsilon
from .forces import FORCE_SOLVERS, ForceResult, cone_halfspaces
from .quality import NORMS

if TYPE_CHECKING:
    import pandas

__all__ = [
    "CHUNK_SIZE",
    "STATUSES",
    "STATUS_REASONS",
    "BatchForces",
    "Executor",
    "GraspScores",
    "batch_optimal_contact_forces",
    "batch_primitive_wrenches",
    "score_grasps",
]


def batch_primitive_wrenches(
    points: npt.ArrayLike,
    inward_normals: npt.ArrayLike,
    *,
    mu: float | np.ndarray,
    contact_model: ContactModel | str = ContactModel.POINT_FRICTION,
    cone_edges: int = 8,
    torsion_mu: float = 0.0,
    planar: bool = False,
    x_axes: npt.ArrayLike | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Grasp maps (B, d, n m) and primitive wrenches (B, d, n k) of many grasps of one contact model.

    ``mu`` is one coefficient [-] for all grasps, or one per grasp (B,). Equal, grasp by grasp, to
    :func:`~pingrasp.grasp_map` and
    :func:`~pingrasp.analysis.closure.primitive_wrenches` of the contacts
    ``Contact.from_point_normal(points[b, i], inward_normals[b, i], model, mu, torsion_mu,
    x_axis=x_axes[b, i])``.
    """
    contact_model = ContactModel.parse(contact_model)
    torsion_mu = check_friction(torsion_mu, "torsion_mu")
    cone_edges = check_edge_count(cone_edges)
    planar = check_bool(planar, "planar")
    G = batch_grasp_map(points, inward_normals, contact_model, planar=planar, x_axes=x_axes)
    num, d, _ = G.shape
    n, m = np.asarray(points).shape[1], contact_model.m
    per_grasp = np.ndim(mu) != 0
    if per_grasp:  # one mu per grasp (robust quality): the edges are affine in mu
        mus = as_float_array(mu, "mu")
        if mus.shape != (num,):
            raise ShapeError("mu", f"a number or ({num},) (one per grasp)", mus.shape)
        for value in mus[~(np.isfinite(mus) & (mus >= 0) & (mus <= MAX_FRICTION))][:1]:
            raise InvalidFrictionError("mu", float(value))
    else:
        value = check_friction(mu, "mu")
    blocks = G.reshape(num, d, n, m)
    if not planar:
        if not per_grasp:
            E = friction_cone_edges(contact_model, value, cone_edges, torsion_mu)
            return G, (blocks @ E).reshape(num, d, n * E.shape[1])
        E0 = friction_cone_edges(contact_model, 0.0, cone_edges, torsion_mu)
        E1 = friction_cone_edges(contact_model, 1.0, cone_edges, torsion_mu) - E0
        W = blocks @ E0 + mus[:, None, None, None] * (blocks @ E1)
        return G, W.reshape(num, d, n * E0.shape[1])
    rotations = batch_contact_rotations(np.asarray(inward_normals, dtype=np.float64), x_axes)
    if per_grasp:
        E0 = planar_edges(rotations, contact_model, 0.0)
        E = E0 + mus[:, None, None, None] * (planar_edges(rotations, contact_model, 1.0) - E0)
    else:
        E = planar_edges(rotations, contact_model, value)
    return G, np.einsum("bdnm,bnmk->bdnk", blocks, E).reshape(num, d, n * E.shape[-1])


#: Per-grasp statuses of :class:`GraspScores`.
STATUSES = (
    "force_closure",
    "not_force_closure",
    "boundary",
    "degenerate",
    "undecided",
    "failed",
)

#: What each status means, as the outputs of ``pingrasp score`` say it.
STATUS_REASONS = {
    "force_closure": "the contact forces resist every wrench (an internal force strictly inside "
    "the cones, certified)",
    "not_force_closure": "some wrench cannot be resisted (a separating wrench, certified)",
    "boundary": "the origin is on the boundary of the wrench hull to rounding: neither verdict "
    "certifies",
    "degenerate": "the primitive wrenches span less than the wrench space (too few contacts, or "
    "aligned ones)",
    "undecided": "the exact cones' sections are flat and the inscribed and circumscribed pyramids "
    "still disagree at max_cone_edges",
    "failed": "no solver solved the closure problem (proxsuite and HiGHS, or the exact cones')",
}


def _freeze(result: object) -> None:
    """Give a result read-only views of its arrays, as the result itself is frozen: an edit by one
    reader cannot reach another. Views, not copies (no memory), and never the arrays it was built
    with made read-only (they may be the caller's)."""
    for name, value in vars(result).items():
        if isinstance(value, np.ndarray):
            view = value.view()
            view.setflags(write=False)
            object.__setattr__(result, name, view)


@dataclass(frozen=True, eq=False)
class GraspScores:
    r"""Scores of a batch of grasps, one entry per grasp (read-only arrays).

    Attributes:
        is_force_closure: the verdicts, as :func:`~pingrasp.force_closure` gives them (B,).
        margin: the closure margins :math:`1 - \gamma`, 0 when not force closure, NaN where not
            computed (``margin=False`` and certified force closure, or ``status="failed"``) (B,) [-].
        epsilon: Ferrari-Canny epsilon, 0 when not force closure, NaN if not asked for or failed
            (B,) [N].
        torque_scale: the torque scale each epsilon was measured at (B,) [1/m]
            (:mod:`pingrasp.core.scaling`).
        status: per grasp, one of :data:`STATUSES`: as :class:`~pingrasp.ClosureResult.status`, or
            ``"failed"`` when neither proxsuite nor HiGHS solved its LP (its verdict is then
            ``False`` and means nothing; the other grasps are unaffected) (B,), an array of
            the status strings (dtype object: ``scores.status == "failed"`` compares them).
        settled_by_rank: grasps settled by the rank check (no solve).
        settled_by_certificate: grasps settled by a separation or interior certificate (no solve;
            with ``cone="exact"``, by the pyramid screen of :func:`_exact_chunk`).
        solved: grasps that went to proxsuite (with ``cone="exact"``: to the exact closure).
        failed: grasps whose LP no solver solved.
        solved_by_kernel: grasps decided by the compiled simplex (``solver="kernel"``).
    """

    is_force_closure: np.ndarray
    margin: np.ndarray
    epsilon: np.ndarray
    status: np.ndarray
    torque_scale: np.ndarray
    settled_by_rank: int
    settled_by_certificate: int
    solved: int
    failed: int
    solved_by_kernel: int = 0

    def __post_init__(self) -> None:
        _freeze(self)

    def to_dataframe(self, ids: Sequence[object] | None = None) -> pandas.DataFrame:
        """The per-grasp scores as a pandas DataFrame (optional: ``pip install "pingrasp[data]"``),
        one row per grasp, indexed by ``ids`` (e.g. a grasp file's) or by position."""
        try:
            import pandas as pd
        except ImportError as exc:  # pragma: no cover - the test extra installs pandas
            raise InvalidInputError(
                'to_dataframe needs pandas: pip install "pingrasp[data]"'
            ) from exc
        num = len(self.is_force_closure)
        if ids is not None and len(ids) != num:
            raise ShapeError("ids", f"({num},) (one per grasp)", (len(ids),))
        return pd.DataFrame(
            {
                "force_closure": self.is_force_closure,
                "status": self.status.astype(str),
                "epsilon": self.epsilon,
                "torque_scale": self.torque_scale,
                "margin": self.margin,
            },
            index=pd.Index(list(range(num)) if ids is None else list(ids), name="id"),
        )


def _score_chunk(
    points: np.ndarray,
    inward_normals: np.ndarray,
    *,
    mu: float | np.ndarray,
    contact_model: ContactModel | str = ContactModel.POINT_FRICTION,
    cone: str = "exact",
    cone_edges: int | None = None,
    torque_scale: float | np.ndarray | str = TORQUE_SCALE_RULE,
    object_radius: float | None = None,
    torsion_mu: float = 0.0,
    planar: bool = False,
    norm: str = "L1",
    margin: bool = True,
    epsilon: bool = True,
    tol: float = MARGIN_TOL,
    settings: SolverSettings = DEFAULT_SETTINGS,
    x_axes: np.ndarray | None = None,
    solver: str = "kernel",
    rel_gap: float = EXACT_TOL,
) -> GraspScores:
    """Closure, margin and epsilon of many grasps of one contact model.

    Args:
        points: contact points in the object frame, shape (B, n, 3) [m].
        inward_normals: unit inward normals, shape (B, n, 3) [-].
        mu: Coulomb friction coefficient [-], or one per grasp (B,).
        contact_model: the contact model of every contact.
        cone: ``"exact"`` (the default): closure, margin and epsilon for the Coulomb (and
            soft-finger) cones themselves, as :func:`~pingrasp.force_closure` and
            :func:`~pingrasp.ferrari_canny` give them (:func:`_exact_chunk`); ``"pyramid"``: for
            the inscribed pyramids, all in compiled batch kernels (the fastest).
        cone_edges: edges of each friction pyramid, with ``cone="pyramid"`` only (default 8).
        torque_scale: multiplies the torque rows for epsilon: a number [1/m], one per grasp (B,)
            [1/m], or ``"object"`` (:mod:`pingrasp.core.scaling`); the values used are
            ``GraspScores.torque_scale``.
        object_radius: the object's bounding-sphere radius about its origin [m], for ``"object"``.
        torsion_mu: torsional friction coefficient [m] (soft fingers).
        planar: planar wrench space and exact planar cones.
        norm: epsilon's norm, ``"L1"`` or ``"Linf"``.
        margin: compute the margin of every force-closure grasp (one gauge LP each). With False,
            grasps whose closure an interior certificate proves get no LP and a NaN margin: the
            fastest screening of candidates.
        epsilon: compute epsilon (the compiled expanding polytope, for the force-closure grasps
            only).
        tol: closure margin tolerance, in (0, 1) [-].
        settings: proxsuite tolerances, limits and threads.
        x_axes: optional x-axis hints of the contact frames, shape (B, n, 3) (see
            :func:`~pingrasp.contact_frame`); give them (e.g. rotated with the object) when the
            pyramids must turn with the object.
        solver: ``"kernel"`` (the compiled exact simplex, every answer certified, proxsuite for the
            rest; margins then always computed) or ``"proxsuite"`` (certificates, then proxsuite's
            ``solve_in_parallel``, HiGHS where proxsuite fails).
        rel_gap: with ``cone="exact"``, the exact epsilon's bracket, as in
            :func:`~pingrasp.ferrari_canny`.

    Returns:
        A :class:`GraspScores`. A grasp whose gauge LP neither proxsuite nor HiGHS solves gets
        ``status="failed"``; it never raises for the whole batch.
    """
    if norm not in NORMS:
        raise InvalidInputError(f"norm must be one of {', '.join(NORMS)}, got {norm!r}")
    tol = check_tolerance(tol)
    margin = check_bool(margin, "margin")
    epsilon = check_bool(epsilon, "epsilon")
    settings = check_settings(settings)
    solver = check_solver(solver)
    planar = check_bool(planar, "planar")
    cone, cone_edges = check_cone(cone, cone_edges, planar)
    rel_gap = check_rel_gap(rel_gap)
    contact_model = ContactModel.parse(contact_model)
    if cone == "exact" and not planar and contact_model is not ContactModel.FRICTIONLESS:
        return _exact_chunk(
            points,
            inward_normals,
            mu=mu,
            contact_model=contact_model,
            torque_scale=torque_scale,
            object_radius=object_radius,
            torsion_mu=torsion_mu,
            norm=norm,
            margin=margin,
            epsilon=epsilon,
            tol=tol,
            settings=settings,
            solver=solver,
            rel_gap=rel_gap,
        )
    _, raw = batch_primitive_wrenches(
        points,
        inward_normals,
        mu=mu,
        contact_model=contact_model,
        cone_edges=cone_edges,
        torsion_mu=torsion_mu,
        planar=planar,
        x_axes=x_axes,
    )
    points = np.asarray(points, dtype=np.float64)
    num, n = points.shape[:2]
    scales = torque_scales(torque_scale, points, object_radius=object_radius)
    if epsilon:
        check_hull_size([raw.shape[2] // max(n, 1)] * n, norm)
    # Closure is decided on conditioned wrenches by the one ladder of the one-grasp functions;
    # epsilon is measured on the wrenches scaled by the caller's torque_scale.
    centre, scale = conditioning(points)
    ladder = closure_ladder(
        raw,
        centre,
        scale,
        planar=planar,
        tol=tol,
        settings=settings,
        solver=solver,
        margin=margin,
    )
    status = ladder.status
    closure = status == "force_closure"
    margins = ladder.margin
    eps = np.zeros(num) if epsilon else np.full(num, np.nan)
    eps[status == "failed"] = np.nan
    if epsilon and closure.any():
        won = np.flatnonzero(closure)
        scaled = raw[won]  # (m, d, k), a copy
        scaled[:, torque_rows(planar)] *= scales[won][:, None, None]
        eps[won] = batch_hull_epsilon(scaled.transpose(0, 2, 1), groups=n if norm == "Linf" else 0)
    return GraspScores(
        is_force_closure=closure,
        margin=margins,
        epsilon=eps,
        status=status,
        torque_scale=scales,
        settled_by_rank=ladder.settled_by_rank,
        settled_by_certificate=ladder.settled_by_certificate,
        solved=ladder.solved,
        failed=ladder.failed,
        solved_by_kernel=ladder.solved_by_kernel,
    )


def _exact_chunk(
    points: npt.ArrayLike,
    inward_normals: npt.ArrayLike,
    *,
    mu: float | np.ndarray,
    contact_model: ContactModel,
    torque_scale: float | np.ndarray | str,
    object_radius: float | None,
    torsion_mu: float,
    norm: str,
    margin: bool,
    epsilon: bool,
    tol: float,
    settings: SolverSettings,
    solver: str,
    rel_gap: float,
) -> GraspScores:
    """:func:`_score_chunk` for the exact cones: each grasp's numbers are the one-grasp functions'.

    The inscribed 8-edge pyramids screen the batch first, in the compiled kernel
    (:func:`pingrasp.analysis._closure_kernel.batch_closure`), since their wrench set lies inside
    the exact one, with the same centre :math:`\bar c`:

    * pyramid force closure certifies exact force closure (with ``margin=False`` no more is done:
      the margin is NaN, as for pyramids);
    * a pyramid separator :math:`-u` (:math:`u^T w_j < 0` for every primitive wrench) whose exact
      supports are all negative, :math:`\\max_i h_i(u) < 0` in closed form, bounds the exact ray
      parameter, :math:`t^\\star \\le t_{high} = 1 + \\max_i h_i(u) / (-\\bar c^T u)`
      (:func:`~pingrasp.analysis.cones.ray_bound`, the ridge bracket's bound); where
      :math:`1 - 1/t_{high} < -` ``tol`` the grasp is not force closure, as
      :func:`~pingrasp.force_closure` would certify it.

    Every other grasp takes :func:`~pingrasp.force_closure` (``cone="exact"``), and the
    force-closure ones :func:`~pingrasp.analysis.cones.exact_epsilon`, so that the batch and the
    one-grasp functions agree to the bit. A grasp whose solver fails gets ``status="failed"``.
    """
    from ._closure_kernel import CLOSURE, NOT_CLOSURE, batch_closure

    _, raw = batch_primitive_wrenches(
        points,
        inward_normals,
        mu=mu,
        contact_model=contact_model,
        cone_edges=DEFAULT_CONE_EDGES,
        torsion_mu=torsion_mu,
    )
    points = np.asarray(points, dtype=np.float64)
    normals = np.asarray(inward_normals, dtype=np.float64)  # unit to 1e-6, checked above
    unit = normals / np.linalg.norm(normals, axis=-1, keepdims=True)
    num, n = points.shape[:2]
    scales = torque_scales(torque_scale, points, object_radius=object_radius)
    mus = np.broadcast_to(np.asarray(mu, dtype=np.float64), (num,))
    centre, scale = conditioning(points)
    code, _, _, _, y = batch_closure(raw, centre, scale, tol)

    # The closed-form bound of the pyramid separators, in the kernel's conditioned coordinates:
    # the exact ridge bracket's (pingrasp.analysis.cones.ray_bound) on every grasp at once.
    tables = cone_tables(points, unit, mus, contact_model, torsion_mu, centre, scale)
    middle = section_centres(tables).sum(axis=1) / n
    u = y / np.maximum(np.linalg.norm(y, axis=1, keepdims=True), np.finfo(float).tiny)
    t_high = ray_bound(tables, middle, u)
    with np.errstate(divide="ignore"):
        separated = (code == NOT_CLOSURE) & (t_high < 1.0) & (1.0 - 1.0 / t_high < -tol)

    closure = code == CLOSURE
    margins = np.where(closure, np.nan, 0.0)
    eps = np.zeros(num) if epsilon else np.full(num, np.nan)
    status = statuses(num, "not_force_closure")
    status[closure] = "force_closure"
    to_solve = np.flatnonzero(~separated & ~closure | (closure & margin))
    failed = 0
    built: dict[int, list[Contact]] = {}

    def grasp(b: int) -> list[Contact]:
        """Grasp b's contacts, built once for its closure and its epsilon."""
        if b not in built:
            built[b] = [
                Contact.from_point_normal(
                    points[b, i], normals[b, i], contact_model, mus[b], torsion_mu
                )
                for i in range(n)
            ]
        return built[b]

    for b in to_solve.tolist():
        try:
            result = force_closure(grasp(b), tol=tol, settings=settings, solver=solver)
        except SolverError:
            closure[b], status[b], margins[b], eps[b] = False, "failed", np.nan, np.nan
            failed += 1
            continue
        closure[b] = result.is_force_closure
        margins[b] = result.margin if result.is_force_closure else 0.0
        status[b] = result.status
    for b in np.flatnonzero(closure).tolist() if epsilon else []:
        try:
            eps[b] = exact_epsilon(grasp(b), norm, float(scales[b]), rel_gap).low
        except SolverError:
            status[b], eps[b] = "failed", np.nan
            failed += 1
    return GraspScores(
        is_force_closure=closure,
        margin=margins,
        epsilon=eps,
        status=status,
        torque_scale=scales,
        settled_by_rank=0,
        settled_by_certificate=num - len(to_solve),
        solved=len(to_solve),
        failed=failed,
    )


@dataclass(frozen=True, eq=False)
class BatchForces(Sequence[ForceResult]):
    r"""The optimal contact forces of a batch of grasps, as arrays; also a sequence of
    :class:`~pingrasp.analysis.forces.ForceResult` (``forces[b]`` builds grasp b's on demand).
    Its arrays are read-only.

    Attributes:
        feasible: whether forces in the cones balance each grasp's wrench (B,).
        forces: the minimum-norm forces (as :class:`~pingrasp.analysis.forces.ForceResult`), NaN rows where
            ``status="failed"`` (B, m) [N, N m].
        norm: their 2-norms (B,) [N].
        residual: :math:`\|G f + F_{ext}\|` (B,) [N, N m].
        certificate: the infeasibility certificates, NaN rows where there is none (B, d).
        solver_status: the deciding solver's status per grasp (B,) (``"KERNEL_OPTIMAL"``, ...).
        iterations: that solver's iterations (NNLS passive-set changes for the kernel) (B,).
        error: the solver's message where ``status="failed"``, else None (B,).
        sizes: the force components of each grasp (B,) where the grasps differ (a
            :class:`~pingrasp.GraspBatch` of several contact counts): grasp b's forces are then
            ``forces[b, :sizes[b]]``, NaN beyond; None when every grasp has m.
    """

    feasible: np.ndarray
    forces: np.ndarray
    norm: np.ndarray
    residual: np.ndarray
    certificate: np.ndarray
    solver_status: np.ndarray
    iterations: np.ndarray
    error: np.ndarray
    sizes: np.ndarray | None = None

    def __post_init__(self) -> None:
        _freeze(self)

    @property
    def status(self) -> np.ndarray:
        """``"feasible"``, ``"infeasible"`` or ``"failed"`` per grasp (B,)."""
        out = np.where(self.feasible, "feasible", "infeasible").astype(object)
        out[self.error != None] = "failed"  # noqa: E711 - elementwise on an object array
        return out

    def __len__(self) -> int:
        return len(self.feasible)

    @overload
    def __getitem__(self, index: int) -> ForceResult: ...

    @overload
    def __getitem__(self, index: slice) -> list[ForceResult]: ...

    def __getitem__(self, index: int | slice) -> ForceResult | list[ForceResult]:
        if isinstance(index, slice):
            return [self[b] for b in range(len(self))[index]]
        b = range(len(self))[index]  # IndexError past the end; negative indices count back
        certificate = self.certificate[b]
        width = self.forces.shape[1] if self.sizes is None else int(self.sizes[b])
        return ForceResult(
            feasible=bool(self.feasible[b]),
            forces=self.forces[b, :width].copy(),
            norm=float(self.norm[b]),
            residual=float(self.residual[b]),
            certificate=None if np.isnan(certificate).any() else certificate.copy(),
            solver_status=str(self.solver_status[b]),
            iterations=int(self.iterations[b]),
            error=self.error[b],
        )

    @staticmethod
    def concatenate(parts: Sequence[BatchForces]) -> BatchForces:
        """One batch from consecutive chunks (of one force size)."""
        columns = [f.name for f in fields(BatchForces) if f.name != "sizes"]
        return BatchForces(
            **{name: np.concatenate([getattr(p, name) for p in parts]) for name in columns}
        )


def _empty_forces(num: int, m: int, d: int) -> SimpleNamespace:
    """The columns of a :class:`BatchForces`, to be filled by a chunk and then frozen
    (``BatchForces(**vars(columns))``)."""
    return SimpleNamespace(
        feasible=np.zeros(num, dtype=bool),
        forces=np.full((num, m), np.nan),
        norm=np.full(num, np.nan),
        residual=np.full(num, np.nan),
        certificate=np.full((num, d), np.nan),
        solver_status=np.full(num, "", dtype=object),
        iterations=np.zeros(num, dtype=np.int64),
        error=np.full(num, None, dtype=object),
    )


def _forces_chunk(
    points: np.ndarray,
    inward_normals: np.ndarray,
    external_wrenches: np.ndarray,
    *,
    mu: float,
    contact_model: ContactModel | str = ContactModel.POINT_FRICTION,
    cone_edges: int = 8,
    torsion_mu: float = 0.0,
    planar: bool = False,
    feasibility_tol: float = FEASIBILITY_TOL,
    settings: SolverSettings = DEFAULT_SETTINGS,
    x_axes: np.ndarray | None = None,
    solver: str = "kernel",
) -> BatchForces:
    """:func:`~pingrasp.optimal_contact_forces` for many grasps.

    Args:
        points: contact points, shape (B, n, 3) [m].
        inward_normals: unit inward normals, shape (B, n, 3) [-].
        external_wrenches: one external wrench per grasp, shape (B, 6) (or (B, 3) planar), or one
            wrench for all, shape (6,) [N, N m].
        mu, model, cone_edges, torsion_mu, planar, x_axes: as in :func:`score_grasps`.
        feasibility_tol: as in :func:`~pingrasp.optimal_contact_forces` [-].
        settings: proxsuite tolerances, limits and threads.
        solver: ``"kernel"`` (the compiled least-distance NNLS of :mod:`pingrasp.analysis._nnls`, all
            grasps at once), ``"daqp"`` (one active-set solve per grasp) or ``"proxsuite"``
            (``solve_in_parallel``); whichever it is, proxsuite decides what the first pass leaves.

    Returns:
        A :class:`BatchForces`. Grasps whose force QP the first pass does not solve (no forces
        exist, or a solver limit) are decided one by one as in the one-grasp function; one that no
        solve decides gets ``status="failed"`` (and NaN forces), without sinking the batch.
    """
    from ._nnls import INFEASIBLE, SOLVED, batch_min_norm_forces

    contact_model = ContactModel.parse(contact_model)
    feasibility_tol = check_tolerance(feasibility_tol, "feasibility_tol")
    settings = check_settings(settings)
    if solver not in FORCE_SOLVERS:
        raise InvalidInputError(f"solver must be one of {', '.join(FORCE_SOLVERS)}, got {solver!r}")
    mu = check_friction(mu, "mu")
    torsion_mu = check_friction(torsion_mu, "torsion_mu")
    cone_edges = check_edge_count(cone_edges)
    planar = check_bool(planar, "planar")
    G = batch_grasp_map(points, inward_normals, contact_model, planar=planar, x_axes=x_axes)
    num, d, m = G.shape
    wrenches = as_array(
        external_wrenches, (None,) * np.ndim(external_wrenches), "external_wrenches"
    )
    if wrenches.shape == (d,):
        wrenches = np.broadcast_to(wrenches, (num, d))
    if wrenches.shape != (num, d):
        raise ShapeError("external_wrenches", f"({d},) or ({num}, {d})", wrenches.shape)
    points = np.asarray(points, dtype=np.float64)
    n = points.shape[1]
    C_all, E_all = _batch_cones(
        inward_normals, x_axes, contact_model, mu, cone_edges, torsion_mu, planar, n
    )
    centre, scale = conditioning(points)
    # Normalised as in the one-grasp function: in the original, then the conditioned coordinates.
    first = np.abs(wrenches).max(axis=1) if num else np.zeros(0)
    F_s = condition(wrenches / np.where(first > 0, first, 1.0)[:, None], centre, scale, planar)
    second = np.abs(F_s).max(axis=1) if num else np.zeros(0)
    F_s /= np.where(second > 0, second, 1.0)[:, None]
    magnitude = first * second
    out = _empty_forces(num, m, d)
    run = magnitude > 0
    x = np.zeros((num, m))
    certified = np.zeros(num, dtype=bool)
    if solver == "kernel":
        distinct = np.stack(C_all[:1] if not planar else C_all) if num else np.zeros((0, 0, m))
        which = np.zeros(num, dtype=np.int64) if not planar else np.arange(num)
        kernel_status, x = batch_min_norm_forces(G, centre, scale, distinct, which, F_s)
        done = run & (kernel_status == SOLVED)
        out.solver_status[done] = "KERNEL_OPTIMAL"
        # Where no forces exist, the certificate too comes from a compiled NNLS (the certificate
        # QP's solution, by Moreau's decomposition); what it cannot certify goes on below.
        certified = _kernel_infeasible(
            out,
            run & (kernel_status == INFEASIBLE),
            G,
            E_all,
            F_s,
            centre,
            scale,
            planar,
            magnitude,
            wrenches,
            feasibility_tol,
        )
    else:
        G_s = condition(G, centre, scale, planar)
        if solver == "daqp":
            xs = daqp_forces_many(G_s, C_all, F_s, run)
        else:
            problems = [force_problem(G_s[b], C_all[b], F_s[b]) for b in range(num)]
            xs = [
                s if not isinstance(s, SolverError) else None for s in solve_qps(problems, settings)
            ]
        done = run & np.array([s is not None for s in xs], dtype=bool)
        for index in np.flatnonzero(done).tolist():
            solution = xs[index]
            x[index] = solution.x  # type: ignore[union-attr]
            out.solver_status[index] = solution.status  # type: ignore[union-attr]
            out.iterations[index] = solution.iterations  # type: ignore[union-attr]
    if done.any():
        xd = x[done]
        if solver != "kernel":  # (the kernel's forces are G_s's least-norm solution plus a
            # null-space part: they balance to rounding already)
            # Polish every solved grasp at once onto {G_s x = -F_s} (least-norm, as
            # forces_result does one by one).
            A, rhs = G_s[done], -F_s[done]
            defect = np.einsum("bij,bj->bi", A, xd) - rhs
            gram = A @ np.swapaxes(A, 1, 2)
            xd = xd - np.einsum("bji,bj->bi", A, _solve_sym(gram, defect))
        # Measured with the original G and wrench.
        f = magnitude[done, None] * xd
        residual = np.einsum("bij,bj->bi", G[done], f) + wrenches[done]
        out.forces[done] = f
        out.norm[done] = scaled_norms(f)
        out.residual[done] = scaled_norms(residual)
        out.feasible[done] = True
    for index in np.flatnonzero(~done & ~certified).tolist():
        # Infeasible, hard or a zero wrench: decided alone, with the certificate QP, as the
        # one-grasp function does.
        try:
            result = solve_forces(
                G[index],
                C_all[index],
                E_all[index],
                wrenches[index],
                points[index],
                planar,
                feasibility_tol,
                settings,
                "proxsuite",
            )
        except SolverError as error:
            result = failed_forces(m, error)
        _store(out, index, result)
    return BatchForces(**vars(out))


def _kernel_infeasible(
    out: SimpleNamespace,
    which: np.ndarray,
    G: np.ndarray,
    E_all: list[np.ndarray],
    F_s: np.ndarray,
    centre: np.ndarray,
    scale: np.ndarray,
    planar: bool,
    magnitude: np.ndarray,
    wrenches: np.ndarray,
    feasibility_tol: float,
) -> np.ndarray:
    """Certify the grasps ``which`` (B,) whose forces the kernel found do not exist, all at once
    (:func:`~pingrasp.analysis._force_qp.kernel_certificates`), into ``out``: returns the mask of
    those certified."""
    done = np.zeros(len(which), dtype=bool)
    index = np.flatnonzero(which)
    if not len(index):
        return done
    G_s = condition(G[index], centre[index], scale[index], planar)
    # Spatial grasps share one edge matrix (_batch_cones): broadcast it instead of stacking B
    # copies (3.7 MB for 300 eight-contact grasps, a third of the certificates' time).
    edges = E_all[0] if not planar else np.stack([E_all[b] for b in index])
    holds, unit, alpha, changes = kernel_certificates(G_s, edges, F_s[index], feasibility_tol)
    index, unit, alpha, changes = index[holds], unit[holds], alpha[holds], changes[holds]
    u = condition_dual(unit, centre[index], scale[index], planar)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    if planar:
        f = magnitude[index, None] * np.einsum("bmk,bk->bm", edges[holds], alpha)
    else:
        f = magnitude[index, None] * np.einsum("mk,bk->bm", edges, alpha)
    out.forces[index] = f
    out.norm[index] = scaled_norms(f)
    out.residual[index] = scaled_norms(np.einsum("bij,bj->bi", G[index], f) + wrenches[index])
    out.certificate[index] = u
    out.solver_status[index] = "KERNEL_CERTIFICATE"
    out.iterations[index] = changes
    done[index] = True
    return done


def _store(out: SimpleNamespace, b: int, result: ForceResult) -> None:
    out.feasible[b] = result.feasible
    out.forces[b] = result.forces
    out.norm[b] = result.norm
    out.residual[b] = result.residual
    if result.certificate is not None:
        out.certificate[b] = result.certificate
    out.solver_status[b] = result.solver_status
    out.iterations[b] = result.iterations
    out.error[b] = result.error


def _solve_sym(gram: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Least-squares solutions of gram_b z = rhs_b (gram may be singular: a rank-deficient grasp)."""
    try:
        return np.linalg.solve(gram, rhs[..., None])[..., 0]
    except np.linalg.LinAlgError:
        return np.array(
            [np.linalg.lstsq(g, r, rcond=None)[0] for g, r in zip(gram, rhs, strict=True)]
        )


def _batch_cones(
    inward_normals: np.ndarray,
    x_axes: np.ndarray | None,
    contact_model: ContactModel,
    mu: float,
    cone_edges: int,
    torsion_mu: float,
    planar: bool,
    n: int,
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Block-diagonal cone halfspaces C and edges E of each grasp (frames of batch_grasp_map)."""
    num = np.asarray(inward_normals).shape[0]
    if not planar:
        pyramid = friction_cone_edges(contact_model, mu, cone_edges, torsion_mu)
        C = block_diag([cone_halfspaces(contact_model, mu, cone_edges, torsion_mu)] * n)
        return [C] * num, [block_diag([pyramid] * n)] * num
    rotations = batch_contact_rotations(inward_normals, x_axes)
    E = planar_edges(rotations, contact_model, mu)
    tangents = planar_tangents(rotations)
    halfspaces: list[np.ndarray] = []
    edges: list[np.ndarray] = []
    for b in range(num):
        halfspaces.append(
            block_diag(
                [
                    cone_halfspaces(
                        contact_model, mu, cone_edges, torsion_mu, tangent=tangents[b, i]
                    )
                    for i in range(n)
                ]
            )
        )
        edges.append(block_diag([E[b, i] for i in range(n)]))
    return halfspaces, edges


#: Grasps per chunk of the batch functions: their temporaries (wrenches, SVDs, tableaus) are
#: allocated per chunk, so memory beyond the inputs and outputs stays bounded whatever B is.
CHUNK_SIZE = 4096


def _refuse_unknown(name: str, unknown: dict, function: Callable[..., object]) -> None:
    """A keyword that ``function`` does not take is an error naming the nearest one it does."""
    import inspect

    parameters = inspect.signature(function).parameters
    valid = {k for k, p in parameters.items() if p.kind is p.KEYWORD_ONLY}
    for key in unknown:
        raise UnknownOptionError(name, key, valid)


def _split(
    points: npt.ArrayLike,
    inward_normals: npt.ArrayLike | None,
    x_axes: npt.ArrayLike | None,
    chunk_size: int,
) -> tuple[list[tuple[Any, ...]], list[slice]]:
    points = as_array(points, (None, None, 3), "points")
    normals = as_array(inward_normals, (None, None, 3), "inward_normals")
    if normals.shape != points.shape:
        raise ShapeError("inward_normals", f"{points.shape} (the shape of points)", normals.shape)
    if x_axes is not None:
        x_axes = as_array(x_axes, points.shape, "x_axes")
    chunk_size = check_int(chunk_size, "chunk_size", 1, 10_000_000)
    parts = chunk_slices(points.shape[0], chunk_size)
    return [(points[p], normals[p], None if x_axes is None else x_axes[p]) for p in parts], parts


def score_grasps(
    points: npt.ArrayLike | GraspBatch,
    inward_normals: npt.ArrayLike | None = None,
    *,
    mu: float | npt.ArrayLike | None = None,
    contact_model: ContactModel | str | None = None,
    cone: str = "exact",
    cone_edges: int | None = None,
    torque_scale: float | npt.ArrayLike | str = TORQUE_SCALE_RULE,
    object_radius: float | None = None,
    torsion_mu: float | None = None,
    planar: bool = False,
    norm: str = "L1",
    margin: bool = True,
    epsilon: bool = True,
    tol: float = MARGIN_TOL,
    settings: SolverSettings = DEFAULT_SETTINGS,
    x_axes: npt.ArrayLike | None = None,
    solver: str = "kernel",
    convention: str = "pingrasp",
    extent: ObjectExtent | None = None,
    soft_finger_radius: float | None = None,
    rel_gap: float = EXACT_TOL,
    executor: Executor | None = None,
    chunk_size: int = CHUNK_SIZE,
    **unknown: object,
) -> GraspScores:
    """Closure, margin and epsilon of many grasps of one contact model, in bounded memory.

    The grasps are scored in chunks of ``chunk_size`` (serially, or on ``executor``); each chunk is
    a pure function of its arrays, so the scores are the same, bit for bit, however they are run.

    Args:
        points: contact points in the object frame, shape (B, n, 3) [m]; or a
            :class:`~pingrasp.GraspBatch` of grasps of any contact counts, which brings its own
            normals, mu, model, torsion_mu and x axes (those arguments are then not given), and
            whose scores come back in its order.
        inward_normals: unit inward normals, shape (B, n, 3) [-].
        mu: Coulomb friction coefficient [-], or one per grasp (B,) (required).
        contact_model: the contact model (point contacts with friction by default).
        torsion_mu: torsional friction of soft fingers [m] (0 by default).
        cone, cone_edges, torque_scale, object_radius: as in :func:`_score_chunk`, which
            scores each chunk (and so are ``planar``, ``norm``, ``margin``, ``epsilon``, ``tol``,
            ``settings``, ``x_axes``, ``solver`` and ``rel_gap``). The default ``cone="exact"`` gives the Coulomb cones' numbers of
            :func:`~pingrasp.force_closure` and :func:`~pingrasp.ferrari_canny` (about 2-15 ms
            a force-closure grasp, ``benchmarks/bench_cones.py``); ``cone="pyramid"`` runs
            everything in the compiled batch kernels (tens of microseconds a grasp), for the
            inscribed pyramids.
        convention: ``"pingrasp"``, or a peer's epsilon (with ``extent``, ``soft_finger_radius``:
            :mod:`pingrasp.analysis.conventions`).
        executor: None (serial), a ``concurrent.futures.Executor`` (e.g. a ``ProcessPoolExecutor``
            that spawns: one that forks is refused, see :mod:`pingrasp._processes`) or a Dask
            ``distributed.Client``, to score the chunks in parallel.
        chunk_size: grasps per chunk.
        **unknown: refused (:class:`~pingrasp.errors.UnknownOptionError`, naming the nearest
            valid keyword): a misspelt option is never dropped.

    Returns:
        A :class:`GraspScores`.
    """
    _refuse_unknown("score_grasps", unknown, score_grasps)
    shared: dict[str, Any] = {
        "cone": cone,
        "cone_edges": cone_edges,
        "object_radius": object_radius,
        "planar": planar,
        "norm": norm,
        "margin": margin,
        "epsilon": epsilon,
        "tol": tol,
        "settings": settings,
        "solver": solver,
        "convention": convention,
        "extent": extent,
        "soft_finger_radius": soft_finger_radius,
        "rel_gap": rel_gap,
    }
    if isinstance(points, GraspBatch):
        refuse_given_twice(
            "score_grasps",
            inward_normals=inward_normals,
            mu=mu,
            contact_model=contact_model,
            torsion_mu=torsion_mu,
            x_axes=x_axes,
        )
        shared.update(executor=executor, chunk_size=chunk_size)
        return _score_batch(points, torque_scale, shared)
    options: dict[str, Any] = {
        **shared,
        "contact_model": ContactModel.POINT_FRICTION if contact_model is None else contact_model,
        "torque_scale": torque_scale,
        "torsion_mu": 0.0 if torsion_mu is None else torsion_mu,
        "x_axes": x_axes,
    }
    if mu is not None:
        options["mu"] = mu
    x_axes = options.pop("x_axes", None)
    convention = options.pop("convention", "pingrasp")
    peer_options = {
        k: value for k in ("extent", "soft_finger_radius") if (value := options.pop(k)) is not None
    }
    if convention != "pingrasp":
        return _peer_scores(
            points, inward_normals, convention, options, peer_options, executor, chunk_size, x_axes
        )
    points = as_array(points, (None, None, 3), "points")
    jobs, parts = _split(points, inward_normals, x_axes, chunk_size)
    # One scale per grasp, resolved once for the whole batch, then chunked with the grasps.
    scales = torque_scales(
        options.pop("torque_scale", TORQUE_SCALE_RULE),
        points,
        object_radius=options.pop("object_radius", None),
    )
    if "mu" not in options:
        raise InvalidInputError("score_grasps needs mu, the friction coefficient [-]")
    friction: Any = options.pop("mu")
    if np.ndim(friction) != 0:  # one per grasp: chunked with the grasps
        friction = as_float_array(friction, "mu")
        if friction.shape != (points.shape[0],):
            raise ShapeError(
                "mu", f"a number or ({points.shape[0]},) (one per grasp)", friction.shape
            )
    mus = [friction[p] for p in parts] if np.ndim(friction) != 0 else [friction] * len(parts)
    jobs = [(*job, scales[p], m) for job, p, m in zip(jobs, parts, mus, strict=True)]
    if len(jobs) == 1 and executor is None:
        return _score_job(*jobs[0], **options)
    results = map_jobs(_score_job, jobs, options, executor)
    return GraspScores(
        is_force_closure=np.concatenate([p.is_force_closure for p in results]),
        margin=np.concatenate([p.margin for p in results]),
        epsilon=np.concatenate([p.epsilon for p in results]),
        status=np.concatenate([p.status for p in results]),
        torque_scale=np.concatenate([p.torque_scale for p in results]),
        settled_by_rank=sum(p.settled_by_rank for p in results),
        settled_by_certificate=sum(p.settled_by_certificate for p in results),
        solved=sum(p.solved for p in results),
        failed=sum(p.failed for p in results),
        solved_by_kernel=sum(p.solved_by_kernel for p in results),
    )


def _score_batch(batch: GraspBatch, torque_scale: object, options: dict[str, Any]) -> GraspScores:
    """score_grasps of a GraspBatch: each group of one contact count in one call, the scores put
    back in the batch's order."""
    scale_of = split_per_grasp(torque_scale, batch, "torque_scale")
    num = len(batch)
    columns: dict[str, np.ndarray] = {
        "is_force_closure": np.zeros(num, dtype=bool),
        "margin": np.full(num, np.nan),
        "epsilon": np.full(num, np.nan),
        "status": statuses(num, "failed"),
        "torque_scale": np.full(num, np.nan),
    }
    counters = dict.fromkeys(
        ("settled_by_rank", "settled_by_certificate", "solved", "failed", "solved_by_kernel"), 0
    )
    for group in batch.groups:
        part = score_grasps(
            group.points,
            group.inward_normals,
            mu=group.one_mu,
            contact_model=batch.contact_model,
            torsion_mu=batch.torsion_mu,
            x_axes=group.x_axes,
            torque_scale=scale_of(group.index),
            **options,
        )
        for name, column in columns.items():
            column[group.index] = getattr(part, name)
        for name in counters:
            counters[name] += getattr(part, name)
    return GraspScores(
        is_force_closure=columns["is_force_closure"],
        margin=columns["margin"],
        epsilon=columns["epsilon"],
        status=columns["status"],
        torque_scale=columns["torque_scale"],
        settled_by_rank=counters["settled_by_rank"],
        settled_by_certificate=counters["settled_by_certificate"],
        solved=counters["solved"],
        failed=counters["failed"],
        solved_by_kernel=counters["solved_by_kernel"],
    )


def _peer_scores(
    points: npt.ArrayLike,
    normals: npt.ArrayLike | None,
    convention: str,
    options: dict[str, Any],
    peer_options: dict[str, Any],
    executor: Executor | None,
    chunk_size: int,
    x_axes: npt.ArrayLike | None,
) -> GraspScores:
    """score_grasps with a peer's epsilon (:mod:`pingrasp.analysis.conventions`): pingrasp's verdicts and
    margins, and each grasp's epsilon as that tool computes it (one qhull per grasp)."""
    if convention not in CONVENTIONS:
        raise InvalidInputError(
            f"convention must be one of {', '.join(CONVENTIONS)}, got {convention!r}"
        )
    mu = options.get("mu")
    if mu is None:
        raise InvalidInputError("score_grasps needs mu, the friction coefficient [-]")
    if np.ndim(mu) != 0 or options.get("planar") or options.get("norm", "L1") != "L1":
        raise InvalidInputError(f"the {convention} convention is the spatial L1 epsilon, one mu")
    if ContactModel.parse(options.get("contact_model", ContactModel.POINT_FRICTION)) is not (
        ContactModel.POINT_FRICTION
    ):
        raise InvalidInputError(f"the {convention} convention takes point contacts with friction")
    scale = options.pop("torque_scale", None)
    scale = None if isinstance(scale, str) else scale
    options["epsilon"] = False
    # The peer's pyramids have cone_edges edges (8 by default); pingrasp's verdicts are for the
    # cone asked for (the exact cones by default, which take no edge count).
    edges = DEFAULT_CONE_EDGES if options["cone_edges"] is None else options["cone_edges"]
    if options.get("cone", "exact") == "exact":
        options["cone_edges"] = None
    scores = score_grasps(
        points, normals, executor=executor, chunk_size=chunk_size, x_axes=x_axes, **options
    )
    points = np.asarray(points, dtype=np.float64)
    normals = np.asarray(normals, dtype=np.float64)
    peers = [
        peer_epsilon(
            p,
            n,
            convention,
            mu=mu,
            cone_edges=edges,
            torque_scale=scale,
            **peer_options,
        )
        for p, n in zip(points, normals, strict=True)
    ]
    return dataclasses.replace(
        scores,
        epsilon=np.array([r.epsilon for r in peers]),
        torque_scale=np.array([r.torque_scale for r in peers]),
    )


def _score_job(
    points: np.ndarray,
    normals: np.ndarray,
    x_axes: np.ndarray | None,
    scales: np.ndarray,
    mu: float | np.ndarray,
    **options: Any,
) -> GraspScores:
    return _score_chunk(points, normals, x_axes=x_axes, torque_scale=scales, mu=mu, **options)


def _forces_job(
    points: np.ndarray,
    normals: np.ndarray,
    x_axes: np.ndarray | None,
    wrenches: np.ndarray,
    **options: Any,
) -> BatchForces:
    return _forces_chunk(points, normals, wrenches, x_axes=x_axes, **options)


def batch_optimal_contact_forces(
    points: npt.ArrayLike | GraspBatch,
    inward_normals: npt.ArrayLike | None = None,
    external_wrenches: npt.ArrayLike | None = None,
    *,
    mu: float | None = None,
    contact_model: ContactModel | str | None = None,
    cone_edges: int = 8,
    torsion_mu: float | None = None,
    planar: bool = False,
    feasibility_tol: float = FEASIBILITY_TOL,
    settings: SolverSettings = DEFAULT_SETTINGS,
    x_axes: npt.ArrayLike | None = None,
    solver: str = "kernel",
    executor: Executor | None = None,
    chunk_size: int = CHUNK_SIZE,
    **unknown: object,
) -> BatchForces:
    """:func:`~pingrasp.optimal_contact_forces` for many grasps, in chunks (see :func:`score_grasps`).

    Args:
        points: contact points, shape (B, n, 3) [m]; or a :class:`~pingrasp.GraspBatch` of grasps
            of any contact counts, with its own normals, mu, model, torsion_mu and x axes, called
            as ``batch_optimal_contact_forces(batch, external_wrenches)`` (its grasps come back in
            its order, and ``sizes`` says each one's force components).
        inward_normals: unit inward normals, shape (B, n, 3) [-].
        external_wrenches: one external wrench per grasp, shape (B, 6) (or (B, 3) planar), or one
            wrench for all, shape (6,) [N, N m].
        mu: Coulomb friction coefficient [-] (required).
        contact_model: the contact model (point contacts with friction by default).
        torsion_mu: torsional friction of soft fingers [m] (0 by default).
        cone_edges, planar, feasibility_tol, settings, x_axes, solver: as in
            :func:`_forces_chunk`, which solves each chunk.
        executor: None, a ``concurrent.futures.Executor`` or a Dask ``distributed.Client``.
        chunk_size: grasps per chunk.
        **unknown: refused (:class:`~pingrasp.errors.UnknownOptionError`).

    Returns:
        A :class:`BatchForces` (arrays, and a sequence of one
        :class:`~pingrasp.analysis.forces.ForceResult` per grasp).
    """
    _refuse_unknown("batch_optimal_contact_forces", unknown, batch_optimal_contact_forces)
    if isinstance(points, GraspBatch):
        if external_wrenches is None:  # batch_optimal_contact_forces(batch, wrenches)
            inward_normals, external_wrenches = None, inward_normals
        refuse_given_twice(
            "batch_optimal_contact_forces",
            inward_normals=inward_normals,
            mu=mu,
            contact_model=contact_model,
            torsion_mu=torsion_mu,
            x_axes=x_axes,
        )
        if external_wrenches is None:
            raise InvalidInputError("batch_optimal_contact_forces needs external_wrenches")
        options_of_all = {
            "cone_edges": cone_edges,
            "planar": planar,
            "feasibility_tol": feasibility_tol,
            "settings": settings,
            "solver": solver,
            "executor": executor,
            "chunk_size": chunk_size,
        }
        return _forces_batch(points, external_wrenches, options_of_all)
    if external_wrenches is None or inward_normals is None:
        raise InvalidInputError(
            "batch_optimal_contact_forces needs points, inward_normals and external_wrenches"
        )
    contact_model = ContactModel.POINT_FRICTION if contact_model is None else contact_model
    torsion_mu = 0.0 if torsion_mu is None else torsion_mu
    if mu is None:
        raise InvalidInputError(
            "batch_optimal_contact_forces needs mu, the friction coefficient [-]"
        )
    options: dict[str, Any] = {
        "mu": mu,
        "contact_model": contact_model,
        "cone_edges": cone_edges,
        "torsion_mu": torsion_mu,
        "planar": planar,
        "feasibility_tol": feasibility_tol,
        "settings": settings,
        "solver": solver,
        "x_axes": x_axes,
    }
    x_axes = options.pop("x_axes", None)
    jobs, parts = _split(points, inward_normals, x_axes, chunk_size)
    wrenches = as_array(
        external_wrenches, (None,) * np.ndim(external_wrenches), "external_wrenches"
    )
    if wrenches.ndim == 2:
        if wrenches.shape[0] != parts[-1].stop:  # one per grasp (each chunk checks the width)
            raise ShapeError(
                "external_wrenches", f"({wrenches.shape[-1]},) or (B, d)", wrenches.shape
            )
        per_chunk = [wrenches[p] for p in parts]
    else:
        per_chunk = [wrenches] * len(parts)
    jobs = [(*job, w) for job, w in zip(jobs, per_chunk, strict=True)]
    if len(jobs) == 1 and executor is None:
        return _forces_job(*jobs[0], **options)
    return BatchForces.concatenate(map_jobs(_forces_job, jobs, options, executor))


def _forces_batch(
    batch: GraspBatch, external_wrenches: object, options: dict[str, Any]
) -> BatchForces:
    """batch_optimal_contact_forces of a GraspBatch: one call per contact count and mu, the
    results put back in the batch's order (forces padded with NaN to the largest size)."""
    num = len(batch)
    wrenches = as_float_array(external_wrenches, "external_wrenches")
    wrenches = as_array(wrenches, (None,) * wrenches.ndim, "external_wrenches")
    if wrenches.ndim == 2 and wrenches.shape[0] != num:
        raise ShapeError(
            "external_wrenches", f"({wrenches.shape[-1]},) or ({num}, d)", wrenches.shape
        )
    parts: list[tuple[np.ndarray, BatchForces]] = []
    for group in batch.groups_by_mu:
        part = batch_optimal_contact_forces(
            group.points,
            group.inward_normals,
            wrenches[group.index] if wrenches.ndim == 2 else wrenches,
            mu=float(group.mu[0]),
            contact_model=batch.contact_model,
            torsion_mu=batch.torsion_mu,
            x_axes=group.x_axes,
            **options,
        )
        parts.append((group.index, part))
    widths = {part.forces.shape[1] for _, part in parts}
    width = max(widths, default=0)
    d = parts[0][1].certificate.shape[1] if parts else (3 if options["planar"] else 6)
    out = _empty_forces(num, width, d)
    sizes = np.zeros(num, dtype=np.int64)
    for index, part in parts:
        w = part.forces.shape[1]
        out.forces[index, :w] = part.forces
        sizes[index] = w
        for name in (
            "feasible",
            "norm",
            "residual",
            "certificate",
            "solver_status",
            "iterations",
            "error",
        ):
            getattr(out, name)[index] = getattr(part, name)
    return BatchForces(**vars(out), sizes=sizes if len(widths) > 1 else None)
