"""Seed problem 1: the wrench transform of eq. (4) and the identities around it.

Every matrix is compared with a closed form written out here from R and p (not with the library's own
helpers), on many random poses drawn by hypothesis.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given

import pingrasp as pg

from .strategies import poses, vectors3, wrenches


def skew(p: np.ndarray) -> np.ndarray:
    """The hat matrix written entry by entry."""
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def closed_form_eq4(M: pin.SE3) -> np.ndarray:
    R, p = M.rotation, M.translation
    return np.block([[R, np.zeros((3, 3))], [skew(p) @ R, R]])


def closed_form_adjoint(M: pin.SE3) -> np.ndarray:
    R, p = M.rotation, M.translation
    return np.block([[R, skew(p) @ R], [np.zeros((3, 3)), R]])


# Entries are O(10) to O(100) here; double precision leaves errors near 1e-14 of that.
TOL = 1e-9


@given(vectors3, vectors3)
def test_hat_is_the_cross_product(p, x):
    np.testing.assert_allclose(pg.hat(p) @ x, np.cross(p, x), atol=TOL)
    np.testing.assert_array_equal(pg.hat(p), skew(p))


@given(vectors3)
def test_vee_inverts_hat(p):
    np.testing.assert_array_equal(pg.vee(pg.hat(p)), p)


@given(poses, vectors3)
def test_hat_of_rotated_vector(M, p):
    """(R p)^ = R p^ R^T, the hint of problem 1.2."""
    R = M.rotation
    np.testing.assert_allclose(pg.hat(R @ p), R @ pg.hat(p) @ R.T, atol=TOL)


@given(poses)
def test_adjoint_closed_form(M):
    """Eq. (5): Ad_g = [[R, p^ R], [0, R]]."""
    np.testing.assert_allclose(pg.adjoint(M), closed_form_adjoint(M), atol=TOL)


@given(poses)
def test_eq4_is_transpose_adjoint_of_inverse(M):
    """Eq. (4) = eq. (6): [[R, 0], [p^ R, R]] = Ad^T of g_ab^{-1}."""
    W = pg.wrench_transform(M)
    np.testing.assert_allclose(W, closed_form_eq4(M), atol=TOL)
    np.testing.assert_allclose(W, closed_form_adjoint(M.inverse()).T, atol=TOL)
    np.testing.assert_allclose(W, pg.adjoint(M.inverse()).T, atol=TOL)


@given(poses, wrenches)
def test_transform_wrench_from_first_principles(M, F_b):
    """Problem 1.1: f_b acts at the origin of B, which is at p_ab in A, so tau_a = R tau_b + p x R f_b."""
    R, p = M.rotation, M.translation
    f_a = R @ F_b[:3]
    tau_a = R @ F_b[3:] + np.cross(p, f_a)
    F_a = pg.transform_wrench(M, F_b)
    np.testing.assert_allclose(F_a, np.concatenate([f_a, tau_a]), atol=TOL)
    np.testing.assert_allclose(F_a, pg.wrench_transform(M) @ F_b, atol=TOL)


@given(poses, wrenches, wrenches)
def test_power_is_frame_independent(M, F_b, V_b):
    """F_a . V_a = F_b . V_b when V_a = Ad_g V_b and F_a = Ad^T_{g^-1} F_b."""
    V_a = pg.adjoint(M) @ V_b
    F_a = pg.transform_wrench(M, F_b)
    assert F_a @ V_a == pytest.approx(
        F_b @ V_b, abs=TOL * (1 + np.abs(F_b).sum() * np.abs(V_b).sum())
    )


@given(poses, poses, wrenches)
def test_composition(aMb, bMc, F_c):
    """a <- b <- c equals a <- c."""
    np.testing.assert_allclose(
        pg.wrench_transform(aMb) @ pg.wrench_transform(bMc),
        pg.wrench_transform(aMb * bMc),
        atol=1e-9,
    )
    np.testing.assert_allclose(
        pg.transform_wrench(aMb, pg.transform_wrench(bMc, F_c)),
        pg.transform_wrench(aMb * bMc, F_c),
        atol=1e-8,
    )


@given(poses)
def test_inverse(M):
    np.testing.assert_allclose(
        pg.wrench_transform(M.inverse()), np.linalg.inv(pg.wrench_transform(M)), atol=1e-9
    )
    np.testing.assert_allclose(
        pg.wrench_transform(M.inverse()) @ pg.wrench_transform(M), np.eye(6), atol=1e-9
    )


def test_identity_pose():
    np.testing.assert_array_equal(pg.wrench_transform(pin.SE3.Identity()), np.eye(6))
    np.testing.assert_array_equal(pg.adjoint(pin.SE3.Identity()), np.eye(6))


def test_pure_translation_example():
    """A force of 1 N along x at (0, 1, 0) has torque -1 N m about z at the origin."""
    M = pin.SE3(np.eye(3), np.array([0.0, 1.0, 0.0]))
    F = pg.transform_wrench(M, [1.0, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(F, [1, 0, 0, 0, 0, -1], atol=1e-15)


@pytest.mark.parametrize(
    ("call", "error"),
    [
        (lambda: pg.hat([1.0, 2.0]), pg.ShapeError),
        (lambda: pg.hat([1.0, np.nan, 0.0]), pg.NonFiniteError),
        (lambda: pg.hat("abc"), pg.InvalidTypeError),
        (lambda: pg.vee(np.eye(3)), pg.InvalidInputError),
        (lambda: pg.vee(np.zeros((3, 4))), pg.ShapeError),
        (lambda: pg.adjoint(np.eye(4)), pg.InvalidTypeError),
        (lambda: pg.wrench_transform(pin.SE3(2 * np.eye(3), np.zeros(3))), pg.InvalidPoseError),
        (lambda: pg.wrench_transform(pin.SE3(-np.eye(3), np.zeros(3))), pg.InvalidPoseError),
        (lambda: pg.transform_wrench(pin.SE3.Identity(), np.zeros(5)), pg.ShapeError),
        (lambda: pg.transform_wrench(pin.SE3.Identity(), [np.inf] + [0.0] * 5), pg.NonFiniteError),
        (
            lambda: pg.transform_wrench(pin.SE3(np.eye(3), np.array([np.nan, 0, 0])), np.zeros(6)),
            pg.NonFiniteError,
        ),
    ],
)
def test_bad_input_raises_pingrasp_errors(call, error):
    with pytest.raises(error) as info:
        call()
    assert isinstance(info.value, pg.PingraspError)
    assert str(info.value)


def test_public_functions_that_convert_their_arrays_take_plain_lists():
    """The annotations say npt.ArrayLike where a list works: check a few, list against array."""
    M = pin.SE3(pin.utils.rotate("z", 0.4), np.array([0.1, 0.2, 0.3]))
    F = [1.0, 2.0, 3.0, 0.1, 0.2, 0.3]
    np.testing.assert_array_equal(pg.transform_wrench(M, F), pg.transform_wrench(M, np.array(F)))
    np.testing.assert_array_equal(pg.hat([1.0, 2.0, 3.0]), pg.hat(np.array([1.0, 2.0, 3.0])))
    points = [[[0.05, 0.0, 0.0], [-0.05, 0.0, 0.0]]]
    assert pg.grasp_radius(points) == pg.grasp_radius(np.array(points))
