"""FRoGGeR's min-weight metric: its value against pingrasp's closure margin and a re-derived LP, its
gradient against central finite differences."""

from __future__ import annotations

import numpy as np
import pytest

import pingrasp as pg

from .grasps import random_batch


def grasp(seed: int, n: int = 4):
    points, normals = random_batch(1, n, seed)
    return points[0], normals[0]


@pytest.mark.parametrize("seed", range(6))
def test_value_is_the_closure_margin_over_k(seed):
    # max min alpha over {W a = 0, 1'a = 1} equals pingrasp's margin / k (same LP, rescaled), for
    # the same wrenches (4-edge pyramids, torques about the origin times the torque scale).
    points, normals = grasp(seed)
    result = pg.min_weight(points, normals, mu=0.5, torque_scale=20.0)
    contacts = [
        pg.Contact.from_point_normal(p, n, "point_friction", 0.5)
        for p, n in zip(points, normals, strict=True)
    ]
    closure = pg.force_closure(contacts, cone="pyramid", cone_edges=4)
    assert (result.value > 1e-9) == closure.is_force_closure
    if closure.is_force_closure:
        assert result.value == pytest.approx(closure.margin / 16, rel=1e-6)
    W = pg.primitive_wrenches(contacts, cone_edges=4)
    W[3:] *= 20.0
    np.testing.assert_allclose(W @ result.alpha, 0.0, atol=1e-9)
    assert result.alpha.min() == pytest.approx(result.value, abs=1e-9)


def tilted(points, normals, i, step):
    out = normals.copy()
    out[i] = (normals[i] + step) / np.linalg.norm(normals[i] + step)
    return pg.min_weight(points, out, mu=0.5, torque_scale=20.0).value


@pytest.mark.parametrize("seed", [0, 1, 3, 7])
def test_gradient_matches_central_differences(seed):
    points, normals = grasp(seed)
    result = pg.min_weight(points, normals, mu=0.5, torque_scale=20.0)
    h = 1e-6
    for i in range(len(points)):
        for axis in range(3):
            step = np.zeros_like(points)
            step[i, axis] = h
            up = pg.min_weight(points + step, normals, mu=0.5, torque_scale=20.0).value
            down = pg.min_weight(points - step, normals, mu=0.5, torque_scale=20.0).value
            assert result.d_points[i, axis] == pytest.approx(
                (up - down) / (2 * h), rel=1e-4, abs=1e-6
            )
        # Normals: along the two tangent directions, renormalised (a step on the sphere).
        frame = pg.tangent_basis(normals[i])
        for t in (frame[:, 0], frame[:, 1]):
            fd = (tilted(points, normals, i, h * t) - tilted(points, normals, i, -h * t)) / (2 * h)
            assert result.d_normals[i] @ t == pytest.approx(fd, rel=1e-4, abs=1e-6)
        assert abs(result.d_normals[i] @ normals[i]) < 1e-12  # tangential


def test_min_weight_bad_input():
    points, normals = grasp(0)
    with pytest.raises(pg.PingraspError):
        pg.min_weight(points, normals, mu=-0.5)
    with pytest.raises(pg.ShapeError):
        pg.min_weight(points, normals[:2], mu=0.5)
