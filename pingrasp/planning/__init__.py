"""Finding grasps: contact samplers (antipodal and n-contact), the grasp planner, and the
robustness of a hand grasp to the object's pose."""

from __future__ import annotations

from .planner import MAX_PENETRATION as MAX_PENETRATION
from .planner import METRICS as METRICS
from .planner import GraspPlan as GraspPlan
from .planner import PlannedGrasp as PlannedGrasp
from .planner import plan_grasps as plan_grasps
from .planner import random_grasps as random_grasps
from .robustness import robust_quality_in_scene as robust_quality_in_scene
from .sampling import antipodal as antipodal
from .sampling import sample_contacts as sample_contacts
from .sampling import surface_samples as surface_samples

__all__ = [
    "MAX_PENETRATION",
    "METRICS",
    "GraspPlan",
    "PlannedGrasp",
    "antipodal",
    "plan_grasps",
    "random_grasps",
    "robust_quality_in_scene",
    "sample_contacts",
    "surface_samples",
]
