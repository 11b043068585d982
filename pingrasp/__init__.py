"""pingrasp: grasp analysis on Pinocchio (Murray, Li and Sastry, ch. 5-6).

Conventions (stated once, kept everywhere):

- ``aMb`` is the placement of frame b in frame a (MLS :math:`g_{ab}`), a ``pin.SE3``.
- Twists are ``[v; w]`` and wrenches ``[f; tau]``: linear part first, as in ``pin.Motion`` and
  ``pin.Force``.
- A contact frame's z axis is the inward surface normal (pointing into the object); contact frames
  are expressed in the object frame (``oMc``).
- SI units: metres, newtons, newton-metres, radians.

The viewer (``pingrasp.viewer``) is optional and not imported here.
"""

from ._version import __version__
from .contact import (
    Contact,
    ContactModel,
    contact_frame,
    friction_cone_edges,
    in_friction_cone,
    tangent_basis,
    wrench_basis,
)
from .errors import (
    EmptyGraspError,
    InvalidFrictionError,
    InvalidInputError,
    InvalidNormalError,
    InvalidPoseError,
    InvalidTypeError,
    NonFiniteError,
    NotPlanarError,
    PingraspError,
    ShapeError,
    UnknownContactModelError,
)
from .grasp import PLANAR_ROWS, batch_grasp_map, grasp_map, planar_grasp_map
from .spatial import adjoint, hat, transform_wrench, vee, wrench_transform

__all__ = [
    "PLANAR_ROWS",
    "Contact",
    "ContactModel",
    "EmptyGraspError",
    "InvalidFrictionError",
    "InvalidInputError",
    "InvalidNormalError",
    "InvalidPoseError",
    "InvalidTypeError",
    "NonFiniteError",
    "NotPlanarError",
    "PingraspError",
    "ShapeError",
    "UnknownContactModelError",
    "__version__",
    "adjoint",
    "batch_grasp_map",
    "contact_frame",
    "friction_cone_edges",
    "grasp_map",
    "hat",
    "in_friction_cone",
    "planar_grasp_map",
    "tangent_basis",
    "transform_wrench",
    "vee",
    "wrench_basis",
    "wrench_transform",
]
