"""Every numeric parameter follows one rule: real numbers and real arrays (0-d included) are
accepted; strings, booleans, complex numbers, None, objects and non-finite values are refused with a
pingrasp error, never coerced."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given

import pingrasp as pg

from ..grasps import random_grasp
from .strategies import HALF, NOT_REAL, hostile_scalars, value_id

CONTACTS = random_grasp(np.random.default_rng(3), 3, "point_friction")
POINTS = np.array([[c.point for c in CONTACTS]])
NORMALS = np.array([[c.normal for c in CONTACTS]])
SCENE = pg.load_scene("box")

#: Each numeric parameter of the API, as a call that takes the value; one whose domain is a
#: sub-interval of the reals (a tolerance, a count) is listed with the value 0.5 only where 0.5 fits.
CALLS = {
    "Contact mu": lambda v: pg.Contact(CONTACTS[0].oMc, "point_friction", v),
    "Contact torsion_mu": lambda v: pg.Contact(CONTACTS[0].oMc, "soft_finger", 0.5, v),
    "from_point_normal point": lambda v: pg.Contact.from_point_normal(
        [v, 0, 0], [0, 0, 1], "point_friction", 0.5
    ),
    "ferrari_canny torque_scale": lambda v: pg.ferrari_canny(CONTACTS, torque_scale=v),
    "force_closure tol": lambda v: pg.force_closure(CONTACTS, tol=v),
    "optimal_contact_forces feasibility_tol": lambda v: pg.optimal_contact_forces(
        CONTACTS, np.zeros(6), feasibility_tol=v
    ),
    "optimal_contact_forces wrench": lambda v: pg.optimal_contact_forces(
        CONTACTS, [0, 0, v, 0, 0, 0]
    ),
    "score_grasps mu": lambda v: pg.score_grasps(
        np.repeat(POINTS, 3, 0), np.repeat(NORMALS, 3, 0), mu=v
    ),
    # (three grasps: one scale per grasp, an array of shape (3,), is a valid torque_scale too)
    "score_grasps torque_scale": lambda v: pg.score_grasps(
        np.repeat(POINTS, 3, 0), np.repeat(NORMALS, 3, 0), mu=0.5, torque_scale=v
    ),
    "score_grasps tol": lambda v: pg.score_grasps(POINTS, NORMALS, mu=0.5, tol=v),
    "batch forces feasibility_tol": lambda v: pg.batch_optimal_contact_forces(
        POINTS, NORMALS, np.zeros(6), mu=0.5, feasibility_tol=v
    ),
    "gravity_wrench gravity": lambda v: SCENE.gravity_wrench(SCENE.neutral(), gravity=v),
    "contacts tol": lambda v: SCENE.contacts(SCENE.neutral(), tol=v),
    "in_friction_cone mu": lambda v: pg.in_friction_cone([0, 0, 1], "point_friction", v),
}

INTEGER_CALLS = {
    "force_closure cone_edges": lambda v: pg.force_closure(CONTACTS, cone="pyramid", cone_edges=v),
    "score_grasps cone_edges": lambda v: pg.score_grasps(
        POINTS, NORMALS, mu=0.5, cone="pyramid", cone_edges=v
    ),
    "friction_cone_edges num_edges": lambda v: pg.friction_cone_edges("point_friction", 0.5, v),
}


@pytest.mark.parametrize("name", sorted(CALLS))
@pytest.mark.parametrize("value", NOT_REAL, ids=value_id)
def test_not_real_is_refused(name, value):
    with pytest.raises(pg.PingraspError):
        CALLS[name](value)


@pytest.mark.parametrize("name", sorted(CALLS))
def test_every_real_form_is_the_same_number(name):
    results = [CALLS[name](value) for value in HALF]
    reference = results[0]
    for result in results[1:]:
        assert type(result) is type(reference)
        if hasattr(reference, "__dataclass_fields__"):
            for field in reference.__dataclass_fields__:
                a, b = getattr(reference, field), getattr(result, field)
                if isinstance(a, np.ndarray) or isinstance(a, float):
                    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("name", sorted(INTEGER_CALLS))
@pytest.mark.parametrize("value", [*NOT_REAL, 8.0, 8.5, 2, 257, 10_000, 10**8, -3], ids=value_id)
def test_counts_take_integers_in_range_only(name, value):
    if value is None and name.endswith("cone_edges"):
        # None is cone_edges' default (8 pyramid edges): accepted, and asked for nothing else
        assert INTEGER_CALLS[name](value) is not None
        return
    with pytest.raises(pg.PingraspError):
        INTEGER_CALLS[name](value)


def test_cone_edges_with_the_exact_cones_is_refused_not_ignored():
    for call in (
        lambda: pg.force_closure(CONTACTS, cone_edges=16),
        lambda: pg.ferrari_canny(CONTACTS, cone_edges=16),
        lambda: pg.score_grasps(POINTS, NORMALS, mu=0.5, cone_edges=16),
    ):
        with pytest.raises(pg.InvalidInputError, match="cone='pyramid'"):
            call()
    assert pg.force_closure(CONTACTS).cone == "exact"
    assert pg.force_closure(CONTACTS, cone="pyramid").cone_edges == 8


@pytest.mark.parametrize("value", [*NOT_REAL, 8.0, 1, 10**8], ids=value_id)
def test_close_hand_steps_take_integers_in_range_only(value):
    with pytest.raises(pg.PingraspError):
        SCENE.close_hand(steps=value)


@pytest.mark.parametrize("value", [8, np.int64(8), np.array(8), np.uint8(8)], ids=value_id)
def test_integer_forms_are_accepted(value):
    assert pg.force_closure(CONTACTS, cone="pyramid", cone_edges=value).cone_edges == 8


@given(value=hostile_scalars)
def test_any_scalar_gives_a_result_or_a_pingrasp_error(value):
    for call in (
        CALLS["Contact mu"],
        CALLS["score_grasps torque_scale"],
        CALLS["force_closure tol"],
    ):
        try:
            call(value)
        except pg.PingraspError:
            pass


@pytest.mark.parametrize(
    "value",
    [
        np.array([[[1 + 1j, 0, 0]] * 3]),
        np.ones((1, 3, 3), dtype=bool),
        np.full((1, 3, 3), "a"),
        [[[0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]],
        np.zeros((1, 3, 3), dtype=object),
    ],
    ids=["complex", "bool", "str", "ragged", "object"],
)
def test_arrays_of_the_wrong_kind_are_refused(value):
    with pytest.raises(pg.PingraspError):
        pg.score_grasps(value, NORMALS, mu=0.5)
    with pytest.raises(pg.PingraspError):
        pg.score_grasps(POINTS, value, mu=0.5)


@pytest.mark.parametrize(
    "call",
    [
        lambda: pg.force_closure(CONTACTS, settings="fast"),
        lambda: pg.score_grasps(POINTS, NORMALS, mu=0.5, settings={"max_iter": 5}),
        lambda: pg.force_closure(CONTACTS, planar="yes"),
        lambda: pg.score_grasps(POINTS, NORMALS, mu=0.5, margin=1),
        lambda: pg.load_scene("box", free_object="yes"),
        lambda: pg.load_scene(5),
        lambda: SCENE.hand_jacobian(SCENE.neutral(), CONTACTS),
        lambda: SCENE.close_hand(q_open=["a"] * SCENE.model.nq),
        lambda: SCENE.close_hand(fingers="f1"),
    ],
)
def test_arguments_of_the_wrong_kind_are_refused(call):
    with pytest.raises(pg.PingraspError):
        call()


@pytest.mark.parametrize("tol", [-1.0, 0.0, 1.0, 10.0, float("nan")])
def test_tolerances_outside_zero_one_are_refused(tol):
    # tol = 10 used to make every grasp "boundary"; feasibility_tol = -1 or NaN was not checked.
    with pytest.raises(pg.InvalidInputError):
        pg.force_closure(CONTACTS, tol=tol)
    with pytest.raises(pg.InvalidInputError):
        pg.optimal_contact_forces(CONTACTS, np.zeros(6), feasibility_tol=tol)
