"""Grasp maps: from contact forces to the net wrench on the object (seed problems 2-3, MLS §5.2).

With contacts :math:`c_1, \\dots, c_n` and stacked contact forces
:math:`f = [f_{c_1}; \\dots; f_{c_n}]`, the net wrench on the object, in the object frame o with torques
about its origin, is :math:`F_o = G f` with the grasp map (seed eq. 13)

.. math::

    G = \\begin{bmatrix} \\mathrm{Ad}^T_{g_{oc_1}^{-1}} B_{c_1} & \\cdots &
        \\mathrm{Ad}^T_{g_{oc_n}^{-1}} B_{c_n} \\end{bmatrix} \\in \\mathbb{R}^{6 \\times \\sum_i m_i}.

The seed writes the blocks :math:`\\mathrm{Ad}^T_{g_{oc_i}}`; the matrix meant is the wrench transform
of eq. (4), :math:`[[R, 0], [\\hat p R, R]]` with :math:`(p, R) = g_{oc_i}`, which is
:math:`\\mathrm{Ad}^T` of :math:`g_{oc_i}^{-1}` (see :mod:`pingrasp.core.spatial`).

**Planar grasps.** When every contact point lies in the object's x-y plane and every normal in that
plane, the object's motions of interest are the planar twists :math:`(v_x, v_y, \\omega_z)`, and the
wrench components that do work on them are :math:`(f_x, f_y, \\tau_z)`: rows 0, 1 and 5 of G
(:data:`PLANAR_ROWS`). The other rows :math:`(f_z, \\tau_x, \\tau_y)` act out of the plane and are
taken by whatever keeps the object in it. All columns are kept, so the blocks still line up with the
contact forces and their friction cones: a force along the object's z axis (the out-of-plane tangent of
a frictional contact) and a soft finger's moment about an in-plane normal map to zero planar wrench,
and the projection of the 3-D Coulomb cone onto the in-plane (tangent, normal) pair is exactly the
planar cone :math:`|f_t| \\le \\mu f_n`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from .._validation import as_array, as_unit_vectors, check_points
from ..errors import (
    EmptyGraspError,
    InvalidNormalError,
    NotPlanarError,
    ShapeError,
)
from ..tolerances import NORM_TOL, PLANAR_TOL
from .contact import Contact, ContactModel, basis_rows, check_contacts, tangent_basis

__all__ = [
    "PLANAR_ROWS",
    "PLANAR_TOL",
    "batch_contact_rotations",
    "batch_grasp_map",
    "grasp_map",
    "planar_grasp_map",
    "scale_torques",
    "torque_rows",
]

#: Rows of the spatial wrench :math:`[f_x, f_y, f_z, \tau_x, \tau_y, \tau_z]` kept for a planar grasp.
PLANAR_ROWS = (0, 1, 5)


def torque_rows(planar: bool) -> slice:
    """The rows of a wrench that hold torques: 3-5 spatial, 2 planar."""
    return slice(2, 3) if planar else slice(3, 6)


def scale_torques(
    wrenches: np.ndarray, torque_scale: float | np.ndarray, planar: bool
) -> np.ndarray:
    """A copy of wrenches (d, ...) with the torque rows multiplied by ``torque_scale`` [1/m].

    ``torque_scale`` may also be an array broadcasting against the trailing axes (one per grasp).
    """
    scaled = np.array(wrenches, dtype=np.float64)
    scaled[torque_rows(planar)] *= torque_scale
    return scaled


def _check_planar(points: np.ndarray, normals: np.ndarray, tol: float) -> None:
    """Raise :class:`NotPlanarError` for the first contact out of the x-y plane (arrays (..., 3))."""
    off = (np.abs(points[..., 2]) > tol) | (np.abs(normals[..., 2]) > tol)
    if off.any():
        index = tuple(np.argwhere(off)[0])
        raise NotPlanarError(index[-1], points[index][2], normals[index][2], tol)


def batch_contact_rotations(
    inward_normals: npt.ArrayLike, x_axes: npt.ArrayLike | None = None
) -> np.ndarray:
    """Contact-frame rotations (..., 3, 3) ``[x, y, n]`` for unit normals (..., 3).

    Without ``x_axes``: :func:`~pingrasp.tangent_basis`. With them: x is the hint projected onto the
    tangent plane and normalised, :math:`y = n \\times x` (as :func:`~pingrasp.contact_frame`).

    Raises:
        InvalidNormalError: a hint is parallel to its normal (or zero).
    """
    normals = np.asarray(inward_normals, dtype=np.float64)
    normals = normals / np.linalg.norm(normals, axis=-1, keepdims=True)
    if x_axes is None:
        return tangent_basis(normals)
    x_axes = as_array(x_axes, normals.shape, "x_axes")
    x = x_axes - normals * np.einsum("...i,...i->...", normals, x_axes)[..., None]
    norms = np.linalg.norm(x, axis=-1)
    bad = norms <= NORM_TOL * np.maximum(1.0, np.linalg.norm(x_axes, axis=-1))
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        raise InvalidNormalError(
            f"x_axes{list(index)} is parallel to its inward normal (or zero); give a direction with "
            "a component in the tangent plane",
            normal=normals[index],
            norm=1.0,
        )
    x = x / norms[..., None]
    x = x - normals * np.einsum("...i,...i->...", normals, x)[..., None]  # second pass, as one
    x = x / np.linalg.norm(x, axis=-1, keepdims=True)
    return np.stack([x, np.cross(normals, x), normals], axis=-1)


def grasp_map(contacts: Sequence[Contact]) -> np.ndarray:
    """The grasp map :math:`G` of a list of contacts (seed eq. 13), for any mix of contact models.

    Each block is Pinocchio's dual action of :math:`g_{oc_i}` (``oMc.toDualActionMatrix()``, the
    matrix of ``oMc.act`` on ``pin.Force``) restricted to the columns of the wrench basis.

    Args:
        contacts: the contacts, each with its frame ``oMc`` in the object frame.

    Returns:
        Array of shape (6, sum of m_i): column blocks in the order of ``contacts``.

    Raises:
        EmptyGraspError: ``contacts`` is empty.
        InvalidTypeError: an element is not a :class:`~pingrasp.Contact`.
    """
    contacts = check_contacts(contacts)
    return np.concatenate(
        [c.oMc.toDualActionMatrix()[:, _COLUMNS[c.contact_model._value_]] for c in contacts], axis=1
    )


#: The wrench-basis columns of each model, by name, as an index (a slice where contiguous).
_COLUMNS = {
    model.value: slice(rows[0], rows[-1] + 1)
    if rows == tuple(range(rows[0], rows[-1] + 1))
    else list(rows)
    for model, rows in ((m, basis_rows(m)) for m in ContactModel)
}


def planar_grasp_map(contacts: Sequence[Contact], *, tol: float = PLANAR_TOL) -> np.ndarray:
    """The planar grasp map: rows :data:`PLANAR_ROWS` = :math:`(f_x, f_y, \\tau_z)` of :func:`grasp_map`.

    Args:
        contacts: contacts whose points lie in the object's x-y plane and whose normals lie in it.
        tol: largest accepted :math:`|p_z|` [m] and :math:`|n_z|` [-].

    Returns:
        Array of shape (3, sum of m_i).

    Raises:
        NotPlanarError: a contact is out of the plane.
    """
    contacts = check_contacts(contacts)
    points = np.array([c.oMc.translation for c in contacts])
    normals = np.array([c.oMc.rotation[:, 2] for c in contacts])
    _check_planar(points, normals, tol)
    return grasp_map(contacts)[list(PLANAR_ROWS)]


def batch_grasp_map(
    points: npt.ArrayLike,
    inward_normals: npt.ArrayLike,
    contact_model: ContactModel | str | Sequence[ContactModel | str],
    *,
    planar: bool = False,
    tol: float = PLANAR_TOL,
    x_axes: npt.ArrayLike | None = None,
) -> np.ndarray:
    """Grasp maps of many grasps at once, from contact points and inward normals.

    Grasp b has contacts ``points[b, i]`` with normals ``inward_normals[b, i]``; its contact frames are
    those of :func:`~pingrasp.contact_frame` (with ``x_axis=x_axes[b, i]`` when given), so
    ``batch_grasp_map(...)[b]`` equals ``grasp_map([Contact.from_point_normal(p, n, model, mu,
    x_axis=a) ...])``.

    Without ``x_axes`` the tangent axes come from :func:`~pingrasp.tangent_basis`, a fixed function of
    the normal: they do not turn with the object when points and normals are rotated, so pyramid
    edges (and, near the closure boundary, verdicts) can change under a rigid motion. Give x axes
    that move with the object (e.g. ``R @ a`` for a fixed a) to make rebuilt frames follow it.
    For each contact,

    .. math::

        \\mathrm{Ad}^T_{g_{oc}^{-1}} B_c = \\begin{bmatrix} R & 0 \\\\ \\hat p R & R
        \\end{bmatrix} B_c.

    Args:
        points: contact points in the object frame, shape (B, n, 3) [m].
        inward_normals: unit inward normals, shape (B, n, 3) [-].
        contact_model: one contact model for every contact, or a sequence of n models (one per contact index,
            the same in every grasp).
        planar: keep only rows :data:`PLANAR_ROWS` (the contacts must then be planar).
        tol: planarity tolerance, as in :func:`planar_grasp_map`.
        x_axes: optional x-axis hints, shape (B, n, 3), projected onto each tangent plane.

    Returns:
        Array of shape (B, 6, sum of m_i), or (B, 3, sum of m_i) when ``planar``.
    """
    from ._compiled import tangent_grasp_maps

    points = check_points(points, (None, None, 3), "points")
    normals = as_array(inward_normals, (None, None, 3), "inward_normals")
    if normals.shape != points.shape:
        raise ShapeError("inward_normals", f"{points.shape} (the shape of points)", normals.shape)
    num_grasps, num_contacts, _ = points.shape
    if num_contacts == 0:
        raise EmptyGraspError("the grasps have no contacts (points has shape (B, 0, 3))")
    if isinstance(contact_model, ContactModel | str):
        models = [ContactModel.parse(contact_model)] * num_contacts
    else:
        models = [ContactModel.parse(m) for m in contact_model]
        if len(models) != num_contacts:
            raise ShapeError("model", f"a single model or ({num_contacts},) models", (len(models),))
    normals = as_unit_vectors(normals, "inward_normals")
    if planar:
        _check_planar(points, normals, tol)

    if x_axes is not None:
        x_axes = as_array(x_axes, points.shape, "x_axes")
    elif len(set(models)) == 1:
        # The common case, compiled (pingrasp.core._compiled): the same formulas, without the
        # array temporaries.
        G = tangent_grasp_maps(points, normals, basis_rows(models[0]))
        return G[:, list(PLANAR_ROWS)] if planar else G
    rotations = batch_contact_rotations(normals, x_axes)  # (B, n, 3, 3)
    if len(set(models)) == 1:
        # One model for all contacts: the selected columns of [[R, 0], [p^ R, R]] written straight
        # into G (B, 6, n, m), column j of p^ R being p x R e_j.
        px, py, pz = points[..., 0, None], points[..., 1, None], points[..., 2, None]
        arm = np.empty_like(rotations)  # p^ R
        arm[..., 0, :] = py * rotations[..., 2, :] - pz * rotations[..., 1, :]
        arm[..., 1, :] = pz * rotations[..., 0, :] - px * rotations[..., 2, :]
        arm[..., 2, :] = px * rotations[..., 1, :] - py * rotations[..., 0, :]
        columns = list(basis_rows(models[0]))
        G = np.empty((num_grasps, 6, num_contacts, len(columns)))
        for c, col in enumerate(columns):
            if col < 3:
                G[:, :3, :, c] = np.swapaxes(rotations[..., :, col], 1, 2)
                G[:, 3:, :, c] = np.swapaxes(arm[..., :, col], 1, 2)
            else:
                G[:, :3, :, c] = 0.0
                G[:, 3:, :, c] = np.swapaxes(rotations[..., :, col - 3], 1, 2)
        grasp_maps = G.reshape(num_grasps, 6, num_contacts * len(columns))
        return grasp_maps[:, list(PLANAR_ROWS)] if planar else grasp_maps
    # Wrench transform [[R, 0], [p^ R, R]]: column j of p^ R is p x R e_j.
    transforms = np.zeros((num_grasps, num_contacts, 6, 6))
    transforms[..., :3, :3] = rotations
    transforms[..., 3:, 3:] = rotations
    transforms[..., 3:, :3] = np.cross(
        points[:, :, None, :], np.swapaxes(rotations, -1, -2)
    ).swapaxes(-1, -2)
    blocks = [transforms[:, i][:, :, list(basis_rows(m))] for i, m in enumerate(models)]
    grasp_maps = np.concatenate(blocks, axis=-1)
    return grasp_maps[:, list(PLANAR_ROWS)] if planar else grasp_maps
