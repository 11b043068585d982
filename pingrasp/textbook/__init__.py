"""The seed's worked problems (Murray, Li and Sastry, ch. 5-6), apart from the grasp pipeline.

- :mod:`~pingrasp.textbook.grasps`: the textbook grasps as contact lists: the rectangle, the
  n-finger circle, the seven-finger box and the planar gallery (problems 2-4).
- :mod:`~pingrasp.textbook.surfaces`: surface charts, curvature, Theorem 1 and rolling contact
  (problem 5).
- :mod:`~pingrasp.textbook.lagrange`: constrained dynamics with Lagrange multipliers, checked
  against Pinocchio (problem 6).

The grasp pipeline (scene, contacts, grasp map, closure and quality, planning, dynamics) does not
import them; the tests and examples use them as closed-form references.
"""

from __future__ import annotations

from . import grasps as grasps
from . import lagrange as lagrange
from . import surfaces as surfaces

__all__ = ["grasps", "lagrange", "surfaces"]
