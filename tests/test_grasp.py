"""Grasp maps (seed problems 2 and 3): closed forms derived by hand, and properties that must hold."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given
from hypothesis import strategies as st

import pingrasp as pg
from pingrasp import ContactModel
from pingrasp.textbook.grasps import circle_contacts, rectangle_contacts

from .strategies import poses, unit_vectors, vectors3

# --- Problem 2: the rectangle of sides 2l (x) and l (y); fingers at left, top, right side centres.
# Contact frames: z inward, x out of the page (= z_o), y = z x x. Derived by hand:
#   c1 left  p = (-l, 0, 0):   x = (0,0,1), y = (0,-1,0), z = (1,0,0)
#   c2 top   p = (0, l/2, 0):  x = (0,0,1), y = (-1,0,0), z = (0,-1,0)
#   c3 right p = (l, 0, 0):    x = (0,0,1), y = (0,1,0),  z = (-1,0,0)
# and p^ R has columns p x x, p x y, p x z (each worked out on paper).


def rectangle_adjoints_by_hand(l: float) -> list[np.ndarray]:  # noqa: E741
    h = l / 2
    ad1 = np.array(
        [
            [0, 0, 1, 0, 0, 0],
            [0, -1, 0, 0, 0, 0],
            [1, 0, 0, 0, 0, 0],
            [0, 0, 0, 0, 0, 1],
            [l, 0, 0, 0, -1, 0],
            [0, l, 0, 1, 0, 0],
        ]
    )
    ad2 = np.array(
        [
            [0, -1, 0, 0, 0, 0],
            [0, 0, -1, 0, 0, 0],
            [1, 0, 0, 0, 0, 0],
            [h, 0, 0, 0, -1, 0],
            [0, 0, 0, 0, 0, -1],
            [0, h, 0, 1, 0, 0],
        ]
    )
    ad3 = np.array(
        [
            [0, 0, -1, 0, 0, 0],
            [0, 1, 0, 0, 0, 0],
            [1, 0, 0, 0, 0, 0],
            [0, 0, 0, 0, 0, -1],
            [-l, 0, 0, 0, 1, 0],
            [0, l, 0, 1, 0, 0],
        ]
    )
    return [ad1.astype(float), ad2.astype(float), ad3.astype(float)]


LENGTHS = [0.05, 0.1, 1.0, 3.7]


@pytest.mark.parametrize("l", LENGTHS)
def test_rectangle_adjoints(l):  # noqa: E741
    contacts = rectangle_contacts(l, contact_model="point_friction", mu=0.5)
    for contact, by_hand in zip(contacts, rectangle_adjoints_by_hand(l), strict=True):
        np.testing.assert_allclose(pg.wrench_transform(contact.oMc), by_hand, atol=1e-15)


@pytest.mark.parametrize("l", LENGTHS)
def test_rectangle_grasp_map_point_friction(l):  # noqa: E741
    G = pg.grasp_map(rectangle_contacts(l, contact_model="point_friction", mu=0.5))
    expected = np.hstack([ad[:, :3] for ad in rectangle_adjoints_by_hand(l)])
    assert G.shape == (6, 9)
    np.testing.assert_allclose(G, expected, atol=1e-15)
    # Physics, a second derivation: the column for a unit force f at p is [f; p x f].
    points = {"left": [-l, 0, 0], "top": [0, l / 2, 0], "right": [l, 0, 0]}
    forces = {
        "left": [[0, 0, 1], [0, -1, 0], [1, 0, 0]],
        "top": [[0, 0, 1], [-1, 0, 0], [0, -1, 0]],
        "right": [[0, 0, 1], [0, 1, 0], [-1, 0, 0]],
    }
    columns = [
        np.concatenate([f, np.cross(points[s], f)]) for s in points for f in np.array(forces[s])
    ]
    np.testing.assert_allclose(G, np.array(columns).T, atol=1e-15)


def test_rectangle_with_a_fourth_contact_is_6_by_12():
    G = pg.grasp_map(rectangle_contacts(0.2, ("left", "top", "right", "bottom")))
    assert G.shape == (6, 12)
    # The bottom contact pushes +y at (0, -l/2, 0): no torque from its normal force.
    np.testing.assert_allclose(G[:, 11], [0, 1, 0, 0, 0, 0], atol=1e-15)


# --- Problem 3: the circle of radius r in the y-z plane, x out of the page, contact at angle theta
# counter-clockwise from y_o. By hand: p = r (0, c, s), z_c = -(0, c, s), x_c = (1, 0, 0),
# y_c = z_c x x_c = (0, -s, c), so R = [[1, 0, 0], [0, -s, -c], [0, c, -s]] and
# p^ R = r [[0, -s, c], [s, 0, 0], [-c, 0, 0]] R = r [[0, 1, 0], [s, 0, 0], [-c, 0, 0]].

THETAS = [0.0, 0.3, np.pi / 2, 2.0, np.pi, 4.5, -0.7]
RADII = [0.02, 0.5, 2.0]


def circle_adjoint_by_hand(r: float, theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    R = np.array([[1, 0, 0], [0, -s, -c], [0, c, -s]])
    pR = r * np.array([[0, 1, 0], [s, 0, 0], [-c, 0, 0]])
    return np.block([[R, np.zeros((3, 3))], [pR, R]])


@pytest.mark.parametrize("r", RADII)
def test_circle_adjoints_and_frictionless_columns(r):
    contacts = circle_contacts(r, THETAS)
    G = pg.grasp_map(contacts)
    assert G.shape == (6, len(THETAS))
    for i, theta in enumerate(THETAS):
        np.testing.assert_allclose(
            pg.wrench_transform(contacts[i].oMc), circle_adjoint_by_hand(r, theta), atol=1e-15
        )
        # Frictionless: Ad^T e3 = [-(0, c, s); 0], a pure force through the centre.
        column = [0, -np.cos(theta), -np.sin(theta), 0, 0, 0]
        np.testing.assert_allclose(G[:, i], column, atol=1e-15)


# --- Properties of any grasp map.

models = st.sampled_from(list(ContactModel))


@st.composite
def grasps(draw, max_contacts: int = 5) -> list[pg.Contact]:
    n = draw(st.integers(1, max_contacts))
    return [
        pg.Contact.from_point_normal(
            draw(vectors3), draw(unit_vectors()), draw(models), 0.5, torsion_mu=0.01
        )
        for _ in range(n)
    ]


@given(grasps())
def test_grasp_map_equals_pinocchio_force_action_column_by_column(contacts):
    G = pg.grasp_map(contacts)
    assert G.shape == (6, sum(c.m for c in contacts))
    columns = []
    for c in contacts:
        for column in c.wrench_basis().T:
            columns.append(c.oMc.act(pin.Force(column)).vector)
    np.testing.assert_allclose(G, np.array(columns).T, atol=1e-12)


@given(grasps(), poses)
def test_grasp_map_under_change_of_object_frame(contacts, aMo):
    """Re-expressing the contacts in frame a maps G to Ad^T_{g_ao^-1} G: the same wrenches."""
    moved = [pg.Contact(aMo * c.oMc, c.contact_model, c.mu, c.torsion_mu) for c in contacts]
    np.testing.assert_allclose(
        pg.grasp_map(moved), pg.wrench_transform(aMo) @ pg.grasp_map(contacts), atol=1e-9
    )


@given(grasps(), st.lists(st.floats(-3, 3), min_size=20, max_size=20))
def test_grasp_map_sums_contact_wrenches(contacts, values):
    """G f = sum_i Ad^T B_i f_i, with each term mapped by transform_wrench."""
    G = pg.grasp_map(contacts)
    f = np.array(values[: G.shape[1]])
    total, start = np.zeros(6), 0
    for c in contacts:
        total += pg.transform_wrench(c.oMc, c.wrench_basis() @ f[start : start + c.m])
        start += c.m
    np.testing.assert_allclose(G @ f, total, atol=1e-9)


@st.composite
def batches(draw):
    num_grasps, n = draw(st.integers(1, 6)), draw(st.integers(1, 4))
    points = np.array([[draw(vectors3) for _ in range(n)] for _ in range(num_grasps)])
    normals = np.array([[draw(unit_vectors()) for _ in range(n)] for _ in range(num_grasps)])
    return points, normals, [draw(models) for _ in range(n)]


@given(batches())
def test_batch_grasp_map_equals_single(batch):
    points, normals, model_list = batch
    batched = pg.batch_grasp_map(points, normals, model_list)
    for b in range(points.shape[0]):
        contacts = [
            pg.Contact.from_point_normal(p, n, m, 0.5)
            for p, n, m in zip(points[b], normals[b], model_list, strict=True)
        ]
        np.testing.assert_allclose(batched[b], pg.grasp_map(contacts), atol=1e-12)
    if len(set(model_list)) == 1:
        # One model: the compiled maps (pingrasp.core._compiled); the tangent x axes as hints take
        # the NumPy path, which must give the same frames and maps.
        np.testing.assert_array_equal(pg.batch_grasp_map(points, normals, model_list[0]), batched)
        hints = pg.tangent_basis(normals)[..., 0]
        np.testing.assert_allclose(
            pg.batch_grasp_map(points, normals, model_list[0], x_axes=hints), batched, atol=1e-14
        )


def test_planar_grasp_map_keeps_fx_fy_tauz():
    rng = np.random.default_rng(3)
    angles = rng.uniform(0, 2 * np.pi, 4)
    points = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(4)])
    contacts = [
        pg.Contact.from_point_normal(p, -p, m, 0.5)
        for p, m in zip(
            points, ["frictionless", "point_friction", "soft_finger", "point_friction"], strict=True
        )
    ]
    G = pg.grasp_map(contacts)
    Gp = pg.planar_grasp_map(contacts)
    np.testing.assert_array_equal(Gp, G[[0, 1, 5]])
    # Planar by hand for the frictionless disc contact: f = -p (unit), tau_z = p_x f_y - p_y f_x = 0.
    np.testing.assert_allclose(Gp[:, 0], [-points[0, 0], -points[0, 1], 0.0], atol=1e-15)
    # In-plane normal forces have no out-of-plane rows (f_z, tau_x, tau_y): dropping them loses
    # nothing; the soft finger's moment about an in-plane normal has no planar rows at all.
    normal_columns = [0, 3, 6, 10]
    np.testing.assert_allclose(G[[2, 3, 4]][:, normal_columns], 0.0, atol=1e-15)
    np.testing.assert_allclose(Gp[:, 7], 0.0, atol=1e-15)
    batched = pg.batch_grasp_map(
        points[None],
        -points[None],
        ["frictionless", "point_friction", "soft_finger", "point_friction"],
        planar=True,
    )
    np.testing.assert_allclose(batched[0], Gp, atol=1e-15)


def test_planar_rejects_contacts_out_of_plane():
    contacts = [
        *rectangle_contacts(1.0),
        pg.Contact.from_point_normal([0, 0, 0.1], [0, 1.0, 0], "frictionless", 0),
    ]
    with pytest.raises(pg.NotPlanarError) as info:
        pg.planar_grasp_map(contacts)
    assert info.value.index == 3
    tilted = [pg.Contact.from_point_normal([1, 0, 0], [-0.6, 0, 0.8], "frictionless", 0)]
    with pytest.raises(pg.NotPlanarError, match="normal z"):
        pg.planar_grasp_map(tilted)
    # The circle of problem 3 lies in the y-z plane, not x-y: rejected, not silently misread.
    with pytest.raises(pg.NotPlanarError):
        pg.planar_grasp_map(circle_contacts(1.0, [0.5]))


@pytest.mark.parametrize(
    ("call", "error"),
    [
        (lambda: pg.grasp_map([]), pg.EmptyGraspError),
        (lambda: pg.grasp_map(rectangle_contacts(1.0)[0]), pg.InvalidTypeError),
        (lambda: pg.grasp_map([pin.SE3.Identity()]), pg.InvalidTypeError),
        (lambda: pg.grasp_map(42), pg.InvalidTypeError),
        (
            lambda: pg.batch_grasp_map(np.zeros((2, 3)), np.zeros((2, 3)), "frictionless"),
            pg.ShapeError,
        ),
        (
            lambda: pg.batch_grasp_map(np.zeros((2, 3, 3)), np.zeros((2, 2, 3)), "frictionless"),
            pg.ShapeError,
        ),
        (
            lambda: pg.batch_grasp_map(np.zeros((2, 3, 3)), np.zeros((2, 3, 3)), "frictionless"),
            pg.InvalidNormalError,
        ),
        (
            lambda: pg.batch_grasp_map(np.zeros((1, 0, 3)), np.zeros((1, 0, 3)), "frictionless"),
            pg.EmptyGraspError,
        ),
        (
            lambda: pg.batch_grasp_map(
                np.full((1, 1, 3), np.nan), np.array([[[0, 0, 1.0]]]), "frictionless"
            ),
            pg.NonFiniteError,
        ),
        (
            lambda: pg.batch_grasp_map(
                np.zeros((1, 2, 3)), np.tile([0, 0, 1.0], (1, 2, 1)), ["frictionless"]
            ),
            pg.ShapeError,
        ),
        (
            lambda: pg.batch_grasp_map(np.zeros((1, 1, 3)), np.array([[[0, 0, 1.0]]]), "glue"),
            pg.UnknownContactModelError,
        ),
        (lambda: rectangle_contacts(-1.0), pg.InvalidInputError),
        (lambda: rectangle_contacts(1.0, ["front"]), pg.InvalidInputError),
        (lambda: circle_contacts(1.0, [0.0, np.nan]), pg.NonFiniteError),
    ],
)
def test_grasp_map_bad_input(call, error):
    with pytest.raises(error) as info:
        call()
    assert isinstance(info.value, pg.PingraspError)


def test_batch_error_names_the_bad_normal():
    normals = np.tile([0, 0, 1.0], (3, 2, 1))
    normals[2, 1] = [0, 0, 0.5]
    with pytest.raises(pg.InvalidNormalError, match=r"inward_normals\[2, 1\] has norm 0.5"):
        pg.batch_grasp_map(np.zeros((3, 2, 3)), normals, "point_friction")
