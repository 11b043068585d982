"""pingrasp: grasp analysis on Pinocchio (Murray, Li and Sastry, ch. 5-6).

Conventions (stated once, kept everywhere):

- ``aMb`` is the placement of frame b in frame a (MLS :math:`g_{ab}`), a ``pin.SE3``.
- Twists are ``[v; w]`` and wrenches ``[f; tau]``: linear part first, as in ``pin.Motion`` and
  ``pin.Force``.
- A contact frame's z axis is the inward surface normal (pointing into the object); contact frames
  are expressed in the object frame (``oMc``).
- SI units: metres, newtons, newton-metres, radians.

The viewer (``pingrasp.viz.viewer``) is optional and not imported here.
"""

from . import dynamics as dynamics
from . import textbook as textbook
from ._qp import SolverSettings
from ._version import __version__
from .analysis.batch import BatchForces, GraspScores, batch_optimal_contact_forces, score_grasps
from .analysis.closure import ClosureResult, force_closure, positively_spans, primitive_wrenches
from .analysis.forces import ForceResult, optimal_contact_forces
from .analysis.manipulation import (
    InternalForces,
    ManipulabilityEllipsoids,
    internal_forces,
    is_manipulable,
    manipulability_ellipsoids,
)
from .analysis.min_weight import MinWeight, min_weight
from .analysis.quality import EpsilonResult, ferrari_canny, gws_volume, isotropy, min_singular_value
from .analysis.robust import (
    DEXNET_DEFAULTS,
    DEXNET_OBJECT_DEFAULTS,
    ClosureTolerance,
    RobustQuality,
    closure_tolerances,
    robust_quality,
)
from .core.contact import (
    Contact,
    ContactModel,
    contact_frame,
    friction_cone_edges,
    in_friction_cone,
    tangent_basis,
    wrench_basis,
)
from .core.grasp import PLANAR_ROWS, batch_grasp_map, grasp_map, planar_grasp_map
from .core.grasp_batch import GraspBatch
from .core.scaling import TORQUE_SCALE_RULE, grasp_radius, object_torque_scale, torque_scales
from .core.spatial import adjoint, hat, transform_wrench, vee, wrench_transform
from .dataset import DatasetRun, find_objects, plan_dataset, read_table
from .dynamics.hold import (
    ENGINES,
    HOLD_DIRECTIONS,
    PROTOCOLS,
    HoldPhase,
    HoldResult,
    HoldSettings,
    simulate_hold,
)
from .dynamics.margin import HoldMargin, hold_margin
from .dynamics.simulation import ContactSimulator
from .errors import (
    CommandError,
    DynamicsError,
    EmptyGraspError,
    FrameNotFoundError,
    GraspFileError,
    HullError,
    InvalidFrictionError,
    InvalidInputError,
    InvalidNormalError,
    InvalidPoseError,
    InvalidTypeError,
    ModelError,
    NonFiniteError,
    NotOnSurfaceError,
    NotPlanarError,
    PenetrationError,
    PingraspError,
    ShapeError,
    SimulationError,
    SingularChartError,
    SolverError,
    UnknownContactModelError,
    UnknownOptionError,
    ViewerError,
)
from .exchange import grasp_from_qpos, load_grasps, save_grasps
from .planning.planner import GraspPlan, PlannedGrasp, plan_grasps
from .planning.robustness import robust_quality_in_scene
from .planning.sampling import sample_contacts, surface_samples
from .report import DynamicsCheck, GraspReport, analyze_grasp
from .scene.closing import PREGRASP_DISTANCE, SQUEEZE_DEPTH
from .scene.hands import SHIPPED_HANDS, Finger, Hand, load_hand
from .scene.scene import Scene, load_scene
from .scene.state import CONTACT_TOL, HandGrasp, SceneContacts, SceneState

__all__ = [
    "CONTACT_TOL",
    "DEXNET_DEFAULTS",
    "DEXNET_OBJECT_DEFAULTS",
    "ENGINES",
    "HOLD_DIRECTIONS",
    "PLANAR_ROWS",
    "PREGRASP_DISTANCE",
    "PROTOCOLS",
    "SHIPPED_HANDS",
    "SQUEEZE_DEPTH",
    "TORQUE_SCALE_RULE",
    "BatchForces",
    "ClosureResult",
    "ClosureTolerance",
    "CommandError",
    "Contact",
    "ContactModel",
    "ContactSimulator",
    "DatasetRun",
    "DynamicsCheck",
    "DynamicsError",
    "EmptyGraspError",
    "EpsilonResult",
    "Finger",
    "ForceResult",
    "FrameNotFoundError",
    "GraspBatch",
    "GraspFileError",
    "GraspPlan",
    "GraspReport",
    "GraspScores",
    "Hand",
    "HandGrasp",
    "HoldMargin",
    "HoldPhase",
    "HoldResult",
    "HoldSettings",
    "HullError",
    "InternalForces",
    "InvalidFrictionError",
    "InvalidInputError",
    "InvalidNormalError",
    "InvalidPoseError",
    "InvalidTypeError",
    "ManipulabilityEllipsoids",
    "MinWeight",
    "ModelError",
    "NonFiniteError",
    "NotOnSurfaceError",
    "NotPlanarError",
    "PenetrationError",
    "PingraspError",
    "PlannedGrasp",
    "RobustQuality",
    "Scene",
    "SceneContacts",
    "SceneState",
    "ShapeError",
    "SimulationError",
    "SingularChartError",
    "SolverError",
    "SolverSettings",
    "UnknownContactModelError",
    "UnknownOptionError",
    "ViewerError",
    "__version__",
    "adjoint",
    "analyze_grasp",
    "batch_grasp_map",
    "batch_optimal_contact_forces",
    "closure_tolerances",
    "contact_frame",
    "ferrari_canny",
    "find_objects",
    "force_closure",
    "friction_cone_edges",
    "grasp_from_qpos",
    "grasp_map",
    "grasp_radius",
    "gws_volume",
    "hat",
    "hold_margin",
    "in_friction_cone",
    "internal_forces",
    "is_manipulable",
    "isotropy",
    "load_grasps",
    "load_hand",
    "load_scene",
    "manipulability_ellipsoids",
    "min_singular_value",
    "min_weight",
    "object_torque_scale",
    "optimal_contact_forces",
    "plan_dataset",
    "plan_grasps",
    "planar_grasp_map",
    "positively_spans",
    "primitive_wrenches",
    "read_table",
    "robust_quality",
    "robust_quality_in_scene",
    "sample_contacts",
    "save_grasps",
    "score_grasps",
    "simulate_hold",
    "surface_samples",
    "tangent_basis",
    "torque_scales",
    "transform_wrench",
    "vee",
    "wrench_basis",
    "wrench_transform",
]
