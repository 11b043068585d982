"""Internal forces and manipulable grasps (MLS §5.4-5.5).

**Internal forces** are contact forces that produce no net wrench on the object: the null space of
the grasp map, :math:`G f_N = 0`. Squeezing with them holds a grasp without moving the object, and
MLS Proposition 5.2 ties them to closure: a grasp is force closure iff G is onto and some internal
force lies strictly inside the friction cones. :func:`internal_forces` gives an orthonormal basis
of :math:`\\mathcal N(G)` and the *largest internal squeeze*: the internal force with total normal
force 1 N that lies deepest inside the (inscribed) cones,

.. math::

    \\max_{f, t}\\ t \\quad \\text{s.t.} \\quad G f = 0,\\quad C f \\ge t \\mathbf 1,\\quad
    \\textstyle\\sum_i f_{i,z} = 1,

with C the unit cone halfspace rows of :func:`~pingrasp.analysis.forces.cone_halfspaces` (t is then the
smallest distance of f from a cone facet [N]). t > 0 with G onto is exactly force closure (for the
pyramids), which the tests check against :func:`~pingrasp.force_closure` with ``cone="pyramid"``.

**Manipulable grasps** (MLS Definition 5.4): a grasp by a hand with Jacobian :math:`J_h` is
manipulable if every object motion can be produced by the fingers without breaking the contacts,
:math:`\\mathcal R(G^T) \\subseteq \\mathcal R(J_h)` (the grasp constraint is
:math:`J_h \\dot q = G^T V_o`); :func:`is_manipulable` tests it by ranks.

**Manipulability ellipsoids** of the hand-object system. With :math:`K = J_h J_h^T` invertible (the
fingers can move each contact in every direction of its wrench basis), the smallest joint velocity
that moves the object with twist V is :math:`\\dot q = J_h^+ G^T V`, of norm
:math:`\\|\\dot q\\|^2 = V^T A V` with :math:`A = G K^{-1} G^T`; so unit joint velocities move
the object inside the velocity ellipsoid :math:`\\{V : V^T A V \\le 1\\}`. Dually, the smallest
joint torques :math:`\\tau = J_h^T f` whose contact forces exert the wrench :math:`F = G f` (internal
forces being free) have :math:`\\|\\tau\\|^2 = F^T A^{-1} F`, so unit torques exert the wrenches of
the force ellipsoid :math:`\\{F : F^T A^{-1} F \\le 1\\}`. Both share the eigenvectors of A; the
velocity semi-axes are :math:`1/\\sqrt{\\lambda_i}`, the force ones :math:`\\sqrt{\\lambda_i}`
(a direction easy to move in is hard to push in). Worked example: fingertips that move freely
(:math:`J_h = c I`) give :math:`A = G G^T / c^2`, semi-axes :math:`c/\\sigma_i(G)` and
:math:`\\sigma_i(G)/c`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .._validation import as_float_array, check_bool, check_edge_count
from ..core.contact import Contact, ContactModel, check_contacts
from ..core.grasp import grasp_map, planar_grasp_map
from ..errors import InvalidInputError, ShapeError, SolverError
from ._force_qp import block_halfspaces
from ._gauge import RANK_TOL  # one rank threshold for every rank test

__all__ = [
    "InternalForces",
    "ManipulabilityEllipsoids",
    "internal_forces",
    "is_manipulable",
    "manipulability_ellipsoids",
]


@dataclass(frozen=True, eq=False)
class InternalForces:
    """The internal forces of a grasp.

    Attributes:
        basis: orthonormal basis of the null space of G, one column per internal force direction
            (m, m - rank G) [-].
        squeeze: the largest internal squeeze, total normal force 1 N (m,) [N, N m]; None when no
            internal force with positive normal force lies in the cones.
        depth: its smallest distance from a cone facet [N] (> 0: strictly inside every cone).
        rank: the rank of G.
        solver_status: HiGHS's status message for the squeeze LP.
    """

    basis: np.ndarray
    squeeze: np.ndarray | None
    depth: float
    rank: int
    solver_status: str


def _normal_rows(contacts: Sequence[Contact]) -> np.ndarray:
    """The selector of every contact's normal force in the stacked contact forces (m,)."""
    rows = []
    for c in contacts:
        row = np.zeros(c.m)
        row[0 if c.contact_model is ContactModel.FRICTIONLESS else 2] = 1.0
        rows.append(row)
    return np.concatenate(rows)


def internal_forces(
    contacts: Sequence[Contact], *, cone_edges: int = 8, planar: bool = False
) -> InternalForces:
    """The null space of G and the largest internal squeeze within the cones (see above).

    Raises:
        SolverError: HiGHS did not solve the squeeze LP (never reported as "no squeeze").
    """
    from scipy.optimize import linprog

    contacts = check_contacts(contacts)
    cone_edges = check_edge_count(cone_edges)
    planar = check_bool(planar, "planar")
    G = planar_grasp_map(contacts) if planar else grasp_map(contacts)
    _, sigma, Vt = np.linalg.svd(G)
    rank = int((sigma > RANK_TOL * max(sigma[0], 1e-300)).sum()) if sigma.size else 0
    basis = Vt[rank:].T.copy()
    C = block_halfspaces(contacts, cone_edges, planar)
    m = G.shape[1]
    # Variables (f, t): minimise -t s.t. G f = 0, sum f_z = 1, t 1 - C f <= 0, t <= 1.
    A_eq = np.vstack(
        [np.hstack([G, np.zeros((G.shape[0], 1))]), np.append(_normal_rows(contacts), 0.0)]
    )
    b_eq = np.append(np.zeros(G.shape[0]), 1.0)
    A_ub = np.hstack([-C, np.ones((C.shape[0], 1))])
    cost = np.zeros(m + 1)
    cost[-1] = -1.0
    bounds = [(None, None)] * m + [(None, 1.0)]
    result = linprog(
        cost, A_ub=A_ub, b_ub=np.zeros(len(C)), A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs"
    )
    if result.status == 2:  # infeasible: no internal force with positive normal force at all
        return InternalForces(basis, None, -np.inf, rank, result.message)
    if result.status != 0:
        raise SolverError(
            "internal squeeze LP (HiGHS)", str(result.message), int(result.nit), np.nan, np.nan
        )
    f, depth = result.x[:m], float(result.x[-1])
    return InternalForces(basis, f if depth >= 0 else None, depth, rank, result.message)


def is_manipulable(G: npt.ArrayLike, J_h: npt.ArrayLike, *, tol: float = RANK_TOL) -> bool:
    """Whether :math:`\\mathcal R(G^T) \\subseteq \\mathcal R(J_h)` (MLS Definition 5.4).

    Args:
        G: the grasp map (d, m).
        J_h: the hand Jacobian (m, nv) (:meth:`pingrasp.Scene.hand_jacobian`).
        tol: relative singular-value threshold of the rank tests.

    Returns:
        True when appending the columns of :math:`G^T` to :math:`J_h` does not raise its rank.
    """
    G = as_float_array(G, "G")
    J_h = as_float_array(J_h, "J_h")
    if G.ndim != 2 or J_h.ndim != 2 or J_h.shape[0] != G.shape[1]:
        raise ShapeError("J_h", f"(m, nv) with m = {G.shape[-1]} (G's columns)", J_h.shape)
    if not 0.0 < tol < 1.0:
        raise InvalidInputError(f"tol must be in (0, 1), got {tol!r}")

    def rank(A: np.ndarray) -> int:
        sigma = np.linalg.svd(A, compute_uv=False)
        return int((sigma > tol * max(float(sigma.max(initial=0.0)), 1e-300)).sum())

    # Scale G^T to J_h's size so that the relative threshold means the same for both blocks.
    size = max(float(np.abs(J_h).max(initial=0.0)), 1e-300)
    GT = G.T * (size / max(float(np.abs(G).max(initial=0.0)), 1e-300))
    return rank(np.hstack([J_h, GT])) == rank(J_h)


@dataclass(frozen=True, eq=False)
class ManipulabilityEllipsoids:
    """The velocity and force manipulability ellipsoids of a grasp (see the module docstring).

    Attributes:
        axes: their common principal directions, one per column (d, d) (object twists / wrenches).
        velocity_radii: semi-axes of the velocity ellipsoid, per unit joint velocity (d,).
        force_radii: semi-axes of the force ellipsoid, per unit joint torque (d,).
        A: the matrix :math:`G (J_h J_h^T)^{-1} G^T` (d, d).
    """

    axes: np.ndarray
    velocity_radii: np.ndarray
    force_radii: np.ndarray
    A: np.ndarray


def manipulability_ellipsoids(G: npt.ArrayLike, J_h: npt.ArrayLike) -> ManipulabilityEllipsoids:
    """The velocity and force manipulability ellipsoids of the hand-object system.

    Args:
        G: the grasp map (d, m), onto.
        J_h: the hand Jacobian (m, nv) with :math:`J_h J_h^T` invertible.

    Raises:
        InvalidInputError: G is not onto, or :math:`J_h J_h^T` is singular (some contact
            direction cannot be moved: no ellipsoid of finite size exists).
    """
    G = as_float_array(G, "G")
    J_h = as_float_array(J_h, "J_h")
    if G.ndim != 2 or J_h.ndim != 2 or J_h.shape[0] != G.shape[1]:
        raise ShapeError("J_h", f"(m, nv) with m = {G.shape[-1]} (G's columns)", J_h.shape)
    sigma = np.linalg.svd(J_h, compute_uv=False)
    if len(sigma) < J_h.shape[0] or sigma[-1] <= RANK_TOL * max(sigma[0], 1e-300):
        raise InvalidInputError(
            "J_h J_h^T is singular: the fingers cannot move some contact direction, so the "
            "manipulability ellipsoids are unbounded; check is_manipulable and the contacts"
        )
    sigma_G = np.linalg.svd(G, compute_uv=False)
    if len(sigma_G) < G.shape[0] or sigma_G[-1] <= RANK_TOL * max(sigma_G[0], 1e-300):
        raise InvalidInputError(
            "G is not onto: some object motion is not constrained by the contacts"
        )
    A = G @ np.linalg.solve(J_h @ J_h.T, G.T)
    A = 0.5 * (A + A.T)
    lam, axes = np.linalg.eigh(A)
    return ManipulabilityEllipsoids(axes, 1.0 / np.sqrt(lam), np.sqrt(lam), A)
