"""Dynamics: hand-object grasp dynamics against Pinocchio, and the frictional hold simulation on
Pinocchio 4's constraint solvers (the seed's particle with Lagrange multipliers, problem 6, is in
:mod:`pingrasp.textbook.lagrange`).
"""

from __future__ import annotations

from ._mujoco import mesh_data as mesh_data
from ._mujoco import mujoco_spec as mujoco_spec
from .grasp_dynamics import GraspDynamics as GraspDynamics
from .grasp_dynamics import grasp_dynamics as grasp_dynamics
from .grasp_dynamics import holding_torques as holding_torques
from .grasp_dynamics import pinocchio_constraint_dynamics as pinocchio_constraint_dynamics
from .grasp_dynamics import pinocchio_contact_dynamics as pinocchio_contact_dynamics
from .hold import ENGINES as ENGINES
from .hold import HOLD_DIRECTIONS as HOLD_DIRECTIONS
from .hold import PROTOCOLS as PROTOCOLS
from .hold import HoldPhase as HoldPhase
from .hold import HoldResult as HoldResult
from .hold import HoldSettings as HoldSettings
from .hold import grasp_configurations as grasp_configurations
from .hold import simulate_hold as simulate_hold
from .margin import HoldMargin as HoldMargin
from .margin import hold_margin as hold_margin
from .simulation import ContactSimulator as ContactSimulator
from .simulation import SimContacts as SimContacts
from .simulation import SimStep as SimStep

__all__ = [
    "ENGINES",
    "HOLD_DIRECTIONS",
    "PROTOCOLS",
    "ContactSimulator",
    "GraspDynamics",
    "HoldMargin",
    "HoldPhase",
    "HoldResult",
    "HoldSettings",
    "SimContacts",
    "SimStep",
    "grasp_configurations",
    "grasp_dynamics",
    "hold_margin",
    "holding_torques",
    "mesh_data",
    "mujoco_spec",
    "pinocchio_constraint_dynamics",
    "pinocchio_contact_dynamics",
    "simulate_hold",
]
