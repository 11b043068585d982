"""Optimal contact forces (MLS §5.5): the minimum-norm forces in the friction cones that balance an
external wrench, solved by the compiled least-distance kernel, daqp or proxsuite (the solver of
record), with a certificate when no such forces exist.

Names outside ``__all__`` are internal (shared with :mod:`pingrasp.analysis.batch`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from .._qp import DEFAULT_SETTINGS, SolverSettings
from .._validation import (
    as_array,
    check_bool,
    check_edge_count,
    check_settings,
    check_tolerance,
)
from ..core.contact import Contact, check_contacts
from ..core.grasp import grasp_map, planar_grasp_map
from ..errors import InvalidInputError
from ..tolerances import FEASIBILITY_TOL
from ._force_qp import (
    CERTIFICATE_TOL,
    FORCE_QP_ITERATIONS,
    FORCE_SOLVERS,
    ForceResult,
    block_edges,
    block_halfspaces,
    cone_halfspaces,
    solve_forces,
)

__all__ = [
    "CERTIFICATE_TOL",
    "FORCE_QP_ITERATIONS",
    "FORCE_SOLVERS",
    "ForceResult",
    "cone_halfspaces",
    "optimal_contact_forces",
]


def optimal_contact_forces(
    contacts: Sequence[Contact],
    external_wrench: npt.ArrayLike,
    *,
    cone_edges: int = 8,
    planar: bool = False,
    feasibility_tol: float = FEASIBILITY_TOL,
    settings: SolverSettings = DEFAULT_SETTINGS,
    solver: str = "kernel",
) -> ForceResult:
    """The smallest contact forces in the friction cones that balance an external wrench.

    Solves, with proxsuite, :math:`\\min \\tfrac12 \\|f\\|_2^2` (the Euclidean norm of the stacked
    contact forces, in contact coordinates) subject to :math:`G f + F_{ext} = 0` and each
    :math:`f_i` in its inscribed friction pyramid (so inside the true cone). When no such forces exist,
    the projection of :math:`F_{ext}` onto the dual cone (:func:`certificate_problem`) gives the
    certificate (see :class:`ForceResult` and :func:`solve_forces`).

    Args:
        contacts: the contacts.
        external_wrench: the wrench applied to the object by everything but the fingers (e.g.
            gravity :math:`[0, 0, -m g, 0, 0, 0]`), object frame, shape (6,), or (3,) when planar
            [N, N m].
        cone_edges: edges of each friction pyramid.
        planar: planar wrench space and exact planar cones.
        feasibility_tol: relative distance from :math:`-F_{ext}` to the cone :math:`G(FC)`
            (divided by :math:`\\|F_{ext}\\|`, in conditioned coordinates) above which the wrench
            counts as impossible to balance, in (0, 1) [-].
        settings: proxsuite tolerances and limits.
        solver: ``"kernel"`` (the compiled least-distance NNLS of :mod:`pingrasp.analysis._nnls` first),
            ``"daqp"`` (the active-set solver first) or ``"proxsuite"`` (proxsuite only); proxsuite
            decides what the first solver does not solve, and gives the infeasibility certificate.

    Raises:
        SolverError: a QP did not solve (never reported as "infeasible").
    """
    contacts = check_contacts(contacts)
    if solver not in FORCE_SOLVERS:
        raise InvalidInputError(f"solver must be one of {', '.join(FORCE_SOLVERS)}, got {solver!r}")
    cone_edges = check_edge_count(cone_edges)
    planar = check_bool(planar, "planar")
    feasibility_tol = check_tolerance(feasibility_tol, "feasibility_tol")
    settings = check_settings(settings)
    d = 3 if planar else 6
    external_wrench = as_array(external_wrench, (d,), "external_wrench")
    G = planar_grasp_map(contacts) if planar else grasp_map(contacts)
    C = block_halfspaces(contacts, cone_edges, planar)
    points = np.array([c.oMc.translation for c in contacts])
    return solve_forces(
        G,
        C,
        lambda: block_edges(contacts, cone_edges, planar),  # for the certificate only
        external_wrench,
        points,
        planar,
        feasibility_tol,
        settings,
        solver,
    )
