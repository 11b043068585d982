"""Contact models, wrench bases, friction cones and contact frames (seed problem 2, eq. 8, 9, 18)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

import pingrasp as pg
from pingrasp import ContactModel

from .strategies import unit_vectors, vectors3

FRICTIONLESS, POINT, SOFT = (
    ContactModel.FRICTIONLESS,
    ContactModel.POINT_FRICTION,
    ContactModel.SOFT_FINGER,
)


def test_wrench_bases_are_the_seed_matrices():
    eq8 = np.array([[0, 0, 1, 0, 0, 0]], dtype=float).T
    eq9 = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, 0], [0, 0, 0], [0, 0, 0]], dtype=float)
    # MLS eq. (5.7): the soft finger adds a moment about the contact normal (the z axis).
    soft = np.zeros((6, 4))
    soft[0, 0] = soft[1, 1] = soft[2, 2] = soft[5, 3] = 1.0
    np.testing.assert_array_equal(pg.wrench_basis(FRICTIONLESS), eq8)
    np.testing.assert_array_equal(pg.wrench_basis(POINT), eq9)
    np.testing.assert_array_equal(pg.wrench_basis(SOFT), soft)
    assert [m.m for m in ContactModel] == [1, 3, 4]


@pytest.mark.parametrize(
    ("name", "contact_model"),
    [
        ("frictionless", FRICTIONLESS),
        ("POINT_FRICTION", POINT),
        ("soft-finger", SOFT),
        ("Soft Finger", SOFT),
        (SOFT, SOFT),
    ],
)
def test_contact_model_parse(name, contact_model):
    assert ContactModel.parse(name) is contact_model


@pytest.mark.parametrize("bad", ["sticky", "", 3, None])
def test_unknown_contact_model_lists_the_valid_ones(bad):
    with pytest.raises(pg.UnknownContactModelError) as info:
        pg.wrench_basis(bad)
    assert info.value.valid == ["frictionless", "point_friction", "soft_finger"]
    assert "point_friction" in str(info.value)


# Rounded, so that squares in the closed forms below do not underflow.
forces = st.tuples(*[st.floats(-5, 5).map(lambda x: round(x, 9))] * 4).map(np.array)
coefficients = st.floats(0.0, 2.0, allow_nan=False)


@given(forces, coefficients, coefficients)
def test_friction_cone_membership_matches_eq18(f, mu, gamma):
    """Eq. (18) and MLS's soft-finger cone, written out here."""
    assert pg.in_friction_cone(f[2:3], FRICTIONLESS, mu) == (f[2] >= 0)
    coulomb = np.sqrt(f[0] ** 2 + f[1] ** 2) <= mu * f[2] and f[2] >= 0
    assert pg.in_friction_cone(f[:3], POINT, mu) == coulomb
    torsion = abs(f[3]) <= gamma * f[2]
    assert pg.in_friction_cone(f, SOFT, mu, gamma) == (coulomb and torsion)


def test_friction_cone_batch_and_tolerance():
    f = np.array([[0.5, 0.0, 1.0], [0.5 + 1e-9, 0.0, 1.0], [0.0, 0.0, -1.0]])
    np.testing.assert_array_equal(pg.in_friction_cone(f, POINT, 0.5), [True, False, False])
    np.testing.assert_array_equal(pg.in_friction_cone(f, POINT, 0.5, tol=1e-8), [True, True, False])


@pytest.mark.parametrize("k", [3, 4, 8, 17])
@pytest.mark.parametrize("mu", [0.1, 0.5, 1.3])
def test_inner_and_outer_pyramids(k, mu):
    inner = pg.friction_cone_edges(POINT, mu, k)
    outer = pg.friction_cone_edges(POINT, mu, k, outer=True)
    assert inner.shape == outer.shape == (3, k)
    # The j-th edge is at angle 2 pi j / k from the contact x axis, with unit normal force.
    angles = np.arctan2(inner[1], inner[0]) % (2 * np.pi)
    np.testing.assert_allclose(angles, 2 * np.pi * np.arange(k) / k, atol=1e-12)
    np.testing.assert_array_equal(inner[2], np.ones(k))
    # Inner edges lie on the Coulomb cone's boundary, so the whole pyramid is inside.
    np.testing.assert_allclose(np.hypot(inner[0], inner[1]), mu, rtol=1e-14)
    assert pg.in_friction_cone(inner.T, POINT, mu, tol=1e-12).all()
    # The distance from the axis to the polygons' sides (convex hull facet offsets, from qhull):
    # the outer polygon's sides touch the friction circle, the inner one's lie inside it.
    inner_offsets = -ConvexHull(inner[:2].T).equations[:, 2]
    outer_offsets = -ConvexHull(outer[:2].T).equations[:, 2]
    np.testing.assert_allclose(outer_offsets, mu, rtol=1e-12)
    np.testing.assert_allclose(inner_offsets, mu * np.cos(np.pi / k), rtol=1e-12)


def test_soft_finger_and_frictionless_edges():
    edges = pg.friction_cone_edges(SOFT, 0.5, 6, torsion_mu=0.02)
    assert edges.shape == (4, 12)
    assert pg.in_friction_cone(edges.T, SOFT, 0.5, 0.02, tol=1e-12).all()
    np.testing.assert_allclose(sorted(set(edges[3])), [-0.02, 0.02])
    np.testing.assert_array_equal(pg.friction_cone_edges(FRICTIONLESS, 0.5), [[1.0]])


@pytest.mark.parametrize("k", [2, 0, 3.5, True])
def test_too_few_edges(k):
    with pytest.raises(pg.InvalidInputError, match="num_edges"):
        pg.friction_cone_edges(POINT, 0.5, k)


def assert_proper_frame(M: pin.SE3, point: np.ndarray, normal: np.ndarray) -> None:
    R = M.rotation
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(R[:, 2], normal, atol=1e-15)
    np.testing.assert_array_equal(M.translation, point)


@given(vectors3, unit_vectors())
def test_contact_frame_is_right_handed_with_z_inward(point, normal):
    assert_proper_frame(pg.contact_frame(point, normal), point, normal)


@given(vectors3, unit_vectors(), unit_vectors())
def test_contact_frame_with_x_hint(point, normal, hint):
    tangent = hint - normal * (normal @ hint)
    assume(np.linalg.norm(tangent) >= 1e-3)
    M = pg.contact_frame(point, normal, x_axis=hint)
    assert_proper_frame(M, point, normal)
    np.testing.assert_allclose(M.rotation[:, 0], tangent / np.linalg.norm(tangent), atol=1e-12)


def test_contact_frame_at_the_south_pole_and_exact_axes():
    for normal in np.vstack([np.eye(3), -np.eye(3)]):
        assert_proper_frame(pg.contact_frame(np.zeros(3), normal), np.zeros(3), normal)


@pytest.mark.parametrize(
    ("normal", "match"),
    [
        ([0.0, 0.0, 0.0], "zero vector"),
        ([0.0, 0.0, 2.0], "norm 2"),
        ([0.0, 0.0, 0.99], "norm 0.99"),
    ],
)
def test_contact_frame_rejects_bad_normals(normal, match):
    with pytest.raises(pg.InvalidNormalError, match=match):
        pg.contact_frame(np.zeros(3), normal)


def test_contact_frame_rejects_parallel_x_hint_and_bad_shapes():
    with pytest.raises(pg.InvalidNormalError, match="parallel"):
        pg.contact_frame(np.zeros(3), [0, 0, 1.0], x_axis=[0, 0, -3.0])
    with pytest.raises(pg.ShapeError):
        pg.contact_frame(np.zeros(2), [0, 0, 1.0])
    with pytest.raises(pg.NonFiniteError):
        pg.contact_frame([0, np.nan, 0], [0, 0, 1.0])


def test_contact_is_frozen_copies_its_pose_and_compares_by_value():
    M = pg.contact_frame([1.0, 2.0, 3.0], [0, 0, 1.0])
    c = pg.Contact(M, "point_friction", 0.5)
    M.translation = np.zeros(3)
    np.testing.assert_array_equal(c.point, [1.0, 2.0, 3.0])
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.mu = 1.0
    same = pg.Contact.from_point_normal([1.0, 2.0, 3.0], [0, 0, 1.0], POINT, 0.5)
    assert c == same and hash(c) == hash(same)
    assert c != pg.Contact.from_point_normal([1.0, 2.0, 3.0], [0, 0, 1.0], POINT, 0.6)
    assert c.contact_model is POINT and c.m == 3
    np.testing.assert_array_equal(c.normal, [0, 0, 1.0])
    assert c.contains([0.1, 0.1, 1.0]) and not c.contains([1.0, 0.0, 1.0])


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"mu": -0.1}, pg.InvalidFrictionError),
        ({"mu": float("nan")}, pg.InvalidFrictionError),
        ({"mu": float("inf")}, pg.InvalidFrictionError),
        ({"mu": "0.5"}, pg.InvalidFrictionError),
        ({"mu": True}, pg.InvalidFrictionError),
        ({"torsion_mu": -1e-3}, pg.InvalidFrictionError),
        ({"contact_model": "velcro"}, pg.UnknownContactModelError),
        ({"oMc": np.eye(4)}, pg.InvalidTypeError),
        ({"oMc": pin.SE3(np.diag([1.0, 1.0, -1.0]), np.zeros(3))}, pg.InvalidPoseError),
    ],
)
def test_contact_rejects_bad_input(kwargs, error):
    args = {"oMc": pin.SE3.Identity(), "contact_model": POINT, "mu": 0.5} | kwargs
    with pytest.raises(error) as info:
        pg.Contact(**args)
    assert isinstance(info.value, pg.PingraspError)


def test_negative_mu_is_rejected_by_every_cone_function():
    with pytest.raises(pg.InvalidFrictionError, match="mu"):
        pg.in_friction_cone([0, 0, 1.0], POINT, -0.5)
    with pytest.raises(pg.InvalidFrictionError, match="torsion_mu"):
        pg.friction_cone_edges(SOFT, 0.5, 8, torsion_mu=-0.5)
    with pytest.raises(pg.ShapeError):
        pg.in_friction_cone([0, 0, 1.0], SOFT, 0.5)
    with pytest.raises(pg.InvalidInputError, match="tol must be >= 0"):
        pg.in_friction_cone([0, 0, 1.0], POINT, 0.5, tol=-1e-3)


@pytest.mark.parametrize("z", [1e-15, -1e-15, 0.0, -0.0, 1e-300, -1e-300])
def test_horizontal_normals_do_not_flip_their_tangents_on_noise(z):
    # A side grasp's normal is horizontal; float noise in its z component (a mesh in mm scaled to
    # m) must not turn its friction pyramid: the frames agree with the noiseless one to rounding,
    # in the one-grasp frame, the batch basis and the compiled grasp maps alike.
    for angle in np.linspace(0.0, 2 * np.pi, 7):
        clean = np.array([np.cos(angle), np.sin(angle), 0.0])
        noisy = np.array([np.cos(angle), np.sin(angle), z])
        noisy /= np.linalg.norm(noisy)
        reference = pg.tangent_basis(clean)
        np.testing.assert_allclose(pg.tangent_basis(noisy), reference, atol=1e-14)
        frame = pg.contact_frame(np.zeros(3), noisy).rotation
        np.testing.assert_allclose(frame, reference, atol=1e-14)
    points = 0.05 * np.array([[1.0, 0, 0.01], [-0.5, 0.8, -0.01], [-0.5, -0.8, 0.02]])
    normals = -points / np.linalg.norm(points, axis=1, keepdims=True)
    normals[:, 2] = 0.0
    noisy = normals.copy()
    noisy[:, 2] = z
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    noisy /= np.linalg.norm(noisy, axis=1, keepdims=True)
    grasps = [
        [
            pg.Contact.from_point_normal(p, n, "point_friction", 0.4)
            for p, n in zip(points, m, strict=True)
        ]
        for m in (normals, noisy)
    ]
    a, b = (pg.ferrari_canny(g, object_radius=0.06).epsilon for g in grasps)
    assert a > 0 and abs(a - b) <= 1e-9 * a
    maps = pg.batch_grasp_map(
        np.stack([points, points]), np.stack([normals, noisy]), "point_friction"
    )
    np.testing.assert_allclose(maps[0], maps[1], atol=1e-14)


def test_tangent_frames_are_orthonormal_up_to_the_seam():
    # The positive branch loses orthogonality as n nears -e_z; the re-projection keeps the frames
    # orthonormal to rounding all the way to the seam, where Duff's negative branch takes over.
    rng = np.random.default_rng(0)
    for gap in (1e-1, 1e-6, 1e-12, 1e-15, 0.0):
        tangent = rng.normal(size=(200, 2))
        tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
        angle = np.sqrt(2 * gap)
        normals = np.column_stack([np.sin(angle) * tangent, np.full(200, -np.cos(angle))])
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        R = pg.tangent_basis(normals)
        np.testing.assert_allclose(
            np.swapaxes(R, -1, -2) @ R, np.broadcast_to(np.eye(3), R.shape), atol=1e-14
        )
        np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-14)
        for n, frame in zip(normals[:5], R[:5], strict=True):
            np.testing.assert_array_equal(pg.contact_frame(np.zeros(3), n).rotation, frame)
    np.testing.assert_array_equal(
        pg.tangent_basis(np.array([0.0, 0.0, -1.0]))[:, :2], [[1, 0], [0, -1], [0, 0]]
    )
