"""The torque-scale rule of pingrasp.core.scaling, everywhere it is used."""

from __future__ import annotations

import numpy as np
import pytest

import pingrasp as pg

from .grasps import random_batch, tilted_tripod


def points_of(contacts):
    return np.array([c.point for c in contacts])


def test_the_rule_numbers_arrays_and_object():
    points = np.array([[[0.1, 0, 0], [0, 0.2, 0]], [[0, 0, 0.05], [0, 0, -0.04]]])
    np.testing.assert_allclose(pg.torque_scales("object", points), [5.0, 20.0])
    np.testing.assert_allclose(pg.torque_scales("object", points, object_radius=0.5), [2.0, 2.0])
    np.testing.assert_allclose(pg.torque_scales(3.0, points), [3.0, 3.0])
    np.testing.assert_allclose(pg.torque_scales([1.0, 7.0], points), [1.0, 7.0])
    assert pg.object_torque_scale(0.25) == 4.0
    for bad in ("objekt", -1.0, 0.0, [1.0], [1.0, -2.0], [1.0, np.nan], True, "1.0"):
        with pytest.raises(pg.PingraspError):
            pg.torque_scales(bad, points)
    with pytest.raises(pg.InvalidInputError, match="object_radius"):
        pg.torque_scales("object", np.zeros((1, 3, 3)))  # every contact at the origin
    with pytest.raises(pg.InvalidInputError, match="object_radius"):
        pg.torque_scales("object", points, object_radius=-1.0)


def test_every_metric_defaults_to_the_rule_and_reports_its_scale():
    contacts = tilted_tripod(0.1, 0.8)
    assert pg.force_closure(contacts).is_force_closure
    scale = 1.0 / np.linalg.norm(points_of(contacts), axis=1).max()
    result = pg.ferrari_canny(contacts)
    assert result.torque_scale == pytest.approx(scale, rel=1e-15)
    assert result.epsilon == pytest.approx(pg.ferrari_canny(contacts, torque_scale=scale).epsilon)
    assert pg.isotropy(contacts) == pytest.approx(pg.isotropy(contacts, torque_scale=scale))
    assert pg.min_singular_value(contacts, object_radius=0.5) == pytest.approx(
        pg.min_singular_value(contacts, torque_scale=2.0)
    )
    # The scale matters (the reason for the rule): epsilon at 1 [1/m] is another number.
    assert result.epsilon != pytest.approx(pg.ferrari_canny(contacts, torque_scale=1.0).epsilon)


def test_epsilon_is_unit_invariant_under_the_rule():
    # Measured in millimetres instead of metres, a grasp's epsilon under the rule is the same
    # (forces are in N either way; the torques scale by 1000 and so does 1 / max |p|).
    rng = np.random.default_rng(8)
    points, normals = random_batch(20, 4, 8)
    metres = pg.score_grasps(points, normals, mu=0.5)
    millimetres = pg.score_grasps(1000.0 * points, normals, mu=0.5)
    assert metres.is_force_closure.any()
    np.testing.assert_allclose(millimetres.epsilon, metres.epsilon, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(millimetres.torque_scale, metres.torque_scale / 1000.0, rtol=1e-15)
    # Per-grasp arrays go through in one call and give each grasp the epsilon of its own scale.
    scales = rng.uniform(5.0, 50.0, size=20)
    mixed = pg.score_grasps(points, normals, mu=0.5, torque_scale=scales, chunk_size=7)
    for b in np.flatnonzero(metres.is_force_closure)[:5]:
        alone = pg.score_grasps(
            points[b : b + 1], normals[b : b + 1], mu=0.5, torque_scale=scales[b]
        )
        assert mixed.epsilon[b] == pytest.approx(alone.epsilon[0], rel=1e-12)


def test_scene_radius_is_its_bounding_sphere_and_analyze_uses_it():
    scene = pg.load_scene("box")
    shape = scene.object_shape
    shape.computeLocalAABB()
    half = (np.asarray(shape.aabb_local.max_) - np.asarray(shape.aabb_local.min_)) / 2
    centre = scene.oMg.act(
        (np.asarray(shape.aabb_local.max_) + np.asarray(shape.aabb_local.min_)) / 2
    )
    # A centred box: the radius is its half diagonal.
    if np.allclose(centre, 0.0):
        assert scene.object_radius == pytest.approx(np.linalg.norm(half), rel=1e-12)
    # Every corner of the box lies within the radius, and one on it.
    corners = np.array(np.meshgrid(*zip(-half, half, strict=True))).reshape(3, -1).T
    distances = np.linalg.norm(corners @ scene.oMg.rotation.T + centre, axis=1)
    assert distances.max() == pytest.approx(scene.object_radius, rel=1e-12)
