"""Analysis of a set of contacts: force closure (problem 4), quality metrics, optimal contact forces,
peers' metric conventions, robust and min-weight metrics, manipulability, batches and the exact
compiled kernels (proxsuite stays the solver of record, in ``pingrasp._qp``).
"""

from __future__ import annotations

from ._ladder import SEPARATION_STEPS as SEPARATION_STEPS
from .batch import CHUNK_SIZE as CHUNK_SIZE
from .batch import STATUS_REASONS as STATUS_REASONS
from .batch import STATUSES as STATUSES
from .batch import BatchForces as BatchForces
from .batch import GraspScores as GraspScores
from .batch import batch_optimal_contact_forces as batch_optimal_contact_forces
from .batch import batch_primitive_wrenches as batch_primitive_wrenches
from .batch import score_grasps as score_grasps
from .closure import CONES as CONES
from .closure import MARGIN_TOL as MARGIN_TOL
from .closure import RANK_TOL as RANK_TOL
from .closure import SOLVERS as SOLVERS
from .closure import ClosureResult as ClosureResult
from .closure import ClosureStatus as ClosureStatus
from .closure import force_closure as force_closure
from .closure import planar_edges as planar_edges
from .closure import positively_spans as positively_spans
from .closure import primitive_wrenches as primitive_wrenches
from .conventions import CONVENTIONS as CONVENTIONS
from .conventions import ObjectExtent as ObjectExtent
from .conventions import PeerEpsilon as PeerEpsilon
from .conventions import peer_epsilon as peer_epsilon
from .conventions import peer_wrenches as peer_wrenches
from .forces import CERTIFICATE_TOL as CERTIFICATE_TOL
from .forces import FORCE_QP_ITERATIONS as FORCE_QP_ITERATIONS
from .forces import FORCE_SOLVERS as FORCE_SOLVERS
from .forces import ForceResult as ForceResult
from .forces import cone_halfspaces as cone_halfspaces
from .forces import optimal_contact_forces as optimal_contact_forces
from .manipulation import InternalForces as InternalForces
from .manipulation import ManipulabilityEllipsoids as ManipulabilityEllipsoids
from .manipulation import internal_forces as internal_forces
from .manipulation import is_manipulable as is_manipulable
from .manipulation import manipulability_ellipsoids as manipulability_ellipsoids
from .min_weight import MinWeight as MinWeight
from .min_weight import min_weight as min_weight
from .quality import MAX_L1_WRENCHES as MAX_L1_WRENCHES
from .quality import MAX_LINF_SUMS as MAX_LINF_SUMS
from .quality import NORMS as NORMS
from .quality import EpsilonResult as EpsilonResult
from .quality import ferrari_canny as ferrari_canny
from .quality import gws_volume as gws_volume
from .quality import hull_epsilon as hull_epsilon
from .quality import isotropy as isotropy
from .quality import min_singular_value as min_singular_value
from .robust import DEXNET_DEFAULTS as DEXNET_DEFAULTS
from .robust import DEXNET_OBJECT_DEFAULTS as DEXNET_OBJECT_DEFAULTS
from .robust import ClosureTolerance as ClosureTolerance
from .robust import RobustQuality as RobustQuality
from .robust import closure_tolerances as closure_tolerances
from .robust import perturbed_grasps as perturbed_grasps
from .robust import perturbed_object_poses as perturbed_object_poses
from .robust import robust_quality as robust_quality

__all__ = [
    "CERTIFICATE_TOL",
    "CHUNK_SIZE",
    "CONES",
    "CONVENTIONS",
    "DEXNET_DEFAULTS",
    "DEXNET_OBJECT_DEFAULTS",
    "FORCE_QP_ITERATIONS",
    "FORCE_SOLVERS",
    "MARGIN_TOL",
    "MAX_L1_WRENCHES",
    "MAX_LINF_SUMS",
    "NORMS",
    "RANK_TOL",
    "SEPARATION_STEPS",
    "SOLVERS",
    "STATUSES",
    "STATUS_REASONS",
    "BatchForces",
    "ClosureResult",
    "ClosureStatus",
    "ClosureTolerance",
    "EpsilonResult",
    "ForceResult",
    "GraspScores",
    "InternalForces",
    "ManipulabilityEllipsoids",
    "MinWeight",
    "ObjectExtent",
    "PeerEpsilon",
    "RobustQuality",
    "batch_optimal_contact_forces",
    "batch_primitive_wrenches",
    "closure_tolerances",
    "cone_halfspaces",
    "ferrari_canny",
    "force_closure",
    "gws_volume",
    "hull_epsilon",
    "internal_forces",
    "is_manipulable",
    "isotropy",
    "manipulability_ellipsoids",
    "min_singular_value",
    "min_weight",
    "optimal_contact_forces",
    "peer_epsilon",
    "peer_wrenches",
    "perturbed_grasps",
    "perturbed_object_poses",
    "planar_edges",
    "positively_spans",
    "primitive_wrenches",
    "robust_quality",
    "score_grasps",
]
