"""Other tools' epsilon, reproduced: Dex-Net, GraspIt! and DexGraspBench (for comparing numbers).

Every tool computes "the Ferrari-Canny epsilon" as the distance from the origin to the boundary of a
grasp wrench space, but each builds that space differently (friction-cone edges, torque reference
point, torque scaling, soft-finger model), so their numbers for one grasp differ by factors. This
module builds each tool's wrench set from contact points and inward normals exactly as its source
does, and measures it as the tool does; :func:`peer_epsilon` returns the epsilon and also the number
the tool itself reports (its sentinel or transform). pingrasp's own convention is
:func:`pingrasp.ferrari_canny` (the exact friction cones by default, or inscribed pyramids with
``cone="pyramid"``; torques about the object origin, the torque-scale rule of
:mod:`pingrasp.core.scaling`).

For a contact at p with inward unit normal n, friction coefficient mu, k edges, tangent basis
(t1, t2) and angles :math:`\\theta_j = 2\\pi j / k`:

- ``"dexnet"``: ``BerkeleyAutomation/dex-net``, ``src/dexnet/grasping/contacts.py``
  (``Contact3D.friction_cone``, ``torques``) and ``quality.py``
  (``PointGraspMetrics3D.grasp_matrix``, ``ferrari_canny_L1``). Forces
  :math:`f_j = n + \\mu(t_1\\cos\\theta_j + t_2\\sin\\theta_j)` (normal force magnitude 1, the
  approach along the normal), torques :math:`(p - c)\\times f_j` about the object's centre of mass
  c, the torque rows times ``torque_scaling`` (when the config gives none: 1 / the median of the
  mesh bounding box's maximum corner); soft fingers add the two columns
  :math:`[0; \\pm\\pi r^2\\mu\\, s\\, n]` per contact (finger radius r). Epsilon: the smallest
  distance from the origin to a facet of the hull (Dex-Net takes the minimum-norm point of each
  triangulated facet; for a hull containing the origin that is the smallest facet-plane distance).
  Dex-Net decides "origin inside" with a QP threshold (1e-3) and a count of positive weights;
  pingrasp decides it with its exact closure LP instead, so the two differ only for grasps within
  1e-3 of the closure boundary. Reported: epsilon, or 0.
- ``"graspit"``: ``graspit-simulator/graspit``, ``src/contact/contact.cpp``
  (``Contact::wrenchFromFrictionEdge``, ``computeWrenches``; tangents from the normal crossed
  with x, or with z when the normal is along x), ``src/gws.cpp``
  (``GWS::buildHyperplanesFromWrenches``: qhull with ``Pp n Qx QJ C-0.0001``, at commit 83a6d4c;
  ``Pp`` and ``n`` only set its output, so pingrasp passes ``Qx QJ C-0.0001``) and ``src/quality.cpp`` (``QualEpsilon::evaluate``). Forces as Dex-Net's,
  torques :math:`(p - c)\\times f_j / R` with R the object's maximum radius about its centre of
  gravity c (``getMaxRadius``). Epsilon: the smallest :math:`-b` over the hull's facet planes
  :math:`a^T w + b = 0`; reported -1 when a facet has the origin on its outer side (not force
  closure). ``QJ`` joggles the input (qhull's own random perturbation, about 1e-11 relative, from
  its fixed default seed), so the hull is simplicial and its facets move by that much. GraspIt!'s
  C++ is not run here (it needs Qt and Coin3D); this is a literal reading of those files.
- ``"dexgraspbench"``: ``DexGraspBench``, ``src/task/fc_metric/base.py``
  (``build_grasp_matrix``), ``q1.py`` (``calcu_q1_metric``) and ``src/util/rot_util.py``
  (``np_normal_to_rot``). Contact positions centred on their mean and divided by their mean
  distance from it (+1e-6); frame ``[n, a1, a2]`` with a1 the y axis (the z axis when
  :math:`|n_y| > 0.99`) made orthogonal to n and :math:`a_2 = n \\times a_1`; forces
  :math:`n + \\mu(a_1\\sin\\theta_j + a_2\\cos\\theta_j)` with the angles in float32, torques
  about the centroid, no other scaling; the origin is added to the points of the hull and epsilon
  is the smallest :math:`|b|` over its facets (0 for a grasp that is not force closure: the origin
  is then a vertex). Reported, as DexGraspBench does: 2 - epsilon (2 when qhull fails).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .._validation import (
    as_array,
    as_unit_vectors,
    check_edge_count,
    check_friction,
    check_positive,
)
from ..errors import InvalidInputError
from ..tolerances import ROUNDING

__all__ = [
    "CONVENTIONS",
    "GRASPIT_QHULL",
    "ObjectExtent",
    "PeerEpsilon",
    "peer_epsilon",
    "peer_wrenches",
]

#: Names of the epsilon conventions (``"pingrasp"`` is :func:`pingrasp.ferrari_canny`).
CONVENTIONS = ("pingrasp", "dexnet", "graspit", "dexgraspbench")

#: GraspIt!'s qhull options (``src/gws.cpp``, ``GWS::buildHyperplanesFromWrenches``), less the
#: output-only ``Pp n``.
GRASPIT_QHULL = "Qx QJ C-0.0001"


@dataclass(frozen=True)
class ObjectExtent:
    """What the peers' torque rules need to know of the object (object frame).

    Attributes:
        centre_of_mass: the torque reference point of Dex-Net and GraspIt! (3,) [m].
        aabb_max: the maximum corner of the object's bounding box (Dex-Net's
            ``mesh.bounding_box()[1]``) (3,) [m].
        max_radius: the largest distance of the object from its centre of mass (GraspIt!'s
            ``getMaxRadius``) [m].
    """

    centre_of_mass: np.ndarray
    aabb_max: np.ndarray
    max_radius: float


@dataclass(frozen=True, eq=False)
class PeerEpsilon:
    """A peer tool's epsilon of one grasp.

    Attributes:
        epsilon: the distance from the origin to the boundary of the tool's grasp wrench space,
            0 when the grasp is not force closure (in the tool's units).
        reported: the number the tool itself returns (its sentinel or transform; see the module).
        convention: the tool.
        torque_scale: the factor the tool's torque rows were multiplied by [1/m] (DexGraspBench:
            1 / the mean contact distance from the centroid).
        force_closure: whether the origin is inside the tool's wrench hull.
        weakest_wrench: the unit outward normal of the nearest facet (the tool's wrench
            coordinates), NaN when not force closure.
        num_facets: facets of the tool's hull (0 when it was not built).
    """

    epsilon: float
    reported: float
    convention: str
    torque_scale: float
    force_closure: bool
    weakest_wrench: np.ndarray
    num_facets: int


#: Dex-Net's ``Contact3D.tangents(align_axes=True, max_samples=1000)``: the angles it tries.
_DEXNET_SAMPLES = 1000


def _dexnet_angles() -> np.ndarray:
    # theta = theta + d_theta, 1000 times from 0: the same sums in the same order (accumulate).
    steps = np.full(_DEXNET_SAMPLES, 2 * np.pi / float(_DEXNET_SAMPLES))
    steps[0] = 0.0
    return np.add.accumulate(steps)


_DEXNET_THETAS = _dexnet_angles()


def _dexnet_tangents(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    # Dex-Net's Contact3D.tangents (contacts.py): the SVD of the direction gives two orthonormal
    # tangents, made right handed; then, as friction_cone() calls it with align_axes=True, the
    # first tangent is turned towards the object's x axis: of the 1000 angles theta it tries,
    # the first whose cos(theta) x + sin(theta) y has the largest (and positive) x component.
    direction = normal.reshape(3, 1)
    U, _, _ = np.linalg.svd(direction)
    x, y = U[:, 1], U[:, 2]
    if np.cross(x, y) @ normal < 0:
        y = -y
    along = np.cos(_DEXNET_THETAS) * x[0] + np.sin(_DEXNET_THETAS) * y[0]
    best = int(np.argmax(along)) if along.max() > 0 else 0
    theta = _DEXNET_THETAS[best]
    v = np.cos(theta) * x + np.sin(theta) * y
    return v, np.cross(normal, v)


def _graspit_tangents(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    # GraspIt!'s Contact constructor: x = n x e_x (n x e_z when n is along e_x), y = n x x.
    if abs(normal @ np.array([1.0, 0.0, 0.0])) > 1.0 - 2.2e-16:
        x = np.cross(normal, [0.0, 0.0, 1.0])
    else:
        x = np.cross(normal, [1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(normal, x)
    return x, y / np.linalg.norm(y)


def _dexgraspbench_frame(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    base = np.array([0.0, 1.0, 0.0]) if abs(normal[1]) <= 0.99 else np.array([0.0, 0.0, 1.0])
    a1 = base - (base @ normal) * normal
    a1 /= max(np.linalg.norm(a1), 1e-12)
    return a1, np.cross(normal, a1)


def peer_wrenches(
    points: npt.ArrayLike,
    inward_normals: npt.ArrayLike,
    convention: str,
    *,
    mu: float,
    cone_edges: int = 8,
    soft_finger_radius: float | None = None,
    extent: ObjectExtent | None = None,
    torque_scale: float | None = None,
) -> tuple[np.ndarray, float]:
    """The wrench set (6, k) a peer tool builds for a grasp, and the torque scale it applied.

    Args:
        points: contact points (n, 3) [m], object frame.
        inward_normals: unit inward normals (n, 3).
        convention: ``"dexnet"``, ``"graspit"`` or ``"dexgraspbench"``.
        mu: friction coefficient [-].
        cone_edges: edges of each friction cone (Dex-Net's ``num_cone_faces``; GraspIt!'s point
            contacts use 8; DexGraspBench's ``num_friction_approx``).
        soft_finger_radius: Dex-Net only: soft fingers with this finger radius [m].
        extent: the object (Dex-Net: centre of mass and bounding box; GraspIt!: centre of mass and
            max radius). Without it the centre of mass is the object origin.
        torque_scale: Dex-Net's ``torque_scaling`` [1/m] (default: from ``extent``); GraspIt!:
            1 / the max radius (default: from ``extent``).
    """
    points = as_array(points, (None, 3), "points")
    normals = as_unit_vectors(
        as_array(inward_normals, points.shape, "inward_normals"), "inward_normals"
    )
    mu = check_friction(mu, "mu")
    k = check_edge_count(cone_edges)
    if convention not in CONVENTIONS[1:]:
        raise InvalidInputError(
            f"convention must be one of {', '.join(CONVENTIONS[1:])} here, got {convention!r}"
        )
    if soft_finger_radius is not None and convention != "dexnet":
        raise InvalidInputError("soft_finger_radius is Dex-Net's soft-finger model only")
    centre = np.zeros(3) if extent is None else np.asarray(extent.centre_of_mass, dtype=float)
    radius = 1.0
    if convention == "dexgraspbench":
        # As DexGraspBench: the angles, and their sines and cosines, in float32.
        angles = np.arange(k).astype(np.float32) * 2 * np.pi / k
        sines, cosines = np.sin(angles).astype(np.float64), np.cos(angles).astype(np.float64)
        relative = points - points.mean(axis=0)
        relative = relative / (np.linalg.norm(relative, axis=1).mean() + 1e-6)
        columns = []
        for p, n in zip(relative, normals, strict=True):
            a1, a2 = _dexgraspbench_frame(n)
            for sine, cosine in zip(sines, cosines, strict=True):
                f = n + mu * sine * a1 + mu * cosine * a2
                columns.append(np.concatenate([f, np.cross(p, f)]))
        scale = 1.0 / (np.linalg.norm(points - points.mean(axis=0), axis=1).mean() + 1e-6)
        return np.array(columns).T, float(scale)
    if convention == "dexnet":
        if torque_scale is None:
            if extent is None:
                raise InvalidInputError(
                    "Dex-Net's torque_scaling: pass torque_scale [1/m] or an ObjectExtent (it "
                    "uses 1 / the median of the bounding box's maximum corner)"
                )
            torque_scale = 1.0 / float(np.median(extent.aabb_max))
        scale = check_positive(torque_scale, "torque_scale", "[1/m]")
        tangents = _dexnet_tangents
    else:
        if torque_scale is None:
            if extent is None:
                raise InvalidInputError(
                    "GraspIt! divides torques by the object's max radius: pass torque_scale "
                    "(= 1 / max radius) [1/m] or an ObjectExtent"
                )
            radius = check_positive(extent.max_radius, "max_radius", "[m]")
            scale = 1.0 / radius
        else:
            scale = check_positive(torque_scale, "torque_scale", "[1/m]")
            radius = 1.0 / scale
        tangents = _graspit_tangents
    theta = 2 * np.pi * np.arange(k) / k
    columns = []
    for p, n in zip(points, normals, strict=True):
        t1, t2 = tangents(n)
        for c, s in zip(np.cos(theta), np.sin(theta), strict=True):
            f = n + mu * (t1 * c + t2 * s)
            torque = np.cross(p - centre, f)
            # GraspIt! divides by its max radius, Dex-Net multiplies by torque_scaling: the same
            # number, rounded differently.
            torque = torque / radius if convention == "graspit" else scale * torque
            columns.append(np.concatenate([f, torque]))
    if soft_finger_radius is not None:
        radius = check_positive(soft_finger_radius, "soft_finger_radius", "[m]")
        for n in normals:
            torsion = np.pi * radius**2 * mu * scale * n
            columns.append(np.concatenate([np.zeros(3), torsion]))
            columns.append(np.concatenate([np.zeros(3), -torsion]))
    return np.array(columns).T, scale


def peer_epsilon(
    points: npt.ArrayLike,
    inward_normals: npt.ArrayLike,
    convention: str,
    *,
    mu: float,
    cone_edges: int = 8,
    soft_finger_radius: float | None = None,
    extent: ObjectExtent | None = None,
    torque_scale: float | None = None,
) -> PeerEpsilon:
    """A peer tool's epsilon of one grasp (see the module docstring and :func:`peer_wrenches`)."""
    from scipy.spatial import ConvexHull, QhullError

    from ._ladder import closure_outcome

    W, scale = peer_wrenches(
        points,
        inward_normals,
        convention,
        mu=mu,
        cone_edges=cone_edges,
        soft_finger_radius=soft_finger_radius,
        extent=extent,
        torque_scale=torque_scale,
    )
    nan = np.full(6, np.nan)
    if convention == "dexgraspbench":
        try:
            hull = ConvexHull(np.vstack([W.T, np.zeros((1, 6))]))
        except QhullError:
            return PeerEpsilon(0.0, 2.0, convention, scale, False, nan, 0)
        offsets = np.abs(hull.equations[:, -1])
        nearest = int(np.argmin(offsets))
        eps = float(min(2.0, offsets[nearest]))
        inside = eps > ROUNDING
        return PeerEpsilon(
            eps if inside else 0.0,
            2.0 - eps,
            convention,
            scale,
            inside,
            hull.equations[nearest, :-1] if inside else nan,
            len(offsets),
        )
    if convention == "graspit":
        try:
            hull = ConvexHull(W.T, qhull_options=GRASPIT_QHULL)
        except QhullError:  # GraspIt!'s "0 volume, quick exit": no hyperplanes
            return PeerEpsilon(0.0, -1.0, convention, scale, False, nan, 0)
        offsets = hull.equations[:, -1]
        if (offsets > 0).any():
            return PeerEpsilon(0.0, -1.0, convention, scale, False, nan, len(offsets))
    else:
        # Dex-Net: closure decided exactly (pingrasp's LP on Dex-Net's wrench set), then the hull.
        outcome = closure_outcome(W, np.asarray(points, dtype=float), False)
        if outcome.status != "force_closure":
            return PeerEpsilon(0.0, 0.0, convention, scale, False, nan, 0)
        hull = ConvexHull(W.T)
        offsets = hull.equations[:, -1]
    nearest = int(np.argmin(-offsets))
    eps = float(-offsets[nearest])
    return PeerEpsilon(
        eps, eps, convention, scale, True, hull.equations[nearest, :-1], len(offsets)
    )
