"""The core algebra: spatial transforms (seed problem 1), contact models and frames, grasp maps
(problems 2-3), the wrench conditioning and the torque-scale rule.
"""

from __future__ import annotations

from .contact import Contact as Contact
from .contact import ContactModel as ContactModel
from .contact import basis_rows as basis_rows
from .contact import check_contacts as check_contacts
from .contact import contact_frame as contact_frame
from .contact import friction_cone_edges as friction_cone_edges
from .contact import in_friction_cone as in_friction_cone
from .contact import tangent_basis as tangent_basis
from .contact import wrench_basis as wrench_basis
from .grasp import PLANAR_ROWS as PLANAR_ROWS
from .grasp import PLANAR_TOL as PLANAR_TOL
from .grasp import batch_contact_rotations as batch_contact_rotations
from .grasp import batch_grasp_map as batch_grasp_map
from .grasp import grasp_map as grasp_map
from .grasp import planar_grasp_map as planar_grasp_map
from .grasp import scale_torques as scale_torques
from .grasp import torque_rows as torque_rows
from .grasp_batch import GraspBatch as GraspBatch
from .grasp_batch import GraspGroup as GraspGroup
from .scaling import TORQUE_SCALE_RULE as TORQUE_SCALE_RULE
from .scaling import grasp_radius as grasp_radius
from .scaling import object_torque_scale as object_torque_scale
from .scaling import torque_scale_of as torque_scale_of
from .scaling import torque_scales as torque_scales
from .spatial import SKEW_TOL as SKEW_TOL
from .spatial import adjoint as adjoint
from .spatial import hat as hat
from .spatial import transform_wrench as transform_wrench
from .spatial import vee as vee
from .spatial import wrench_transform as wrench_transform

__all__ = [
    "PLANAR_ROWS",
    "PLANAR_TOL",
    "SKEW_TOL",
    "TORQUE_SCALE_RULE",
    "Contact",
    "ContactModel",
    "GraspBatch",
    "GraspGroup",
    "adjoint",
    "basis_rows",
    "batch_contact_rotations",
    "batch_grasp_map",
    "check_contacts",
    "contact_frame",
    "friction_cone_edges",
    "grasp_map",
    "grasp_radius",
    "hat",
    "in_friction_cone",
    "object_torque_scale",
    "planar_grasp_map",
    "scale_torques",
    "tangent_basis",
    "torque_rows",
    "torque_scale_of",
    "torque_scales",
    "transform_wrench",
    "vee",
    "wrench_basis",
    "wrench_transform",
]
