"""Every tolerance of pingrasp, in one place (as trimesh's ``constants.tol``).

Each is a module constant, named by what it decides, with its unit ([-] for a relative or
dimensionless one); changing one here changes it everywhere. What is left as a literal elsewhere
is not a tolerance: drawing sizes, MuJoCo's physical parameters, finite-difference steps, the
peers' own constants and floors against underflow (``tests/test_layout.py`` checks that no other
small literal hides in the code).

The compiled kernels (numba) fold the ones they read in when they compile, and numba's on-disk
cache does not see a change here: after changing one that a kernel reads (the Gram, Jacobi,
simplex, NNLS, expanding-polytope and cone-gauge ones), delete the kernels' cache
(``find pingrasp -name "*.nbi" -delete -o -name "*.nbc" -delete``) so that they compile again.
"""

from __future__ import annotations

__all__ = [
    "BISECTION_TOL",
    "CERTIFICATE_TOL",
    "CLOSING_RATE_TOL",
    "CLOSING_SQUEEZE_RCOND",
    "CONE_ACTIVE_SHARE",
    "CONE_BALANCE_TOL",
    "CONE_BARRIER_GAP",
    "CONE_GAUGE_NEWTON_TOL",
    "CONE_GAUGE_RESIDUAL",
    "CONE_GAUGE_SINGULAR",
    "CONE_GAUGE_STEP",
    "CONTACT_TOL",
    "DYNAMICS_PROXIMAL_TOL",
    "DYNAMICS_TOL",
    "EPA_COPLANAR",
    "EPA_EXACT",
    "EPA_FLAT",
    "EPA_TOL",
    "EXACT_TOL",
    "FEASIBILITY_TOL",
    "GRAM_FULL_RANK",
    "GRAM_TRUSTED",
    "HOLD_DT_SLACK",
    "HOLD_TOL",
    "INERTIA_SLACK",
    "JACOBI_OFF_DIAGONAL",
    "MARGIN_TOL",
    "MASS_SLACK",
    "MAX_CONTACT_TOL",
    "MAX_REL_GAP",
    "MIN_CONTACT_TOL",
    "MIN_REL_GAP",
    "NNLS_POLISH_RANK",
    "NNLS_RANK",
    "NNLS_ROUNDING",
    "NNLS_ZERO",
    "NORM_TOL",
    "PALM_LOAD_TOL",
    "PALM_POSE_TOL",
    "PLANAR_TOL",
    "QP_EPS",
    "QP_INFEASIBILITY_EPS",
    "RANK_TOL",
    "ROTATION_TOL",
    "ROUNDING",
    "SIMPLEX_PIVOT",
    "SIMPLEX_TIE",
    "SIMPLEX_ZERO",
    "SIMULATION_TOL",
    "SINGULAR_TOL",
    "SKEW_TOL",
    "SURFACE_NEWTON_STEP",
    "SURFACE_TOL",
    "UNIT_NORMAL_TOL",
]

# --- inputs ----------------------------------------------------------------------------------

#: A rotation matrix must satisfy :math:`\|R^T R - I\|_\infty \le` this, and a quaternion have a
#: norm within this of 1 [-] (:mod:`pingrasp._validation`, :mod:`pingrasp.scene`, the hold test).
ROTATION_TOL = 1e-6
#: A unit normal must have a norm within this of 1 [-] (:mod:`pingrasp._validation`).
UNIT_NORMAL_TOL = 1e-6
#: A vector whose norm is at most this (relative to its scale, or absolute for unit-size data)
#: counts as zero: a tangent hint along the normal, a finger joint axis, a split direction [-].
NORM_TOL = 1e-9
#: Contacts whose z components (and normals') are below this are planar [m] (:mod:`pingrasp.core.grasp`).
PLANAR_TOL = 1e-9
#: A matrix is skew-symmetric when :math:`\|A + A^T\|_\infty \le` this [-] (:mod:`pingrasp.core.spatial`).
SKEW_TOL = 1e-9

# --- rounding --------------------------------------------------------------------------------

#: The relative slack that covers rounding in a comparison of computed numbers: joint limits, a
#: touching link at ``tol / 2``, a point on a hull or inside a cone, a Gilbert separation, equal
#: scales in a plot [-].
ROUNDING = 1e-12
#: A Gram matrix :math:`WW^T` whose eigenvalues satisfy :math:`\lambda_{min} > ` this
#: :math:`\lambda_{max}` is clearly of full rank (the cheap screen before the exact SVD test) [-].
GRAM_FULL_RANK = 1e-12
#: Above :math:`\lambda_{min} / \lambda_{max} >` this, :math:`\sigma_{min} = \sqrt{\lambda_{min}}`
#: from the eigenvalues is trusted; below it an SVD decides [-].
GRAM_TRUSTED = 1e-10
#: Cyclic Jacobi rotations stop when the off-diagonal mass is below this times the matrix's [-].
JACOBI_OFF_DIAGONAL = 1e-32

# --- force closure and quality -----------------------------------------------------------------

#: Margin within which a grasp counts as on the boundary of force closure [-]
#: (:func:`~pingrasp.force_closure`, :func:`~pingrasp.score_grasps`).
MARGIN_TOL = 1e-6
#: Relative singular value under which a wrench set (or a matrix) counts as rank deficient [-].
RANK_TOL = 1e-9
#: The exact cones' epsilon is certified to within this relative bracket by default [-]
#: (:mod:`pingrasp.analysis.cones`).
EXACT_TOL = 1e-10
#: The expanding polytope stops when the nearest facet's support equals its offset to this [-].
EPA_TOL = 1e-12
#: A support point within this (relative to the set's size) of a facet's plane is in it [-].
EPA_COPLANAR = 1e-13
#: A support value within this of the facet's offset is exact [-].
EPA_EXACT = 1e-14
#: The exact cones' bracket ``rel_gap`` may be asked from this ... [-]
MIN_REL_GAP = 1e-12
#: ... to this [-].
MAX_REL_GAP = 1e-2
#: The exact cones' barrier stops at this duality gap [-] ...
CONE_BARRIER_GAP = 1e-7
#: ... a section's weight above this share is active [-] ...
CONE_ACTIVE_SHARE = 1e-4
#: ... and a closed-form bracket must balance to this, relative [-].
CONE_BALANCE_TOL = 1e-9
#: A simplex or a facet flatter than this (relative to the set's size) is degenerate [-].
EPA_FLAT = 1e-9

#: The simplex's zero for reduced costs and ratios [-] (:mod:`pingrasp.analysis._simplex`).
SIMPLEX_ZERO = 1e-11
#: Ratios within this are tied (the lower basis index wins, Bland's rule) [-].
SIMPLEX_TIE = 1e-15
#: A pivot or an artificial variable above this is non-zero [-].
SIMPLEX_PIVOT = 1e-9

#: The exact cones' gauge: Newton stops at a decrement below this [-] ...
CONE_GAUGE_NEWTON_TOL = 1e-9
#: ... or at a step below this [-]; ...
CONE_GAUGE_STEP = 1e-14
#: ... a pivot below this times the largest is singular [-]; ...
CONE_GAUGE_SINGULAR = 1e-13
#: ... and the polish stops at a residual below this [-].
CONE_GAUGE_RESIDUAL = 1e-15

# --- forces ----------------------------------------------------------------------------------

#: Contact forces balance the wrench when the residual is below this, relative to it [-]
#: (:func:`~pingrasp.optimal_contact_forces`, :func:`~pingrasp.batch_optimal_contact_forces`).
FEASIBILITY_TOL = 1e-6
#: An infeasibility certificate's wrench must beat rounding by this [-].
CERTIFICATE_TOL = 1e-6
#: The force kernel's QR counts a column dependent below this times the largest diagonal [-] ...
NNLS_RANK = 1e-12
#: ... and its final polish below this [-]; ...
NNLS_POLISH_RANK = 1e-10
#: ... a multiplier within this (relative) of zero is zero [-]; ...
NNLS_ROUNDING = 1e-13
#: ... and a cone row or residual of the conditioned problem above this is non-zero [-].
NNLS_ZERO = 1e-12
#: proxsuite's absolute and relative accuracy (``SolverSettings`` defaults) [-].
QP_EPS = 1e-9
#: proxsuite's primal and dual infeasibility thresholds [-].
QP_INFEASIBILITY_EPS = 1e-14

# --- the scene and closing the hand ------------------------------------------------------------

#: Default contact tolerance: a link within this distance of the surface touches it [m].
CONTACT_TOL = 1e-3
#: The range of ``close_hand``'s contact tolerance [m]: below, coal's distances (about 1e-9 m on
#: meshes) never come that close; above, fingers touch a centimetre away.
MIN_CONTACT_TOL, MAX_CONTACT_TOL = 1e-7, 1e-2
#: Backing the object off the open hand stops when the bracket is this narrow [m].
BISECTION_TOL = 1e-4
#: The squeeze's least-squares solve drops singular values below this times the largest [-].
CLOSING_SQUEEZE_RCOND = 1e-6
#: A contact moves into the object when closing moves it faster than this [m/rad].
CLOSING_RATE_TOL = 1e-9
#: The principal moments satisfy the triangle inequality to this share of the largest [-].
INERTIA_SLACK = 1e-9
#: An object's inertia may exceed what its mass and extent allow by this share (rounding) [-]; a
#: volume its hull's by as much.
MASS_SLACK = 1e-6

# --- dynamics --------------------------------------------------------------------------------

#: Pinocchio's contact solvers: feasibility and complementarity tolerance of the simulator [-].
SIMULATION_TOL = 1e-9
#: The grasp dynamics' constraint solve, against Pinocchio's (:mod:`pingrasp.dynamics.grasp_dynamics`) [-].
DYNAMICS_TOL = 1e-12
#: The accuracy of Pinocchio's proximal constraint solve in the grasp dynamics [-].
DYNAMICS_PROXIMAL_TOL = 1e-14
#: The hold protocols' contact solver tolerance (``HoldSettings.tol``) [-].
HOLD_TOL = 1e-6
#: A palm impulse above this carries load [N s].
PALM_LOAD_TOL = 1e-9
#: The palm poses of a grasp's pregrasp, grasp and squeeze closer than this (each entry of the
#: homogeneous matrices, [m] and [-]) are one pose: the hold test then keeps the palm still.
PALM_POSE_TOL = 1e-9
#: A step or check interval may exceed its bound by this share (rounding in settings) [-].
HOLD_DT_SLACK = 1e-9

# --- the textbook ----------------------------------------------------------------------------

#: A chart is singular where :math:`\|c_u \times c_v\| \le` this times its scale [-]
#: (:mod:`pingrasp.textbook.surfaces`).
SINGULAR_TOL = 1e-9
#: A point within this of a surface is on it [m].
SURFACE_TOL = 1e-9
#: Newton's projection onto a surface stops at a step below this [-].
SURFACE_NEWTON_STEP = 1e-15
