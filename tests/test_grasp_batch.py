"""GraspBatch: grasps of any contact counts scored, and their forces solved, in one call, each
equal to the one-grasp functions on its contacts, in the batch's order."""

from __future__ import annotations

import numpy as np
import pytest

import pingrasp as pg
from pingrasp.planning.sampling import surface_samples

GRAVITY = [0.0, 0.0, -9.81, 0.0, 0.0, 0.0]


def ragged_sets(count: int = 24, contact_model: str = "point_friction", seed: int = 0):
    """Contact sets of 3, 4 and 5 contacts on the sphere, two mu values, and x axes that are not
    tangent_basis's (so a pyramid's orientation comes from the contact, not from a default)."""
    rng = np.random.default_rng(seed)
    points, normals = surface_samples("sphere", 2000, seed=seed)
    sets = []
    for k in range(count):
        picks = rng.choice(len(points), 3 + k % 3, replace=False)
        mu = (0.5, 0.8)[k % 2]
        contacts = []
        for i in picks:
            hint = rng.normal(size=3)
            contacts.append(
                pg.Contact.from_point_normal(
                    points[i],
                    normals[i],
                    contact_model,
                    mu,
                    0.002 if contact_model == "soft_finger" else 0.0,
                    x_axis=hint,
                )
            )
        sets.append(contacts)
    return sets


@pytest.mark.parametrize("cone", ["exact", "pyramid"])
def test_a_ragged_batch_scores_each_grasp_as_the_one_grasp_functions(cone):
    sets = ragged_sets()
    batch = pg.GraspBatch.from_contact_sets(sets, ids=[f"g{k}" for k in range(len(sets))])
    assert len(batch) == len(sets) and batch.ids[5] == "g5"
    assert sorted(batch.counts.tolist()) == sorted(len(c) for c in sets)
    scores = pg.score_grasps(batch, cone=cone, object_radius=0.05)
    closures = 0
    for k, contacts in enumerate(sets):
        single = pg.force_closure(contacts, cone=cone)
        assert scores.status[k] == single.status
        assert bool(scores.is_force_closure[k]) == single.is_force_closure
        if single.is_force_closure:
            closures += 1
            eps = pg.ferrari_canny(contacts, cone=cone, torque_scale=20.0).epsilon
            # The batch rebuilds each contact frame from its point and normal (rounding), and
            # the compiled pyramid batch grows the same polytope in its own order.
            assert scores.epsilon[k] == pytest.approx(eps, rel=1e-12 if cone == "exact" else 1e-9)
        else:
            assert scores.epsilon[k] == 0.0
    assert 0 < closures < len(sets)
    # The counters are the groups' own.
    parts = [
        pg.score_grasps(
            g.points, g.inward_normals, mu=g.one_mu, x_axes=g.x_axes, cone=cone, object_radius=0.05
        )
        for g in batch.groups
    ]
    for name in ("settled_by_rank", "settled_by_certificate", "solved", "solved_by_kernel"):
        assert getattr(scores, name) == sum(getattr(p, name) for p in parts)


def test_soft_fingers_and_per_grasp_torque_scales_reach_every_group():
    sets = ragged_sets(9, "soft_finger", seed=3)
    batch = pg.GraspBatch.from_contact_sets(sets)
    scales = np.linspace(5.0, 25.0, len(sets))
    scores = pg.score_grasps(batch, cone="pyramid", torque_scale=scales)
    np.testing.assert_array_equal(scores.torque_scale, scales)
    for k, contacts in enumerate(sets):
        if scores.is_force_closure[k]:
            eps = pg.ferrari_canny(contacts, cone="pyramid", torque_scale=scales[k]).epsilon
            assert scores.epsilon[k] == pytest.approx(eps, rel=1e-9)
    assert scores.is_force_closure.any()


def test_a_batch_of_one_count_is_the_array_call_bit_for_bit():
    points, normals = surface_samples("box", 500, seed=1)
    rng = np.random.default_rng(1)
    picks = np.array([rng.choice(len(points), 4, replace=False) for _ in range(40)])
    P, N = points[picks], normals[picks]
    arrays = pg.score_grasps(P, N, mu=0.6, cone="pyramid")
    batch = pg.score_grasps(pg.GraspBatch.from_arrays(P, N, mu=0.6), cone="pyramid")
    for field in ("is_force_closure", "margin", "epsilon", "status", "torque_scale"):
        np.testing.assert_array_equal(getattr(batch, field), getattr(arrays, field))


def test_ragged_forces_equal_the_one_grasp_qp_and_say_their_sizes():
    sets = ragged_sets(15, seed=2)
    batch = pg.GraspBatch.from_contact_sets(sets)
    forces = pg.batch_optimal_contact_forces(batch, GRAVITY)
    assert forces.sizes is not None and forces.forces.shape == (15, 15)
    feasible = 0
    for k, contacts in enumerate(sets):
        single = pg.optimal_contact_forces(contacts, GRAVITY)
        assert forces.sizes[k] == 3 * len(contacts)
        assert np.isnan(forces.forces[k, forces.sizes[k] :]).all()
        assert forces[k].forces.shape == (3 * len(contacts),)
        assert bool(forces.feasible[k]) == single.feasible
        if single.feasible:
            feasible += 1
            np.testing.assert_allclose(forces[k].forces, single.forces, atol=1e-9)
    assert 0 < feasible
    # Wrenches may differ per grasp, in the batch's order.
    per_grasp = np.tile(GRAVITY, (15, 1)) * np.arange(1, 16)[:, None]
    scaled = pg.batch_optimal_contact_forces(batch, external_wrenches=per_grasp)
    ok = forces.feasible
    np.testing.assert_allclose(scaled.norm[ok], forces.norm[ok] * np.arange(1, 16)[ok], rtol=1e-9)


def test_one_count_gives_plain_forces():
    sets = [c for c in ragged_sets(12) if len(c) == 4]
    forces = pg.batch_optimal_contact_forces(pg.GraspBatch.from_contact_sets(sets), GRAVITY)
    assert forces.sizes is None and forces.forces.shape == (len(sets), 12)


def test_what_a_batch_holds_cannot_be_given_twice_or_wrong():
    sets = ragged_sets(4)
    batch = pg.GraspBatch.from_contact_sets(sets)
    with pytest.raises(pg.InvalidInputError, match="GraspBatch and mu"):
        pg.score_grasps(batch, mu=0.5)
    with pytest.raises(pg.InvalidInputError, match="model, x_axes"):
        pg.score_grasps(batch, contact_model="soft_finger", x_axes=np.zeros((4, 3, 3)))
    with pytest.raises(pg.InvalidInputError, match="GraspBatch and mu"):
        pg.batch_optimal_contact_forces(batch, GRAVITY, mu=0.5)
    with pytest.raises(pg.InvalidInputError, match="needs external_wrenches"):
        pg.batch_optimal_contact_forces(batch)
    with pytest.raises(pg.ShapeError, match="torque_scale"):
        pg.score_grasps(batch, torque_scale=[1.0, 2.0])
    with pytest.raises(pg.ShapeError, match="external_wrenches"):
        pg.batch_optimal_contact_forces(batch, np.zeros((3, 6)))
    with pytest.raises(pg.EmptyGraspError, match=r"contact_sets\[1\]"):
        pg.GraspBatch.from_contact_sets([sets[0], []])
    with pytest.raises(pg.InvalidTypeError, match=r"contact_sets\[0\]"):
        pg.GraspBatch.from_contact_sets([[np.zeros(3)]])
    with pytest.raises(pg.InvalidTypeError):
        pg.GraspBatch.from_contact_sets(sets[0][0])
    soft = pg.Contact.from_point_normal(
        [0, 0, 0.05], [0, 0, -1], "soft_finger", sets[1][0].mu, 0.001
    )
    with pytest.raises(pg.InvalidInputError, match="one contact model"):
        pg.GraspBatch.from_contact_sets([sets[0], [soft, *sets[1][1:]]])
    other = pg.Contact.from_point_normal([0, 0, 0.05], [0, 0, -1], "point_friction", 0.1)
    with pytest.raises(pg.InvalidInputError, match="one mu per grasp"):
        pg.GraspBatch.from_contact_sets([[other, *sets[0][1:]]])
    P, N = batch.groups[0].points, batch.groups[0].inward_normals
    for mu in ([0.5, True], [0.5, -1.0], "0.5", [np.nan, 0.5]):
        with pytest.raises(pg.InvalidFrictionError):
            pg.GraspBatch.from_arrays(P[:2], N[:2], mu=mu)
    with pytest.raises(pg.ShapeError, match="mu"):
        pg.GraspBatch.from_arrays(P[:2], N[:2], mu=[0.5])
    with pytest.raises(pg.ShapeError, match="inward_normals"):
        pg.GraspBatch.from_arrays(P[:2], N[:1], mu=0.5)
    with pytest.raises(pg.InvalidNormalError):
        pg.GraspBatch.from_arrays(P[:1], 2.0 * N[:1], mu=0.5)
    with pytest.raises(pg.NonFiniteError):
        pg.GraspBatch.from_arrays(np.full((1, 3, 3), np.nan), N[:1], mu=0.5)
    with pytest.raises(pg.ShapeError, match="ids"):
        pg.GraspBatch.from_arrays(P[:2], N[:2], mu=0.5, ids=["a"])


def test_a_batch_is_frozen_and_its_contacts_come_back():
    sets = ragged_sets(5)
    batch = pg.GraspBatch.from_contact_sets(sets)
    with pytest.raises(ValueError, match="read-only"):
        batch.points[0, 0] = 1.0
    with pytest.raises(AttributeError):
        batch.mu = np.zeros(5)  # type: ignore[misc]
    assert batch.groups is batch.groups  # grouped once
    for k, contacts in enumerate(sets):
        again = batch.contacts(k)
        for a, b in zip(again, contacts, strict=True):
            assert (
                a.oMc.isApprox(b.oMc, 1e-12) and a.mu == b.mu and a.contact_model is b.contact_model
            )
    with pytest.raises(IndexError):
        batch.contacts(5)
    # The caller's arrays are neither frozen nor shared.
    points = np.array(batch.points)
    normals = np.array(batch.inward_normals)
    again = pg.GraspBatch(points, normals, None, np.array(batch.offsets), np.array(batch.mu))
    points[0, 0] += 1.0  # still writable
    assert again.points[0, 0] == batch.points[0, 0]


def test_a_ragged_batch_of_arrays_is_each_count_s_array_call_bit_for_bit():
    points, normals = surface_samples("bottle", 800, seed=4)
    rng = np.random.default_rng(4)
    picks = [rng.choice(len(points), 3 + k % 2, replace=False) for k in range(30)]
    batch = pg.GraspBatch.from_arrays(
        [points[p] for p in picks], [normals[p] for p in picks], mu=0.7
    )
    scores = pg.score_grasps(batch)
    for n in (3, 4):
        index = [k for k, p in enumerate(picks) if len(p) == n]
        alone = pg.score_grasps(
            np.array([points[picks[k]] for k in index]),
            np.array([normals[picks[k]] for k in index]),
            mu=0.7,
        )
        for field in ("is_force_closure", "margin", "epsilon", "status", "torque_scale"):
            np.testing.assert_array_equal(getattr(scores, field)[index], getattr(alone, field))


def test_a_bool_among_friction_coefficients_is_refused():
    # [0.5, True] is a float array to NumPy: it used to be scored with mu = 1 for the second grasp.
    points, normals = surface_samples("sphere", 100, seed=0)
    P, N = np.stack([points[:3], points[3:6]]), np.stack([normals[:3], normals[3:6]])
    with pytest.raises(pg.InvalidTypeError, match="not booleans"):
        pg.score_grasps(P, N, mu=[0.5, True])


def test_robust_quality_and_tolerances_of_a_ragged_batch_are_each_group_s():
    sets = ragged_sets(12, seed=5)
    batch = pg.GraspBatch.from_contact_sets(sets)
    robust = pg.robust_quality(batch, position_sigma=0.002, samples=6, seed=3, cone="pyramid")
    tolerances = pg.closure_tolerances(batch, cone="pyramid", object_radius=0.05)
    for group in batch.groups_by_mu:
        alone = pg.robust_quality(
            group.points,
            group.inward_normals,
            mu=float(group.mu[0]),
            x_axes=group.x_axes,
            position_sigma=0.002,
            samples=6,
            seed=3,
            cone="pyramid",
        )
        np.testing.assert_array_equal(robust.p_force_closure[group.index], alone.p_force_closure)
        np.testing.assert_array_equal(robust.epsilon_mean[group.index], alone.epsilon_mean)
        mine = pg.closure_tolerances(
            group.points,
            group.inward_normals,
            mu=float(group.mu[0]),
            x_axes=group.x_axes,
            cone="pyramid",
            object_radius=0.05,
        )
        np.testing.assert_array_equal(tolerances.position[group.index], mine.position)
    assert robust.samples == 6 and (tolerances.epsilon > 0).any()
    with pytest.raises(pg.InvalidInputError, match="GraspBatch and mu"):
        pg.robust_quality(batch, mu=0.5)
    with pytest.raises(pg.InvalidInputError, match="needs mu"):
        pg.robust_quality(batch.groups[0].points, batch.groups[0].inward_normals)
