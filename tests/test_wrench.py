"""The wrench conditioning T (torques about the contacts' centroid, scaled by their spread)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pingrasp.core._wrench import condition, condition_dual, conditioning

finite = st.floats(-10.0, 10.0, allow_nan=False)


def transform(centre, scale, planar):
    """T written out: [[I, 0], [-s [c]x, s I]] (spatial), or its planar rows."""
    T = np.eye(6)
    T[3:, :3] = -scale * pin.skew(centre)
    T[3:, 3:] *= scale
    if planar:
        return T[np.ix_([0, 1, 5], [0, 1, 5])]
    return T


@settings(max_examples=60, deadline=None)
@given(arrays(float, (6,), elements=finite), arrays(float, (4, 3), elements=finite), st.booleans())
def test_one_wrench_and_a_batch_are_conditioned_alike_and_as_t_says(w, points, planar):
    centre, scale = conditioning(points)
    wrench = w[[0, 1, 5]] if planar else w
    T = transform(centre, float(scale), planar)
    one = condition(wrench, centre, scale, planar)
    np.testing.assert_allclose(one, T @ wrench, rtol=1e-12, atol=1e-12)
    batch = condition(wrench[None, :, None], centre[None], np.reshape(scale, 1), planar)
    np.testing.assert_allclose(one, batch[0, :, 0], rtol=1e-13, atol=1e-13)
    # T^T for the duals: u . (T w) = (T^T u) . w
    u = np.roll(w, 1)[: len(wrench)]
    dual = condition_dual(u, centre, scale, planar)
    assert np.isclose(dual @ wrench, u @ one, rtol=1e-10, atol=1e-10)


@settings(max_examples=200, deadline=None)
@given(
    n=st.integers(2, 16),
    exponent=st.floats(-100, 100),
    seed=st.integers(0, 2**32 - 1),
)
def test_one_grasp_conditioning_on_floats_equals_the_array_formula(n, exponent, seed):
    # One small grasp is conditioned on plain floats; the numbers must be NumPy's, bit for bit.
    points = np.random.default_rng(seed).normal(size=(n, 3)) * 10.0**exponent
    centre, scale = conditioning(points)
    expected = points.mean(axis=0)
    np.testing.assert_array_equal(centre, expected)
    assert float(scale) == 1.0 / np.abs(points - expected).max()
    batch_centre, batch_scale = conditioning(points[None])
    np.testing.assert_array_equal(batch_centre[0], centre)
    assert float(batch_scale[0]) == float(scale)
