"""Hypothesis strategies shared by the tests, and the hypothesis profile.

Hypothesis runs derandomized (a fixed seed derived from each test), so every run of the suite draws
the same examples: a failure seen once is seen again.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

settings.register_profile(
    "pingrasp",
    max_examples=150,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile("pingrasp")

finite = st.floats(min_value=-10.0, max_value=10.0, allow_nan=False, allow_infinity=False)
vectors3 = st.tuples(finite, finite, finite).map(np.array)
wrenches = st.tuples(*[finite] * 6).map(np.array)


def _se3(quaternion: tuple[float, float, float, float], translation: np.ndarray) -> pin.SE3:
    q = np.array(quaternion)
    # A quaternion near zero has no direction: fall back to the identity rotation.
    if np.linalg.norm(q) < 1e-3:
        q = np.array([0.0, 0.0, 0.0, 1.0])
    q /= np.linalg.norm(q)
    return pin.SE3(pin.Quaternion(q[3], q[0], q[1], q[2]).matrix(), translation)


unit = st.floats(min_value=-1.0, max_value=1.0, allow_nan=False)
poses = st.builds(_se3, st.tuples(unit, unit, unit, unit), vectors3)


@st.composite
def unit_vectors(draw: st.DrawFn) -> np.ndarray:
    v = draw(st.tuples(unit, unit, unit).map(np.array))
    norm = np.linalg.norm(v)
    return v / norm if norm > 1e-3 else np.array([0.0, 0.0, 1.0])
