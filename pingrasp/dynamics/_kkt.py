"""Numerics shared by the dynamics modules (internal): the KKT solve of the constrained dynamics
of a particle and of a grasp, and the settings of Pinocchio's constraint solvers."""

from __future__ import annotations

import numpy as np

from ..errors import DynamicsError

__all__ = ["solve_kkt", "solver_settings"]


def solve_kkt(
    M: np.ndarray, A: np.ndarray, rhs_q: np.ndarray, rhs_c: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    n, k = M.shape[0], A.shape[0]
    K = np.block([[M, A.T], [A, np.zeros((k, k))]])
    try:
        solution = np.linalg.solve(K, np.concatenate([rhs_q, rhs_c]))
    except np.linalg.LinAlgError as exc:
        raise DynamicsError(
            "the KKT matrix [[M, A^T], [A, 0]] is singular: the constraints are redundant or "
            "M is not positive definite"
        ) from exc
    return solution[:n], solution[n:]


def solver_settings(settings, tol: float, max_iterations: int):
    """Pinocchio's ADMM or PGS settings with every feasibility and complementarity tolerance,
    absolute and relative, at ``tol``, and the iteration limit; returns them."""
    for name in (
        "absolute_feasibility_tol",
        "relative_feasibility_tol",
        "absolute_complementarity_tol",
        "relative_complementarity_tol",
    ):
        setattr(settings, name, tol)
    settings.max_iterations = max_iterations
    return settings
