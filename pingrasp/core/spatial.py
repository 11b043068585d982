"""Spatial algebra on Pinocchio: hat/vee, adjoints and wrench transforms (seed problem 1).

Conventions, used everywhere in pingrasp:

- ``aMb`` is the placement of frame b in frame a (Pinocchio's ``oMi``; MLS :math:`g_{ab}`): a point
  with coordinates :math:`x_b` in b has coordinates :math:`x_a = R_{ab} x_b + p_{ab}` in a.
- Twists are :math:`V = [v; \\omega]` and wrenches :math:`F = [f; \\tau]`: linear part first, as in
  ``pin.Motion`` and ``pin.Force`` and in the seed's eq. (3).
- A wrench expressed in frame a has its torque taken about the origin of a.

The wrench transform is the seed's eq. (4),

.. math::

    F_a = \\begin{bmatrix} R_{ab} & 0 \\\\ \\hat p_{ab} R_{ab} & R_{ab} \\end{bmatrix} F_b
        = \\mathrm{Ad}^T_{g_{ab}^{-1}} F_b,

which Pinocchio computes as ``aMb.act(pin.Force(F_b))``. The seed (eq. 6) and MLS write this matrix
:math:`\\mathrm{Ad}^T_{g_{ba}}`, the transpose of the adjoint of :math:`g_{ab}^{-1} = g_{ba}`.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .._validation import as_array, check_se3
from ..errors import InvalidInputError
from ..tolerances import SKEW_TOL

__all__ = [
    "SKEW_TOL",
    "adjoint",
    "hat",
    "transform_wrench",
    "vee",
    "wrench_transform",
]


def hat(p: npt.ArrayLike) -> np.ndarray:
    """The hat operator :math:`\\wedge: \\mathbb{R}^3 \\to so(3)`, :math:`\\hat p x = p \\times x`.

    Args:
        p: vector of shape (3,).

    Returns:
        The skew-symmetric matrix :math:`\\hat p` of shape (3, 3).
    """
    return pin.skew(as_array(p, (3,), "p"))


def vee(S: npt.ArrayLike, *, tol: float = SKEW_TOL) -> np.ndarray:
    """The vee operator, inverse of :func:`hat`.

    Args:
        S: skew-symmetric matrix of shape (3, 3).
        tol: largest accepted :math:`\\|S + S^T\\|_\\infty`, relative to ``max(1, |S|)``.

    Returns:
        The vector :math:`s` of shape (3,) with :math:`\\hat s = S`.

    Raises:
        InvalidInputError: ``S`` is not skew-symmetric.
    """
    S = as_array(S, (3, 3), "S")
    asymmetry = float(np.abs(S + S.T).max())
    if asymmetry > tol * max(1.0, float(np.abs(S).max())):
        raise InvalidInputError(
            f"S is not skew-symmetric (|S + S^T| = {asymmetry:.3g}); vee is defined on so(3) only"
        )
    return pin.unSkew(S)


def adjoint(aMb: pin.SE3) -> np.ndarray:
    """The adjoint :math:`\\mathrm{Ad}_{g_{ab}}` acting on twists :math:`[v; \\omega]` (seed eq. 5).

    .. math::

        \\mathrm{Ad}_{g} = \\begin{bmatrix} R & \\hat p R \\\\ 0 & R \\end{bmatrix}

    It maps a twist expressed in b to the same twist expressed in a: :math:`V_a = \\mathrm{Ad}_{g_{ab}} V_b`.

    Args:
        aMb: placement of frame b in frame a.

    Returns:
        The (6, 6) matrix, Pinocchio's ``aMb.toActionMatrix()``.
    """
    return check_se3(aMb, "aMb").toActionMatrix()


def wrench_transform(aMb: pin.SE3) -> np.ndarray:
    """The matrix that maps a wrench expressed in b to the same wrench expressed in a (seed eq. 4).

    .. math::

        F_a = \\mathrm{Ad}^T_{g_{ab}^{-1}} F_b, \\qquad
        \\mathrm{Ad}^T_{g_{ab}^{-1}} = \\begin{bmatrix} R_{ab} & 0 \\\\ \\hat p_{ab} R_{ab} & R_{ab}
        \\end{bmatrix}

    Args:
        aMb: placement of frame b in frame a.

    Returns:
        The (6, 6) matrix, Pinocchio's dual action ``aMb.toDualActionMatrix()``.
    """
    return check_se3(aMb, "aMb").toDualActionMatrix()


def transform_wrench(aMb: pin.SE3, F_b: npt.ArrayLike) -> np.ndarray:
    """Express in frame a a wrench given in frame b, with Pinocchio's SE(3) action on forces.

    .. math::

        f_a = R_{ab} f_b, \\qquad \\tau_a = R_{ab} \\tau_b + p_{ab} \\times R_{ab} f_b

    Args:
        aMb: placement of frame b in frame a.
        F_b: wrench :math:`[f; \\tau]` in frame b, shape (6,) [N, N m].

    Returns:
        The wrench in frame a, shape (6,) [N, N m].
    """
    aMb = check_se3(aMb, "aMb")
    return aMb.act(pin.Force(as_array(F_b, (6,), "F_b"))).vector.copy()
