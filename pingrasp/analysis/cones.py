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
  The compiled expanding polytope (:func:`pingrasp.analysis._epa.expand`, gauge mode) grows a
  polytope of exact support points inside :math:`P_1` and casts the ray from the centre
  :math:`\\bar c = \\frac1n \\sum_i [n_i; p_i \\times n_i]` (the mean of the sections' centres, inside
  :math:`P_1` when it is full dimensional) through the origin. Where the ray leaves the set,
  :math:`\\bar c - t^\\star \\bar c`, gives the gauge :math:`\\gamma = 1 / t^\\star` and the **margin**
  :math:`1 - \\gamma`, which is the limit of the pyramid margin as the pyramids' edge count grows
  (the mean of a regular pyramid's edges is the section's centre). The polytope brackets
  :math:`t_{low} \\le t^\\star \\le t_{high}`: the lower end is a point of the polytope (a convex
  combination of support points, from which the internal forces are read), the upper end
  :math:`h(n) / n^T r` holds for any n. Force closure when :math:`1 - 1/t_{low}` > ``tol``; not force
  closure when :math:`1 - 1/t_{high} < -`\\ ``tol``, with the separating wrench u,
  :math:`\\min_{w \\in P_1} u^T w = -h_{P_1}(-u) > 0`, checked in closed form; otherwise
  ``"boundary"``, with the bracket. It runs on the conditioned wrenches
  (:mod:`pingrasp.core._wrench`), which change neither the verdict nor the margin.
* **Epsilon** is the distance from the origin to the boundary, :math:`\\min_{\\|u\\|=1} h(u)`, by the
  same polytope in nearest-facet mode: the nearest facet's offset is a lower bound (the facets are
  a closed surface of exact support points around the origin) and the support in its normal an
  upper bound; both are in the result, and they meet to ``EXACT_TOL`` of the set's size.

Cost (``benchmarks/bench_cones.py``, random grasps of 3, 4 and 8 contacts): a closure takes 0.5 to
19 ms in the median of a cell and up to 39 ms, an epsilon 8 to 34 ms (the polytope has 20-70
vertices and builds thousands of 6-D facets near a curved boundary), against about 1 ms for the
8-edge pyramids. The pyramids stay the default; ``cone="exact"`` asks for these.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..core._wrench import condition_dual, conditioning
from ..core.contact import Contact, ContactModel
from ..errors import SolverError
from ._gauge import GaugeOutcome

__all__ = [
    "EXACT_TOL",
    "ExactBounds",
    "cone_support",
    "cone_table",
    "exact_closure",
    "exact_epsilon",
]

#: Relative tolerance (to the wrench set's size) at which the exact polytope stops [-].
EXACT_TOL = 1e-10

_NO_GROUPS = np.zeros(1, dtype=np.int64)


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
        if c.model is not ContactModel.FRICTIONLESS:
            table[i, 7] = c.mu
        if c.model is ContactModel.SOFT_FINGER:
            table[i, 8] = scale * c.torsion_mu
    return table


def cone_support(table: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Each section's support :math:`h_i(u)` (module docstring) for directions u (..., 6): (..., n).

    Written with NumPy, apart from the compiled kernel, so that tests and callers check it.
    """
    u = np.asarray(u, dtype=np.float64)
    p, n = table[:, :3], table[:, 3:6]
    a, mu, gamma = table[:, 6], table[:, 7], table[:, 8]
    uf, ut = u[..., None, :3], u[..., None, 3:]
    v = uf + np.cross(ut, p)
    vn = np.einsum("...ij,ij->...i", v, n)
    tangential = np.linalg.norm(v - vn[..., None] * n, axis=-1)
    twist = np.abs(np.einsum("...ij,ij->...i", ut, n))
    return a * vn + a * mu * tangential + gamma * twist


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
    from ._epa import CONE_SUMS, CONES, LIMIT, OK, expand

    table = cone_table(contacts, scale=torque_scale)
    mode = CONES if norm == "L1" else CONE_SUMS
    normal = np.zeros(6)
    low, high, facets, status, *_ = expand(
        table, _NO_GROUPS, mode, 6, np.zeros(6), False, tol, True, normal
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
    from ._epa import CONES, DEGENERATE, expand

    points = np.array([c.oMc.translation for c in contacts])
    centre, scale = conditioning(points)
    s = float(scale)
    table = cone_table(contacts, centre, s)
    n = len(contacts)
    p, nrm = table[:, :3], table[:, 3:6]
    middle = np.concatenate([nrm.sum(axis=0), np.cross(p, nrm).sum(axis=0)]) / n
    normal = np.zeros(6)
    t_low, t_high, facets, status, V, VS, _, facet = expand(
        table, _NO_GROUPS, CONES, 6, middle, True, kernel_tol, True, normal
    )
    if status == DEGENERATE:
        return _flat(), None, None
    bounds = ExactBounds(float(t_low), float(t_high), normal, int(facets), int(status))
    margin_high = 1.0 - 1.0 / t_high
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
    u = condition_dual(-normal, centre, scale, False)
    u /= np.linalg.norm(u)
    if margin_high < -tol:
        value = float(cone_support(table, normal).max())  # checked in closed form
        if value < 0.0:
            return (
                GaugeOutcome("not_force_closure", 1.0 / t_high, None, u, -value, "EXACT_CONES", 0),
                None,
                bounds,
            )
    gauge = 1.0 / t_high if t_high > 0 else np.inf
    certificate = 1.0 - 1.0 / t_low
    return GaugeOutcome("boundary", gauge, None, u, certificate, "EXACT_CONES", 0), None, bounds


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

    from ._epa import CONES, set_size

    n, k = len(contacts), len(V)
    size = set_size(table, _NO_GROUPS, CONES)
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
    if not t > 1.0 or np.abs(W.T @ beta - (1.0 - t) * middle).max() > 1e-9 * max(1.0, t):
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


def _local(contact: Contact, force: np.ndarray, torsion: float) -> np.ndarray:
    """An object-frame contact force (and torsion [N m]) in the contact's coordinates (m,)."""
    local = contact.oMc.rotation.T @ force
    if contact.model is ContactModel.FRICTIONLESS:
        return local[2:3]
    if contact.model is ContactModel.POINT_FRICTION:
        return local
    return np.concatenate([local, [torsion]])
