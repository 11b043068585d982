"""The settings of Pinocchio's constraint solvers, shared by the dynamics modules (internal)."""

from __future__ import annotations

from typing import Any

__all__ = ["solver_settings"]


def solver_settings(settings: Any, tol: float, max_iterations: int) -> Any:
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
