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
