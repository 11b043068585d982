"""The numerical failures found against independent references, each as a case that must hold.

References: scipy's HiGHS ``linprog`` on the primal closure LP (tests/test_closure.py), closed forms
argued in the comments, and invariances that must hold exactly (scaling, translation, rotation).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pingrasp as pg

from ..grasps import random_batch, random_grasp, tilted_tripod
from ..test_closure import linprog_closure


def opposed(mu: float, planar: bool = False) -> list[pg.Contact]:
    """Two fingers pinching a 10 cm object along x."""
    return [
        pg.Contact.from_point_normal([0.05, 0, 0], [-1, 0, 0], "point_friction", mu),
        pg.Contact.from_point_normal([-0.05, 0, 0], [1, 0, 0], "point_friction", mu),
    ]


def test_planar_forces_at_mu_zero_are_frictionless():
    # At mu = 0 no tangential force exists: a tangential load cannot be held, and a squeeze along
    # the line of the contacts needs no pulling force (each normal force >= 0, tangential 0).
    tangential = pg.optimal_contact_forces(opposed(0.0), [0.0, -1.0, 0.0], planar=True)
    assert not tangential.feasible and tangential.certificate is not None
    along = pg.optimal_contact_forces(opposed(0.0), [1.0, 0.0, 0.0], planar=True)
    assert along.feasible
    f = along.forces.reshape(2, 3)
    np.testing.assert_allclose(f[:, :2], 0.0, atol=1e-7)  # no tangential force (solver accuracy)
    assert (f[:, 2] >= -1e-7).all()  # no pulling
    # The world pushes the object along +x: the right finger (normal -x) pushes back with 1 N.
    np.testing.assert_allclose(f[:, 2], [1.0, 0.0], atol=1e-7)


def test_spatial_forces_at_mu_zero_solve():
    along = pg.optimal_contact_forces(opposed(0.0), [2.0, 0, 0, 0, 0, 0])
    assert along.feasible and along.residual < 1e-9
    np.testing.assert_allclose(along.forces.reshape(2, 3)[:, :2], 0.0, atol=1e-9)
    up = pg.optimal_contact_forces(opposed(0.0), [0, 0, -1.0, 0, 0, 0])
    assert not up.feasible  # a weight along z needs friction


@pytest.mark.parametrize("scale", [1.0, 1e-8, 1e-10, 1e-150, 1e-300, 1e100, 1e300])
def test_positively_spans_does_not_depend_on_scale(scale):
    vectors = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, -1.0]])
    assert pg.positively_spans(scale * vectors)
    assert not pg.positively_spans(scale * vectors[:2])


@pytest.mark.parametrize("scale", [1e-150, 1e-12, 1e-3, 1.0, 1e3, 1e5])
def test_closure_does_not_depend_on_the_unit_of_length(scale):
    # Scaling every length multiplies the torque rows by the scale: an invertible linear map of
    # wrench space, so verdicts and margins are unchanged.
    rng = np.random.default_rng(7)
    points, normals = [], []
    for _ in range(40):
        contacts = random_grasp(rng, 3, "point_friction")
        points.append([c.point for c in contacts])
        normals.append([c.normal for c in contacts])
    points, normals = np.array(points), np.array(normals)
    reference = pg.score_grasps(points, normals, mu=0.5, epsilon=False)
    scaled = pg.score_grasps(scale * points, normals, mu=0.5, epsilon=False)
    np.testing.assert_array_equal(scaled.is_force_closure, reference.is_force_closure)
    np.testing.assert_allclose(scaled.margin, reference.margin, atol=1e-7)
    single = pg.force_closure(
        [
            pg.Contact.from_point_normal(p, n, "point_friction", 0.5)
            for p, n in zip(scale * points[0], normals[0], strict=True)
        ]
    )
    assert single.is_force_closure == reference.is_force_closure[0]


@pytest.mark.parametrize("distance", [20.0, 50.0, 1000.0, 1e5])
def test_a_grasp_far_from_the_origin_is_as_easy_as_one_at_it(distance):
    # Moving the grasp changes torques by c x f: invertible, so the verdict and margin stay; the
    # conditioning about the contacts' centroid keeps the solve as short as at the origin.
    contacts = tilted_tripod(0.2, 0.5)
    here = pg.force_closure(contacts)
    shift = pin.SE3(np.eye(3), distance * np.array([0.6, -0.8, 0.0]))
    moved = [pg.Contact(shift * c.oMc, c.contact_model, c.mu) for c in contacts]
    there = pg.force_closure(moved)
    assert there.is_force_closure and here.is_force_closure
    assert there.margin == pytest.approx(here.margin, abs=1e-8)
    assert there.iterations <= 2 * here.iterations + 20
    # The same load, carried along (expressed at the moved origin): the same contact forces.
    weight = np.array([0, 0, -1.0, 0.01, 0, 0])
    hold = pg.optimal_contact_forces(moved, pg.transform_wrench(shift, weight))
    assert hold.feasible and hold.residual < 1e-9 * distance
    np.testing.assert_allclose(
        hold.forces, pg.optimal_contact_forces(contacts, weight).forces, atol=1e-6
    )


def test_soft_fingers_at_the_friction_angle_are_decided_exactly():
    # Two soft fingers whose normals are tilted by beta from the line between them: force closure
    # for the true cones iff beta < atan(mu), decided by the exact cones (pyramids took 256 edges
    # and 34 s).
    def pinch(beta):
        return [
            pg.Contact.from_point_normal(
                [s * 0.05, 0, 0], [-s * np.cos(beta), np.sin(beta), 0], "soft_finger", 1.0, 0.01
            )
            for s in (1.0, -1.0)
        ]

    above = pg.force_closure(pinch(np.arctan(1.0) + 1e-4), cone="exact")
    assert above.status == "not_force_closure" and above.solver_status == "EXACT_CONES"
    below = pg.force_closure(pinch(np.arctan(1.0) - 1e-2), cone="exact")
    assert below.is_force_closure


def test_near_boundary_grasps_never_raise_and_agree_with_highs():
    # The tilted tripod is force closure iff tan(beta) < mu (inscribed pyramid: mu cos(pi/8)
    # along its worst direction, but the grasp's own axis is what decides): sample close to it.
    rng = np.random.default_rng(11)
    mu = 0.5
    for beta in np.arctan(mu) + rng.uniform(-1e-3, 1e-3, size=40):
        contacts = tilted_tripod(beta, mu)
        result = pg.force_closure(contacts, cone="pyramid")
        W = pg.primitive_wrenches(contacts)
        if result.status != "boundary":
            assert result.is_force_closure == linprog_closure(W)


def test_frictionless_many_contact_grasps_agree_single_and_batch():
    points, normals = random_batch(60, 9, 5)
    batch = pg.score_grasps(points, normals, mu=0.0, contact_model="frictionless", epsilon=False)
    for b in range(len(points)):
        contacts = [
            pg.Contact.from_point_normal(p, n, "frictionless", 0.0)
            for p, n in zip(points[b], normals[b], strict=True)
        ]
        single = pg.force_closure(contacts)
        assert single.is_force_closure == batch.is_force_closure[b]
        assert single.is_force_closure == linprog_closure(pg.primitive_wrenches(contacts))
    assert batch.failed == 0


@settings(max_examples=40)
@given(
    angle=st.floats(-np.pi, np.pi),
    axis=st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda a: np.linalg.norm(a) > 0.1),
    seed=st.integers(0, 10**6),
)
def test_x_axis_hints_make_frames_turn_with_the_object(angle, axis, seed):
    # Rotating points, normals and the x-axis hints together rotates every contact frame with the
    # object: the primitive wrenches turn by the rotation, so the margin is the same to rounding.
    rng = np.random.default_rng(seed)
    contacts = random_grasp(rng, 4, "point_friction")
    points = np.array([[c.point for c in contacts]])
    normals = np.array([[c.normal for c in contacts]])
    hints = rng.normal(size=points.shape)
    R = pin.exp3(angle * np.array(axis) / np.linalg.norm(axis))
    before = pg.score_grasps(points, normals, mu=0.5, x_axes=hints, epsilon=False)
    after = pg.score_grasps(points @ R.T, normals @ R.T, mu=0.5, x_axes=hints @ R.T, epsilon=False)
    assert after.status[0] == before.status[0]
    np.testing.assert_allclose(after.margin, before.margin, atol=1e-8)


def test_bounded_work_is_refused_up_front():
    rng = np.random.default_rng(0)
    many = random_grasp(rng, 1000, "point_friction")
    with pytest.raises(pg.InvalidInputError, match="more than 1024"):
        pg.ferrari_canny(many, cone="pyramid", torque_scale=20.0)
    five = random_grasp(rng, 5, "point_friction")
    # The Linf volume needs qhull's whole hull of the Minkowski sum (9^5 candidate vertices);
    # the Linf epsilon does not (the expanding polytope reads only the sum's support function).
    with pytest.raises(pg.InvalidInputError, match="Minkowski sum"):
        pg.gws_volume(five, norm="Linf", torque_scale=20.0)
    with pytest.raises(pg.InvalidInputError, match="256"):
        pg.force_closure(five, cone="pyramid", cone_edges=10_000)
    with pytest.raises(pg.InvalidInputError, match="256"):
        pg.force_closure(five, cone="pyramid", cone_edges=10**8)


@pytest.mark.parametrize("magnitude", [1e-300, 1e-9, 1.0, 1e9, 1e300])
def test_forces_scale_with_the_wrench(magnitude):
    # The cones are cones: the optimal forces for lambda F are lambda f*.
    contacts = tilted_tripod(0.2, 0.5)
    wrench = np.array([0.3, -0.2, -1.0, 0.01, 0.02, -0.005])
    unit = pg.optimal_contact_forces(contacts, wrench)
    scaled = pg.optimal_contact_forces(contacts, magnitude * wrench)
    assert scaled.feasible == unit.feasible
    np.testing.assert_allclose(scaled.forces, magnitude * unit.forces, rtol=1e-9, atol=0)
    zero = pg.optimal_contact_forces(contacts, np.zeros(6))
    assert zero.feasible and zero.norm == 0.0


def test_one_hard_grasp_never_sinks_a_batch(monkeypatch):
    rng = np.random.default_rng(2)
    grasps = [random_grasp(rng, 4, "point_friction") for _ in range(30)]
    points = np.array([[c.point for c in g] for g in grasps])
    normals = np.array([[c.normal for c in g] for g in grasps])
    reference = pg.score_grasps(
        points, normals, cone="pyramid", mu=0.5, epsilon=False, solver="proxsuite"
    )
    # proxsuite starved of iterations: HiGHS solves every LP, with the same verdicts.
    starved = pg.SolverSettings(max_iter=1)
    fallback = pg.score_grasps(
        points, normals, cone="pyramid", mu=0.5, epsilon=False, settings=starved, solver="proxsuite"
    )
    np.testing.assert_array_equal(fallback.status, reference.status)
    np.testing.assert_allclose(fallback.margin, reference.margin, atol=1e-7)
    # And with HiGHS failing too, those grasps are "failed", the others keep their verdicts.
    import scipy.optimize

    monkeypatch.setattr(
        scipy.optimize,
        "linprog",
        lambda *a, **k: scipy.optimize.OptimizeResult(status=4, message="forced"),
    )
    failed = pg.score_grasps(
        points, normals, cone="pyramid", mu=0.5, epsilon=False, settings=starved, solver="proxsuite"
    )
    solved = failed.status != "failed"
    assert failed.failed == reference.solved and (~solved).sum() == failed.failed
    np.testing.assert_array_equal(failed.status[solved], reference.status[solved])
    assert np.isnan(failed.margin[~solved]).all() and not failed.is_force_closure[~solved].any()
    # The compiled kernels decide every force problem (solved, or certified infeasible) without
    # proxsuite, so starving it changes nothing; asked to go first, starved, it fails some, and
    # those come back "failed" with NaN forces while the others keep their answers.
    wrench = [0, 0, -1.0, 0, 0, 0]
    kernels = pg.batch_optimal_contact_forces(points, normals, wrench, mu=0.5, settings=starved)
    assert "failed" not in set(kernels.status) and (~kernels.feasible).any()
    forces = pg.batch_optimal_contact_forces(
        points, normals, wrench, mu=0.5, settings=starved, solver="proxsuite"
    )
    assert len(forces) == 30 and {r.status for r in forces} <= {"feasible", "infeasible", "failed"}
    kept = forces.status != "failed"
    np.testing.assert_array_equal(forces.feasible[kept], kernels.feasible[kept])
    assert any(r.status == "failed" for r in forces) and all(
        np.isnan(r.forces).all() for r in forces if r.status == "failed"
    )
