"""Force closure and epsilon for the exact friction cones, with no tangent axes (MLS §5.3, §5.5).

Each contact's cone section at unit normal force is a set in wrench space: for a point contact
with friction at p with inward normal n, :math:`S_i = \\{[f; p \\times f] : f = n + t,\\ t \\perp n,\\
\\|t\\| \\le \\mu\\}` (a disc); a soft finger adds the torsion :math:`\\tau_n n`,
:math:`|\\tau_n| \\le \\gamma`; a frictionless contact has the single point :math:`[n; p \\times n]`.
Torque rows are multiplied by the torque scale s, which is the same as multiplying p by s.

The exact grasp wrench spaces are :math:`P_1 = \\mathrm{conv} \\bigcup_i S_i` (total normal force
1 N) and :math:`P_\\infty = \\bigoplus_i \\mathrm{conv}(\\{0\\} \\cup S_i)` (each at most 1 N). With
:math:`v = u_f + u_\\tau \\times p` (so :math:`u^T [f; p \\times f] = v^T f`), the support function of a
section is, in closed form and without tangent axes,

.. math::

    h_i(u) = v^T n + \\mu \\|v - (v^T n) n\\| + \\gamma |u_\\tau^T n|,

so :math:`h_{P_1} = \\max_i h_i` and :math:`h_{P_\\infty} = \\sum_i \\max(0, h_i)`. Rotating a contact
frame about its normal changes nothing here: the tangent axes never enter.

* **Closure** is decided on :math:`P_1`: the grasp is force closure iff the origin is inside it.
  The ray from the centre :math:`\\bar c = \\frac1n \\sum_i [n_i; p_i \\times n_i]` (the mean of
  the sections' centres, inside :math:`P_1` when it is full dimensional) through the origin leaves
  the set at :math:`\\bar c - t^\\star \\bar c`, which gives the gauge :math:`\\gamma = 1 / t^\\star`
  and the **margin** :math:`1 - \\gamma`, the limit of the pyramid margin as the pyramids' edge
  count grows (the mean of a regular pyramid's edges is the section's centre). By duality
  :math:`t^\\star - 1 = \\min \\{\\max_i h_i(u) : \\bar c^T u = -1\\}`, a second-order cone
  program in six unknowns, solved by a compiled log barrier and a Newton polish of its active
  cones (:mod:`pingrasp.analysis._cone_gauge`); the bracket :math:`t_{low} \\le t^\\star \\le
  t_{high}` is then certified here in closed form: the upper end is the support of every section
  at that u, the lower end non-negative weights on exact points of the sections that put
  :math:`(1 - t_{low}) \\bar c` in :math:`P_1` (the internal forces are read from them). On a
  ridge of the boundary (the optimal u not unique, the polish's system singular) a second bracket
  (:func:`_ridge_bracket`: the compiled simplex's gauge over exact section points, refined by
  column generation, against closed-form supports) decides "boundary" or "not force closure"
  when it is certain at ``tol``. Where neither settles it (a flat set; a force-closure ridge) the
  compiled expanding polytope (:func:`pingrasp.analysis._epa.expand`, gauge mode) decides,
  bracketing :math:`t^\\star` between a point of a polytope of exact support
  points inside :math:`P_1` and :math:`h(n) / n^T r` for its facet normal n. Force closure when
  :math:`1 - 1/t_{low}` > ``tol``; not force closure when :math:`1 - 1/t_{high} < -`\\ ``tol``, with
  the separating wrench u, :math:`\\min_{w \\in P_1} u^T w = -h_{P_1}(-u) > 0`, checked in closed
  form; otherwise ``"boundary"``, with the bracket. It runs on the conditioned wrenches
  (:mod:`pingrasp.core._wrench`), which change neither the verdict nor the margin.
* **Epsilon** is the distance from the origin to the boundary, :math:`\\min_{\\|u\\|=1} h(u)`, by the
  same polytope in nearest-facet mode: the nearest facet's offset is a lower bound (the facets are
  a closed surface of exact support points around the origin) and the support in its normal an
  upper bound; both are in the result, and they meet to ``EXACT_TOL`` of the set's size.

Cost (``benchmarks/bench_cones.py``, random grasps of 3, 4 and 8 contacts): a closure takes about
2 ms (the barrier's 40-70 Newton steps and the polish take a tenth of it; the rest is Python), up
to 4 ms, boundary grasps included (about half of the 4-contact grasps put exactly on the boundary
sit on a ridge, and the ridge bracket settles them in 1.4-2 ms; the polytope took 3-11 ms); an
epsilon 2.5 to 13 ms at the default bracket (the polytope builds thousands of 6-D facets near a
curved boundary) and 0.9 to 3 ms at ``rel_gap=1e-4``, against 0.5 to 1.4 ms for the 8-edge
pyramids. These are pingrasp's default cones (``cone="exact"``); ``cone="pyramid"`` asks for the
inscribed pyramids.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._validation import check_positive
from ..core._wrench import condition_dual, conditioning
from ..core.contact import Contact, ContactModel
from ..errors import InvalidInputError, SolverError
from ..tolerances import (
    CONE_ACTIVE_SHARE,
    CONE_BALANCE_TOL,
    CONE_BARRIER_GAP,
    EXACT_TOL,
    MAX_REL_GAP,
    MIN_REL_GAP,
    NORM_TOL,
    ROUNDING,
)
from ._gauge import GaugeOutcome

__all__ = [
    "EXACT_TOL",
    "ExactBounds",
    "check_rel_gap",
    "cone_support",
    "cone_table",
    "cone_tables",
    "exact_closure",
    "exact_epsilon",
    "ray_bound",
    "section_centres",
]


_NO_GROUPS = np.zeros(1, dtype=np.int64)


def check_rel_gap(value: object) -> float:
    """The exact epsilon's relative bracket, from 1e-12 to 1e-2 [-]."""
    gap = check_positive(value, "rel_gap", "[-]")
    if not MIN_REL_GAP <= gap <= MAX_REL_GAP:
        raise InvalidInputError(f"rel_gap must be from 1e-12 to 1e-2 [-], got {value!r}")
    return gap


def cone_table(
    contacts: Sequence[Contact], centre: np.ndarray | None = None, scale: float = 1.0
) -> np.ndarray:
    """The cone sections of contacts, one row each: ``[s (p - c), n, 1, mu, s gamma]`` (n, 9).

    Args:
        contacts: the contacts (object frame).
        centre: the point c torques are taken about [m] (the object origin when None).
        scale: the torque scale s [1/m].
    """
    table = np.zeros((len(contacts), 9))
    centre = np.zeros(3) if centre is None else centre
    for i, c in enumerate(contacts):
        table[i, :3] = scale * (c.oMc.translation - centre)
        table[i, 3:6] = c.oMc.rotation[:, 2]
        table[i, 6] = 1.0
        if c.contact_model is not ContactModel.FRICTIONLESS:
            table[i, 7] = c.mu
        if c.contact_model is ContactModel.SOFT_FINGER:
            table[i, 8] = scale * c.torsion_mu
    return table


def cone_tables(
    points: np.ndarray,
    normals: np.ndarray,
    mu: np.ndarray,
    contact_model: ContactModel,
    torsion_mu: float,
    centre: np.ndarray,
    scale: np.ndarray,
) -> np.ndarray:
    """:func:`cone_table` of many grasps of one contact model at once: points and unit inward
    normals (B, n, 3), mu (B,), torques about ``centre`` (B, 3) times ``scale`` (B,): (B, n, 9)."""
    tables = np.zeros((*points.shape[:2], 9))
    tables[..., :3] = scale[:, None, None] * (points - centre[:, None, :])
    tables[..., 3:6] = normals
    tables[..., 6] = 1.0
    if contact_model is not ContactModel.FRICTIONLESS:
        tables[..., 7] = mu[:, None]
    if contact_model is ContactModel.SOFT_FINGER:
        tables[..., 8] = (scale * torsion_mu)[:, None]
    return tables


def cone_support(table: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Each section's support :math:`h_i(u)` (module docstring) for directions u (..., 6): (..., n),
    of one table (n, 9) or of a table per direction (..., n, 9).

    Written with NumPy, apart from the compiled kernel, so that tests and callers check it.
    """
    u = np.asarray(u, dtype=np.float64)
    p, n = table[..., :3], table[..., 3:6]
    a, mu, gamma = table[..., 6], table[..., 7], table[..., 8]
    uf, ut = u[..., None, :3], u[..., None, 3:]
    v = uf + _cross_rows(ut, p)
    vn = np.einsum("...ij,...ij->...i", v, n)
    tangential = np.linalg.norm(v - vn[..., None] * n, axis=-1)
    twist = np.abs(np.einsum("...ij,...ij->...i", ut, n))
    return a * vn + a * mu * tangential + gamma * twist


def section_centres(table: np.ndarray) -> np.ndarray:
    """Each section's centre, the wrench of its unit normal force ``[n; p x n]``: (..., n, 6)."""
    p, n = table[..., :3], table[..., 3:6]
    return np.concatenate([n, _cross_rows(p, n)], axis=-1)


def ray_bound(table: np.ndarray, middle: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The upper end :math:`t_{high} = 1 + \\max_i h_i(u) / (-\\bar c^T u)` of the ray parameter
    that any direction u with :math:`\\bar c^T u < 0` certifies (the dual of the module docstring;
    inf for any other u), for one table or one per direction: (...)."""
    down = -np.einsum("...j,...j->...", middle, u)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(down > 0.0, 1.0 + cone_support(table, u).max(axis=-1) / down, np.inf)


@dataclass(frozen=True, eq=False)
class ExactBounds:
    """What the exact polytope found (internal to the closure and quality functions).

    Attributes:
        low: certified lower bound (epsilon [N], or the ray parameter :math:`t_{low}` [-]).
        high: certified upper bound (likewise).
        normal: unit normal of the deciding facet (wrench coordinates of the problem).
        facets: facets built.
        status: the kernel's status (OK, or LIMIT when the polytope stopped growing first).
    """

    low: float
    high: float
    normal: np.ndarray
    facets: int
    status: int


def exact_epsilon(
    contacts: Sequence[Contact], norm: str, torque_scale: float, tol: float = EXACT_TOL
) -> ExactBounds:
    """Epsilon of the exact L1 or Linf grasp wrench space (module docstring), torques about the
    object origin times ``torque_scale``, for a grasp already known to be force closure.

    Raises:
        SolverError: the polytope could not be built (a flat set: the grasp is not force closure).
    """
    from ..core._jit import run
    from ._epa import CONE_SUMS, CONES, LIMIT, OK, expand

    table = cone_table(contacts, scale=torque_scale)
    mode = CONES if norm == "L1" else CONE_SUMS
    normal = np.zeros(6)
    low, high, facets, status, *_ = run(
        expand, table, _NO_GROUPS, mode, 6, np.zeros(6), False, tol, True, normal
    )
    if status not in (OK, LIMIT) or not low > 0.0:
        raise SolverError(
            "exact-cone epsilon polytope", f"EXACT_CONES_{status}", int(facets), high - low, 0.0
        )
    return ExactBounds(float(low), float(high), normal, int(facets), int(status))


def exact_closure(
    contacts: Sequence[Contact], tol: float, kernel_tol: float = EXACT_TOL
) -> tuple[GaugeOutcome, np.ndarray | None, ExactBounds | None]:
    """Force closure for the exact cones (module docstring).

    Returns:
        ``(outcome, internal forces or None, bounds)``: the outcome as the pyramid LP's (gauge,
        separator in object coordinates, certificate, ``solver_status="EXACT_CONES"``); the
        internal forces (stacked, contact coordinates, total normal force 1 N) when force
        closure; bounds None when the set is flat (``"degenerate"``, to be settled by the caller).
    """
    from ..core._jit import run
    from ._epa import CONES, DEGENERATE, expand

    points = np.array([c.oMc.translation for c in contacts])
    centre, scale = conditioning(points)
    s = float(scale)
    table = cone_table(contacts, centre, s)
    n = len(contacts)
    middle = section_centres(table).sum(axis=0) / n
    polished, u_barrier = _polished_gauge(contacts, table, middle, s, kernel_tol)
    if polished is None and u_barrier is not None:
        # A ridge, where the polish's system is singular: the verdict may still be certain from an
        # LP over exact section points (the compiled simplex) and the barrier's direction.
        ridge = _ridge_bracket(table, middle, u_barrier, tol)
        if ridge is not None:
            t_low, t_high, normal = ridge
            if not t_high > 0.0:  # the centre on the boundary: the sections span a flat set
                return _flat(), None, None
            bounds = ExactBounds(t_low, t_high, normal, 0, 0)
            return _open_outcome(table, normal, centre, scale, t_low, t_high, tol), None, bounds
    if polished is not None:
        t_low, t_high, normal, forces = polished
        if not t_high > 0.0:  # the centre on the boundary: the sections span a flat set
            return _flat(), None, None
        bounds = ExactBounds(t_low, t_high, normal, 0, 0)
        if forces is not None and 1.0 - 1.0 / t_low > tol:
            outcome = GaugeOutcome(
                "force_closure", 1.0 / t_low, None, None, 1.0 - 1.0 / t_low, "EXACT_CONES", 0
            )
            return outcome, forces, bounds
        return _open_outcome(table, normal, centre, scale, t_low, t_high, tol), None, bounds
    normal = np.zeros(6)
    t_low, t_high, facets, status, V, VS, _, facet = run(
        expand, table, _NO_GROUPS, CONES, 6, middle, True, kernel_tol, True, normal
    )
    if status == DEGENERATE:
        return _flat(), None, None
    bounds = ExactBounds(float(t_low), float(t_high), normal, int(facets), int(status))
    if np.isinf(t_low):  # the centre is the origin: the sections' centres balance
        forces = np.concatenate([_local(c, c.oMc.rotation[:, 2] / n, 0.0) for c in contacts])
        return GaugeOutcome("force_closure", 0.0, None, None, 1.0, "EXACT_CONES", 0), forces, bounds
    if 1.0 - 1.0 / t_low > tol:
        certified = _internal_forces(contacts, table, middle, s, V, VS, facet, t_low)
        if certified is None:  # the caller falls back on pyramids
            return GaugeOutcome("force_closure", 0.0, None, None, 0.0, "EXACT_CONES", 0), None, None
        t, forces = certified
        margin_low = 1.0 - 1.0 / t
        if margin_low > tol:
            outcome = GaugeOutcome(
                "force_closure", 1.0 / t, None, None, margin_low, "EXACT_CONES", 0
            )
            return outcome, forces, bounds
    # The separating (or boundary) direction: -n in the conditioned coordinates, in the object's.
    return _open_outcome(table, normal, centre, scale, t_low, t_high, tol), None, bounds


def _open_outcome(
    table: np.ndarray,
    normal: np.ndarray,
    centre: np.ndarray,
    scale: np.ndarray | float,
    t_low: float,
    t_high: float,
    tol: float,
) -> GaugeOutcome:
    """Not force closure (checked in closed form: every section's support in ``normal`` is
    negative) or the boundary, from the ray bracket and the direction of its upper end."""
    u = condition_dual(-normal, centre, scale, False)  # the separating wrench, object coordinates
    u /= np.linalg.norm(u)
    if 1.0 - 1.0 / t_high < -tol:
        value = float(cone_support(table, normal).max())
        if value < 0.0:
            return GaugeOutcome(
                "not_force_closure", 1.0 / t_high, None, u, -value, "EXACT_CONES", 0
            )
    gauge = 1.0 / t_high if t_high > 0 else np.inf
    margin_low = 1.0 - 1.0 / t_low if t_low > 0 else -np.inf
    return GaugeOutcome("boundary", gauge, None, u, margin_low, "EXACT_CONES", 0)


#: The barrier's stopping gap on :math:`t^\star` [-] and its Newton budget; the polish's steps.
_BARRIER_GAP, _BARRIER_STEPS, _POLISH_STEPS = CONE_BARRIER_GAP, 400, 12
#: A cone is active when the barrier gives it this share of the largest weight [-] (an inactive
#: cone's weight is about the gap over its slack).
_ACTIVE_SHARE = CONE_ACTIVE_SHARE


def _polished_gauge(
    contacts: Sequence[Contact],
    table: np.ndarray,
    middle: np.ndarray,
    scale: float,
    kernel_tol: float,
) -> tuple[tuple[float, float, np.ndarray, np.ndarray | None] | None, np.ndarray | None]:
    r"""The ray bracket by the barrier and the polish (:mod:`pingrasp.analysis._cone_gauge`),
    certified here in closed form, or None where it does not certify to ``kernel_tol`` (the
    expanding polytope decides then).

    The upper end :math:`t_{high} = 1 + \max_i h_i(u) / (-\bar c^T u)` holds for any u with
    :math:`\bar c^T u < 0`. The lower end is t when the weights :math:`\beta_k \ge 0` on the
    exact support points :math:`w_k(u)` (points of the sections) give
    :math:`\sum_k \beta_k w_k = (1 - t) \bar c` to rounding; the internal forces
    :math:`(1 - 1/t) n_i / n + (1/t) \sum_{k \in i} \beta_k f_k` then balance with total normal
    force 1 N, strictly inside the cones when t > 1.

    Returns:
        ``((t_low, t_high, u / |u|, stacked internal forces or None) or None, u)``, u the
        barrier's last direction (None where it has none).
    """
    from ..core._jit import run
    from ._cone_gauge import OK as GAUGE_OK
    from ._cone_gauge import cone_rows, gauge_barrier, polish, tangents

    if not np.linalg.norm(middle) > NORM_TOL:
        return None, None  # the centre is (nearly) the origin: the polytope's special case
    A, B, owner, signs = cone_rows(table)
    try:
        status, u, gap, weights, _ = gauge_barrier(A, B, middle, _BARRIER_GAP, _BARRIER_STEPS)
    except np.linalg.LinAlgError:  # a flat set: the Newton system is singular
        return None, None
    if not np.all(np.isfinite(u)):
        return None, None
    u_barrier = u.copy()  # any direction on the plane serves the ridge bracket: it is checked
    if status != GAUGE_OK:  # e.g. a Newton system singular at a ridge, near the end
        return None, u_barrier
    active = np.flatnonzero(weights > _ACTIVE_SHARE * weights.max())
    start = weights[active] / weights[active].sum()
    status, u, beta, phi, inside, t = run(
        polish, A, B, table[owner, 3:6], owner, middle, active, u, start, 1.0 + gap, _POLISH_STEPS
    )
    denominator = -float(middle @ u)
    if not denominator > 0.0 or not np.all(np.isfinite(u)):
        return None, u_barrier
    t_high = 1.0 + float(cone_support(table, u).max()) / denominator
    if (
        status != GAUGE_OK
        or not beta.min() >= 0.0
        or not abs(t_high - t) <= kernel_tol * max(1.0, abs(t))
    ):
        return None, u_barrier
    # Each contact's force and torsion (scaled), from its cones' weights: at the friction limit
    # the support point n + mu v_t / |v_t| in closed form, inside it the disc point n + mu T tau.
    n = len(contacts)
    p, nrm, mu, gamma = table[:, :3], table[:, 3:6], table[:, 7], table[:, 8]
    forces = np.zeros((n, 3))
    torsion = np.zeros(n)
    for j, k in enumerate(active):
        i = int(owner[k])
        if inside[j]:
            forces[i] += beta[j] * nrm[i] + mu[i] * (run(tangents, nrm[i]) @ phi[j])
        else:
            v = u[:3] + _cross(u[3:], p[i])
            tangential = v - (v @ nrm[i]) * nrm[i]
            length = float(np.linalg.norm(tangential))
            forces[i] += beta[j] * (nrm[i] + (mu[i] * tangential / length if length > 0 else 0.0))
        torsion[i] += beta[j] * signs[k] * gamma[i]
    # The certificate: every contact inside its cone, and the forces put (1 - t) c on the ray.
    normal_force = np.einsum("ij,ij->i", forces, nrm)
    slip = np.linalg.norm(forces - normal_force[:, None] * nrm, axis=1)
    inside_cones = (slip <= mu * normal_force * (1.0 + ROUNDING)) & (
        np.abs(torsion) <= gamma * normal_force * (1.0 + ROUNDING)
    )
    total = np.zeros(6)
    for i in range(n):
        total += np.concatenate([forces[i], _cross(p[i], forces[i]) + torsion[i] * nrm[i]])
    if not inside_cones.all() or not np.abs(total - (1.0 - t) * middle).max() <= ROUNDING * max(
        1.0, abs(t)
    ):
        return None, u_barrier
    torsion /= scale
    normal = u / np.linalg.norm(u)
    if not t > 1.0:
        return (t, t_high, normal, None), u_barrier
    forces = (1.0 - 1.0 / t) * nrm / n + forces / t
    torsion /= t
    blocks = [_local(c, f, twist) for c, f, twist in zip(contacts, forces, torsion, strict=True)]
    return (t, t_high, normal, np.concatenate(blocks)), u_barrier


#: Rounds of the ridge bracket: each adds the section points that support the LP's last dual.
_RIDGE_ROUNDS = 6


def _ridge_bracket(
    table: np.ndarray, middle: np.ndarray, u: np.ndarray, tol: float
) -> tuple[float, float, np.ndarray] | None:
    r"""A bracket :math:`t_{low} \le t^\star \le t_{high}` that decides "boundary" or "not force
    closure" where the polish could not (a ridge: the optimal u is not unique), or None.

    The lower end is the gauge of the origin in the polytope of exact section points (the compiled
    simplex of the pyramid closure, :func:`pingrasp.analysis._simplex.batch_gauge`): each point
    :math:`w_k(d) = a_k + B_k^T B_k d / \|B_k d\|` that supports a cone in a direction d, with its
    mirror image through its contact's section centre, the same number of points per contact so
    that their mean is :math:`\bar c` and the LP's ray is the exact one; inside :math:`P_1`, its
    gauge is at least the exact one. The upper end is the closed-form support at the barrier's u
    and at each LP dual. Each round adds the points that support the last dual (column
    generation). Decided when the two margins :math:`1 - 1/t` are both within ``tol`` of 0
    ("boundary": the exact margin is too) or the upper one below ``-tol``; a force-closure verdict
    is left to the polytope, which also gives the internal forces.
    """
    from ._cone_gauge import cone_rows
    from ._simplex import SOLVED, batch_gauge

    A, B, owner, _ = cone_rows(table)
    centres = section_centres(table)  # (n, 6)
    # Two cone slots per contact (a soft finger's two cones; a point contact's one, twice).
    slots = np.concatenate([np.flatnonzero(owner == i)[[0, -1]] for i in range(len(table))])

    def upper(d: np.ndarray) -> float:
        return float(ray_bound(table, middle, d))

    t_high = upper(u)
    best = u
    columns = []
    direction = u
    for _ in range(_RIDGE_ROUNDS):
        Bd = np.einsum("kri,i->kr", B[slots], direction)
        length = np.linalg.norm(Bd, axis=1)
        lift = np.where(
            length[:, None] > 0.0, Bd / np.where(length > 0.0, length, 1.0)[:, None], 0.0
        )
        points = A[slots] + np.einsum("kri,kr->ki", B[slots], lift)
        mirrors = 2.0 * centres[owner[slots]] - points
        columns += [points, mirrors]
        W = np.concatenate(columns).T[None]
        status, beta, y = batch_gauge(W)
        if status[0] != SOLVED:
            return None
        gauge = float(beta[0].sum())
        t_low = 1.0 / gauge if gauge > 0.0 else np.inf
        direction = -y[0] / np.linalg.norm(y[0]) if np.linalg.norm(y[0]) > 0 else u
        t_dual = upper(direction)
        if t_dual < t_high:
            t_high, best = t_dual, direction
        low, high = 1.0 - 1.0 / t_low, 1.0 - 1.0 / t_high
        if high < -tol or (low >= -tol and high <= tol):
            return t_low, t_high, best / np.linalg.norm(best)
        if low > tol:
            return None  # force closure: the polytope certifies it, with the internal forces
    return None


def _flat() -> GaugeOutcome:
    return GaugeOutcome("degenerate", np.inf, None, None, 0.0, "not run", 0)


def _internal_forces(
    contacts: Sequence[Contact],
    table: np.ndarray,
    middle: np.ndarray,
    scale: float,
    V: np.ndarray,
    VS: np.ndarray,
    facet: np.ndarray,
    t_facet: float,
) -> tuple[float, np.ndarray] | None:
    """The certified lower end of the ray bracket and the internal forces that certify it.

    First the deciding facet: where the ray meets its plane, at ``t_facet``, is usually inside
    it, and then its barycentric weights are the convex combination. Otherwise the largest t with :math:`(1 - t) \\bar c \\in \\mathrm{conv}\\{w_k\\}`, over the polytope's
    support points :math:`w_k` (an LP, HiGHS), is at most :math:`t^\\star`; with its weights
    :math:`\\beta` the origin is :math:`(1 - 1/t) \\bar c + (1/t) \\sum_k \\beta_k w_k`, so the forces
    :math:`(1 - 1/t) n_i / n + (1/t) \\sum_{k \\in i} \\beta_k f_k` balance and lie strictly inside
    the cones when t > 1 (every contact gets normal force from the centre). None if the LP fails
    or its answer does not check.

    The kernel's vertices are :math:`(w - \\bar c) / \\sigma` and its forces :math:`f / \\sigma`, with
    :math:`\\sigma` the set's size (:func:`pingrasp.analysis._epa.set_size`); s is the torque scale.

    Returns:
        ``(t, stacked forces in contact coordinates)`` or None.
    """
    from scipy.optimize import linprog

    from ..core._jit import run
    from ._epa import CONES, set_size

    n, k = len(contacts), len(V)
    size = run(set_size, table, _NO_GROUPS, CONES)
    W = V * size + middle  # (k, 6): the support points
    corners = V[facet].T  # the facet's vertices, in the kernel's coordinates
    A = np.vstack([corners, np.ones(len(facet))])
    weights = np.linalg.lstsq(A, np.r_[-middle * t_facet / size, 1.0], rcond=None)[0]
    beta, t, sources = np.zeros(k), t_facet, VS
    beta[facet] = weights
    if weights.min() < 0.0:
        # Variables (beta (k), t): sum beta_k w_k + t c = c, sum beta = 1, beta >= 0; max t.
        A_eq = np.vstack([np.hstack([W.T, middle[:, None]]), np.r_[np.ones(k), 0.0]])
        b_eq = np.r_[middle, 1.0]
        bounds = [(0.0, None)] * k + [(None, None)]
        result = linprog(
            np.r_[np.zeros(k), -1.0], A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs"
        )
        if result.status != 0:
            return None
        beta, t = np.maximum(result.x[:k], 0.0), float(result.x[k])
    beta = np.maximum(beta, 0.0)
    beta /= beta.sum()
    if not t > 1.0 or np.abs(W.T @ beta - (1.0 - t) * middle).max() > CONE_BALANCE_TOL * max(
        1.0, t
    ):
        return None
    forces = np.zeros((n, 3))
    torsion = np.zeros(n)
    forces[:] = (1.0 - 1.0 / t) * table[:, 3:6] / n
    for weight, source in zip(beta, sources, strict=True):
        i = int(source[0])
        forces[i] += weight * size * source[1:4] / t
        torsion[i] += weight * size * source[4] / (t * scale)
    blocks = [_local(c, f, twist) for c, f, twist in zip(contacts, forces, torsion, strict=True)]
    return t, np.concatenate(blocks)


def _cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b along the last axis (broadcast), the products and differences ``np.cross`` forms,
    without its axis handling (a third of an exact closure's time in NumPy)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two 3-vectors (``np.cross`` costs 20 us a call in a loop)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def _local(contact: Contact, force: np.ndarray, torsion: float) -> np.ndarray:
    """An object-frame contact force (and torsion [N m]) in the contact's coordinates (m,)."""
    local = contact.oMc.rotation.T @ force
    if contact.contact_model is ContactModel.FRICTIONLESS:
        return local[2:3]
    if contact.contact_model is ContactModel.POINT_FRICTION:
        return local
    return np.concatenate([local, [torsion]])
