"""Contact models, wrench bases, friction cones and contact frames (seed problem 2, MLS §5.2).

A contact frame c sits at the contact point on the object's surface, with its **z axis along the
inward surface normal** (pointing into the object), so that a finger pushing on the object applies a
positive normal force :math:`f_z`. The wrench the finger applies to the object, expressed in c, is

.. math::

    F_c = B_c f_c, \\qquad f_c \\in FC_c,

with the wrench basis :math:`B_c \\in \\mathbb{R}^{6 \\times m}` and friction cone :math:`FC_c` of the
contact model:

=================  ===  =====================================================================
model              m    friction cone :math:`FC_c`
=================  ===  =====================================================================
FRICTIONLESS       1    :math:`f_1 \\ge 0` (seed eq. 22)
POINT_FRICTION     3    :math:`\\sqrt{f_1^2 + f_2^2} \\le \\mu f_3` (seed eq. 18)
SOFT_FINGER        4    :math:`\\sqrt{f_1^2 + f_2^2} \\le \\mu f_3,\\ |f_4| \\le \\gamma f_3` (MLS 5.2)
=================  ===  =====================================================================

where :math:`\\mu` is the Coulomb friction coefficient and :math:`\\gamma` (``torsion_mu``) the
torsional friction coefficient [m] of the soft finger: :math:`f_4` is the moment about the normal.
"""

from __future__ import annotations

import enum
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .._validation import (
    as_array,
    as_unit_vectors,
    check_edge_count,
    check_friction,
    check_nonnegative,
    check_points,
    check_se3,
)
from ..errors import (
    EmptyGraspError,
    InvalidNormalError,
    InvalidTypeError,
    UnknownContactModelError,
)
from ..tolerances import NORM_TOL

__all__ = [
    "Contact",
    "ContactModel",
    "basis_rows",
    "check_contacts",
    "contact_frame",
    "friction_cone_edges",
    "in_friction_cone",
    "tangent_basis",
    "wrench_basis",
]


class ContactModel(enum.Enum):
    """The contact models of MLS §5.2, by the number ``m`` of contact-force components."""

    #: Frictionless point contact: a normal force only, :math:`m = 1` (seed eq. 8).
    FRICTIONLESS = "frictionless"
    #: Point contact with Coulomb friction: a force in the friction cone, :math:`m = 3` (seed eq. 9).
    POINT_FRICTION = "point_friction"
    #: Soft finger: a point contact with friction plus a torsional moment about the normal, m = 4.
    SOFT_FINGER = "soft_finger"

    @property
    def m(self) -> int:
        """Number of contact-force components (columns of the wrench basis)."""
        return len(_BASIS_ROWS[self])

    @classmethod
    def parse(cls, value: ContactModel | str) -> ContactModel:
        """Return the model named by ``value`` (a member, or its value such as ``"soft_finger"``).

        Raises:
            UnknownContactModelError: ``value`` names no model; the error lists the valid names.
        """
        if isinstance(value, cls):
            return value
        if isinstance(value, str):
            if value in _BY_VALUE:  # the exact names: no normalisation needed
                return _BY_VALUE[value]
            key = value.strip().lower().replace("-", "_").replace(" ", "_")
            for member in cls:
                if key in (member.value, member.name.lower()):
                    return member
        raise UnknownContactModelError(value, [member.value for member in cls])


#: Which columns of :math:`I_6` make up each model's wrench basis (``B_c = I_6[:, rows]``).
#: The models by their exact names, for :meth:`ContactModel.parse`'s fast path.
_BY_VALUE = {member.value: member for member in ContactModel}

_BASIS_ROWS = {
    ContactModel.FRICTIONLESS: (2,),
    ContactModel.POINT_FRICTION: (0, 1, 2),
    ContactModel.SOFT_FINGER: (0, 1, 2, 5),
}


def basis_rows(contact_model: ContactModel | str) -> tuple[int, ...]:
    """Rows of the wrench that the contact forces drive: ``B_c = I_6[:, basis_rows(model)]``."""
    return _BASIS_ROWS[ContactModel.parse(contact_model)]


def wrench_basis(contact_model: ContactModel | str) -> np.ndarray:
    """The wrench basis :math:`B_c` of a contact model, in the contact frame.

    .. math::

        B_{\\text{frictionless}} = e_3, \\quad
        B_{\\text{point}} = \\begin{bmatrix} I_3 \\\\ 0_{3 \\times 3} \\end{bmatrix}, \\quad
        B_{\\text{soft}} = \\begin{bmatrix} I_3 & 0 \\\\ 0_{3 \\times 3} & e_3 \\end{bmatrix}

    (seed eq. 8 and 9; MLS eq. 5.7 for the soft finger).

    Args:
        contact_model: a :class:`ContactModel` or its name.

    Returns:
        Array of shape (6, m).
    """
    return np.eye(6)[:, list(basis_rows(contact_model))]


def in_friction_cone(
    f: np.ndarray,
    contact_model: ContactModel | str,
    mu: float,
    torsion_mu: float = 0.0,
    *,
    tol: float = 0.0,
) -> bool | np.ndarray:
    """Whether contact forces lie in the model's friction cone :math:`FC_c`.

    .. math::

        \\text{frictionless: } f_1 \\ge 0; \\quad
        \\text{point: } \\sqrt{f_1^2 + f_2^2} \\le \\mu f_3; \\quad
        \\text{soft: } \\sqrt{f_1^2 + f_2^2} \\le \\mu f_3,\\ |f_4| \\le \\gamma f_3

    Args:
        f: contact force(s) in the contact frame, shape (m,) or (N, m) [N, N m].
        contact_model: the contact model.
        mu: Coulomb friction coefficient :math:`\\mu` [-] (unused for FRICTIONLESS).
        torsion_mu: torsional friction coefficient :math:`\\gamma` [m] (SOFT_FINGER only).
        tol: slack allowed on each inequality [N]: a force counts as inside when every
            inequality holds within ``tol``.

    Returns:
        A bool for shape (m,), a bool array of shape (N,) for shape (N, m).
    """
    contact_model = ContactModel.parse(contact_model)
    mu = check_friction(mu, "mu")
    torsion_mu = check_friction(torsion_mu, "torsion_mu")
    tol = check_nonnegative(tol, "tol", "[N]")
    f = np.asarray(f, dtype=np.float64)
    single = f.ndim == 1
    f = as_array(np.atleast_2d(f), (None, contact_model.m), "f")
    normal = f[:, 0] if contact_model is ContactModel.FRICTIONLESS else f[:, 2]
    inside = normal >= -tol
    if contact_model is not ContactModel.FRICTIONLESS:
        inside &= np.hypot(f[:, 0], f[:, 1]) <= mu * normal + tol
    if contact_model is ContactModel.SOFT_FINGER:
        inside &= np.abs(f[:, 3]) <= torsion_mu * normal + tol
    return bool(inside[0]) if single else inside


def friction_cone_edges(
    contact_model: ContactModel | str,
    mu: float,
    num_edges: int = 8,
    torsion_mu: float = 0.0,
    *,
    outer: bool = False,
) -> np.ndarray:
    """Edges (generators) of a polyhedral approximation of the friction cone, for unit normal force.

    For a point contact with friction the j-th edge, :math:`j = 0, \\dots, k-1`, lies at the angle
    :math:`\\theta_j = 2 \\pi j / k` from the contact x axis:

    .. math::

        e_j = [\\mu' \\cos\\theta_j,\\ \\mu' \\sin\\theta_j,\\ 1], \\qquad
        \\mu' = \\mu \\text{ (inner)}, \\quad \\mu' = \\mu / \\cos(\\pi / k) \\text{ (outer)}.

    The inner pyramid (the regular k-gon inscribed in the friction disk) lies inside the Coulomb cone;
    the outer one (the k-gon circumscribed about it) contains it. The soft finger's cone is the product
    of the Coulomb cone and the torsion interval, so its edges are the 2k vectors
    :math:`[e_j; \\pm\\gamma]`. A frictionless contact has the single edge :math:`[1]`.

    Args:
        contact_model: the contact model.
        mu: Coulomb friction coefficient :math:`\\mu` [-].
        num_edges: number of edges k of the friction pyramid (>= 3).
        torsion_mu: torsional friction coefficient :math:`\\gamma` [m] (SOFT_FINGER only).
        outer: return the circumscribed (outer) pyramid instead of the inscribed (inner) one.

    Returns:
        The edges, one per column, shape (m, k') with k' = 1, k or 2k.
    """
    contact_model = ContactModel.parse(contact_model)
    mu = check_friction(mu, "mu")
    torsion_mu = check_friction(torsion_mu, "torsion_mu")
    if contact_model is ContactModel.FRICTIONLESS:
        return np.ones((1, 1))
    num_edges = check_edge_count(num_edges, "num_edges")
    return _pyramid(contact_model, mu, num_edges, torsion_mu, bool(outer)).copy()


@functools.lru_cache(maxsize=4096)
def _pyramid(
    contact_model: ContactModel, mu: float, num_edges: int, torsion_mu: float, outer: bool
) -> np.ndarray:
    """The edges of :func:`friction_cone_edges` (validated arguments), computed once per set."""
    theta = 2.0 * np.pi * np.arange(num_edges) / num_edges
    radius = mu / np.cos(np.pi / num_edges) if outer else mu
    edges = np.stack([radius * np.cos(theta), radius * np.sin(theta), np.ones(num_edges)])
    if contact_model is ContactModel.POINT_FRICTION:
        return edges
    torsion = np.full((1, num_edges), torsion_mu)
    return np.hstack([np.vstack([edges, torsion]), np.vstack([edges, -torsion])])


def tangent_basis(normals: np.ndarray) -> np.ndarray:
    """Rotations whose z axis is each given unit vector: the shortest rotation from e_z to it.

    Duff et al.'s construction (2017) on its positive branch everywhere,

    .. math::

        x = \\left[1 - \\frac{n_x^2}{1 + n_z},\\ -\\frac{n_x n_y}{1 + n_z},\\ -n_x\\right], \\quad
        y = \\left[-\\frac{n_x n_y}{1 + n_z},\\ 1 - \\frac{n_y^2}{1 + n_z},\\ -n_y\\right],

    is a smooth function of the normal on the whole sphere but one point, the **seam**
    :math:`n = -e_z` (a normal straight down the object's z axis), where it takes Duff's negative
    branch, :math:`x = e_x, y = -e_y`. Horizontal normals (side grasps), and normals that differ by
    float noise anywhere but at the seam, get tangent axes that differ by as little. Below
    :math:`n_z = -1/2` the formula loses :math:`\\sim 10^{-16} / (1 + n_z)` of orthogonality, so
    there x is projected onto the tangent plane once more and y = n x x (frames orthonormal to
    rounding everywhere). Deterministic: a frame built twice from one normal is the same frame.

    Args:
        normals: unit vectors of shape (..., 3) (not checked here).

    Returns:
        Rotation matrices of shape (..., 3, 3) with columns :math:`[x, y, n]`, :math:`x \\times y = n`.
    """
    nx, ny, nz = normals[..., 0], normals[..., 1], normals[..., 2]
    sign = np.where(nz > -1.0, 1.0, -1.0)
    a = -1.0 / (sign + nz)
    b = nx * ny * a
    x = np.stack([1.0 + sign * nx * nx * a, sign * b, -sign * nx], axis=-1)
    y = np.stack([b, sign + ny * ny * a, -ny], axis=-1)
    low = nz < -0.5
    if np.any(low):  # (component by component, as _tangent_basis_one: the same numbers)
        mx, my, mz = nx[low], ny[low], nz[low]
        x0, x1, x2 = x[low][..., 0], x[low][..., 1], x[low][..., 2]
        dot = x0 * mx + x1 * my + x2 * mz
        x0, x1, x2 = x0 - dot * mx, x1 - dot * my, x2 - dot * mz
        length = np.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
        x0, x1, x2 = x0 / length, x1 / length, x2 / length
        x[low] = np.stack([x0, x1, x2], axis=-1)
        y[low] = np.stack([my * x2 - mz * x1, mz * x0 - mx * x2, mx * x1 - my * x0], axis=-1)
    return np.stack([x, y, normals], axis=-1)


def _tangent_basis_one(nx: float, ny: float, nz: float) -> np.ndarray:
    """:func:`tangent_basis` of one normal, on plain floats (the same formulas, in the same order)."""
    sign = 1.0 if nz > -1.0 else -1.0
    a = -1.0 / (sign + nz)
    b = nx * ny * a
    x0, x1, x2 = 1.0 + sign * nx * nx * a, sign * b, -sign * nx
    y0, y1, y2 = b, sign + ny * ny * a, -ny
    if nz < -0.5:
        dot = x0 * nx + x1 * ny + x2 * nz
        x0, x1, x2 = x0 - dot * nx, x1 - dot * ny, x2 - dot * nz
        length = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
        x0, x1, x2 = x0 / length, x1 / length, x2 / length
        y0, y1, y2 = ny * x2 - nz * x1, nz * x0 - nx * x2, nx * x1 - ny * x0
    return np.array([[x0, y0, nx], [x1, y1, ny], [x2, y2, nz]])


def contact_frame(
    point: npt.ArrayLike, inward_normal: npt.ArrayLike, x_axis: npt.ArrayLike | None = None
) -> pin.SE3:
    """The contact frame :math:`g_{oc}` at a surface point: origin at the point, z along the normal.

    Args:
        point: contact point in the object frame, shape (3,) [m].
        inward_normal: unit surface normal pointing into the object, shape (3,) [-].
        x_axis: optional direction for the frame's x axis, shape (3,); it is projected onto the
            tangent plane. Without it the tangent axes come from :func:`tangent_basis`.

    Returns:
        ``oMc``, the placement of the contact frame in the object frame; its rotation is
        :math:`[x, y, n]` with :math:`x \\times y = n` (right-handed).

    Raises:
        InvalidNormalError: the normal is zero or not of unit length, or ``x_axis`` is parallel to it.
    """
    point = check_points(point, (3,), "point")
    normal = as_unit_vectors(as_array(inward_normal, (3,), "inward_normal"), "inward_normal")
    if x_axis is None:
        return pin.SE3(_tangent_basis_one(*normal.tolist()), point)
    x_axis = as_array(x_axis, (3,), "x_axis")
    x = x_axis - normal * (normal @ x_axis)
    norm = float(np.linalg.norm(x))
    if norm <= NORM_TOL * max(1.0, float(np.linalg.norm(x_axis))):
        raise InvalidNormalError(
            "x_axis is parallel to the inward normal (or zero); give a direction with a component "
            "in the tangent plane",
            normal=normal,
            norm=1.0,
        )
    x /= norm
    # A second Gram-Schmidt pass: when the hint is nearly along the normal, the first leaves an
    # error of rounding / norm in x . n.
    x -= normal * (normal @ x)
    x /= np.linalg.norm(x)
    return pin.SE3(np.column_stack([x, np.cross(normal, x), normal]), point)


@dataclass(frozen=True, eq=False)
class Contact:
    """A contact on an object: its frame, model and friction coefficients.

    Attributes:
        oMc: placement of the contact frame c in the object frame o (MLS :math:`g_{oc}`); its z axis
            is the inward surface normal. Stored as a copy.
        contact_model: the contact model (a :class:`ContactModel` or its name).
        mu: Coulomb friction coefficient :math:`\\mu` [-] (ignored by FRICTIONLESS).
        torsion_mu: torsional friction coefficient :math:`\\gamma` [m] (SOFT_FINGER only).
    """

    oMc: pin.SE3
    contact_model: ContactModel
    mu: float
    torsion_mu: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "oMc", check_se3(self.oMc, "oMc"))
        check_points(self.oMc.translation, (3,), "oMc.translation")
        object.__setattr__(self, "contact_model", ContactModel.parse(self.contact_model))
        object.__setattr__(self, "mu", check_friction(self.mu, "mu"))
        object.__setattr__(self, "torsion_mu", check_friction(self.torsion_mu, "torsion_mu"))

    @classmethod
    def from_point_normal(
        cls,
        point: npt.ArrayLike,
        inward_normal: npt.ArrayLike,
        contact_model: ContactModel | str,
        mu: float,
        torsion_mu: float = 0.0,
        *,
        x_axis: npt.ArrayLike | None = None,
    ) -> Contact:
        """A contact at ``point`` with inward unit normal ``inward_normal`` (see :func:`contact_frame`)."""
        # contact_frame checked the point and built a proper rotation: only the rest is checked.
        contact = object.__new__(cls)
        object.__setattr__(contact, "oMc", contact_frame(point, inward_normal, x_axis))
        object.__setattr__(contact, "contact_model", ContactModel.parse(contact_model))
        object.__setattr__(contact, "mu", check_friction(mu, "mu"))
        object.__setattr__(contact, "torsion_mu", check_friction(torsion_mu, "torsion_mu"))
        return contact

    @property
    def point(self) -> np.ndarray:
        """Contact point in the object frame, shape (3,) [m]."""
        return self.oMc.translation.copy()

    @property
    def normal(self) -> np.ndarray:
        """Inward unit normal in the object frame (the frame's z axis), shape (3,) [-]."""
        return self.oMc.rotation[:, 2].copy()

    @property
    def m(self) -> int:
        """Number of contact-force components."""
        return self.contact_model.m

    def wrench_basis(self) -> np.ndarray:
        """The wrench basis :math:`B_c` of this contact's model, shape (6, m)."""
        return wrench_basis(self.contact_model)

    def contains(self, f: np.ndarray, *, tol: float = 0.0) -> bool | np.ndarray:
        """Whether contact force(s) ``f`` (shape (m,) or (N, m)) lie in this contact's friction cone."""
        return in_friction_cone(f, self.contact_model, self.mu, self.torsion_mu, tol=tol)

    def _key(self) -> tuple:
        return (
            tuple(self.oMc.homogeneous.ravel().tolist()),
            self.contact_model,
            self.mu,
            self.torsion_mu,
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Contact):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def __repr__(self) -> str:
        p = np.array2string(self.point, precision=4, separator=", ")
        n = np.array2string(self.normal, precision=4, separator=", ")
        return (
            f"Contact(point={p}, normal={n}, contact_model={self.contact_model.value}, mu={self.mu:g}, "
            f"torsion_mu={self.torsion_mu:g})"
        )


def check_contacts(contacts: Sequence[Contact]) -> list[Contact]:
    """The contacts as a list, checked: a non-empty sequence of :class:`Contact`.

    Raises:
        InvalidTypeError: one Contact (not in a list), not a sequence, or an entry that is not a
            Contact.
        EmptyGraspError: no contacts.
    """
    if isinstance(contacts, Contact):
        raise InvalidTypeError(
            "contacts", "a sequence of pingrasp.Contact (wrap one in a list)", contacts
        )
    try:
        contacts = list(contacts)
    except TypeError as exc:
        raise InvalidTypeError("contacts", "a sequence of pingrasp.Contact", contacts) from exc
    if not contacts:
        raise EmptyGraspError("the grasp has no contacts; pass at least one pingrasp.Contact")
    for i, contact in enumerate(contacts):
        if not isinstance(contact, Contact):
            raise InvalidTypeError(f"contacts[{i}]", "a pingrasp.Contact", contact)
    return contacts
