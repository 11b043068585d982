"""The KKT solve of constrained dynamics (internal), shared by the grasp dynamics
(:mod:`pingrasp.dynamics.grasp_dynamics`) and the textbook's particle (:mod:`pingrasp.textbook.lagrange`).
"""

from __future__ import annotations

import numpy as np

from .errors import DynamicsError

__all__ = ["solve_kkt"]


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
