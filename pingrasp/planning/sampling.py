"""Candidate contacts on an object's surface: uniform surface samples, antipodal pairs, n-contact sets.

- :func:`surface_samples`: points uniform by area on the object's collision surface, with inward
  unit normals, in the object frame (boxes, spheres, cylinders exactly; meshes by triangles, with
  each triangle's normal; a convex hull by its faces).
- :func:`sample_contacts` with two contacts: Dex-Net's antipodal rule. A pair (p1, n1), (p2, n2) is
  antipodal for friction coefficient mu when the line between the points lies inside both friction
  cones: the angle between :math:`p_2 - p_1` and the inward normal :math:`n_1` is at most
  :math:`\\arctan\\mu`, and so is the angle between :math:`p_1 - p_2` and :math:`n_2`. Such a pair
  with soft fingers is force closure (MLS Prop. 5.7 for two soft fingers); pingrasp draws surface
  samples, pairs every two of them, and keeps the pairs that satisfy the rule exactly.
- with three or more contacts: sets of surface samples drawn at random and kept when they are
  force closure (:func:`~pingrasp.score_grasps`, ``margin=False``; the exact cones by default,
  the inscribed pyramids with ``cone="pyramid"``): rejection by the closure test itself.

The output, ``(points, inward_normals)`` of shape (B, n, 3), feeds :func:`~pingrasp.score_grasps`.
"""

from __future__ import annotations

import os

import coal
import numpy as np
import pinocchio as pin

from .._validation import check_friction, check_int, check_seed
from ..errors import InvalidTypeError, ModelError

__all__ = ["antipodal", "sample_contacts", "surface_samples"]

#: Surface samples drawn per requested grasp (pairs or sets are drawn from them).
SAMPLES_PER_GRASP = 8


def _triangles(shape: coal.CollisionGeometry) -> tuple[np.ndarray, np.ndarray]:
    """Triangles (T, 3, 3) and their outward unit normals (T, 3) of a mesh or convex shape."""
    if isinstance(shape, coal.BVHModelBase):
        vertices = np.asarray(shape.vertices())
        indices = [shape.tri_indices(i) for i in range(shape.num_tris)]
        faces = np.array([[t[0], t[1], t[2]] for t in indices])
        triangles = vertices[faces]
    elif isinstance(shape, coal.ConvexBase):
        vertices = np.asarray(shape.points())
        triangles = []
        for k in range(shape.num_polygons):
            polygon = shape.polygons(k)
            ids = [polygon[i] for i in range(polygon.size())]
            triangles += [vertices[[ids[0], ids[i], ids[i + 1]]] for i in range(1, len(ids) - 1)]
        triangles = np.array(triangles)
    else:
        raise ModelError(f"no surface sampler for a coal {type(shape).__name__}")
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    lengths = np.linalg.norm(normals, axis=1)
    keep = lengths > 0
    return triangles[keep], normals[keep] / lengths[keep, None]


def _samples_in_geometry_frame(
    shape: coal.CollisionGeometry, count: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Points uniform by area on ``shape`` and their OUTWARD normals, in the shape's own frame."""
    if isinstance(shape, coal.Sphere):
        n = rng.normal(size=(count, 3))
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        return shape.radius * n, n
    if isinstance(shape, coal.Box):
        half = np.asarray(shape.halfSide)
        areas = np.array([half[1] * half[2], half[0] * half[2], half[0] * half[1]] * 2)
        faces = rng.choice(6, size=count, p=areas / areas.sum())
        axis, sign = faces % 3, np.where(faces < 3, 1.0, -1.0)
        points = rng.uniform(-1.0, 1.0, size=(count, 3)) * half
        points[np.arange(count), axis] = sign * half[axis]
        normals = np.zeros((count, 3))
        normals[np.arange(count), axis] = sign
        return points, normals
    if isinstance(shape, coal.Cylinder):
        r, h = shape.radius, shape.halfLength
        side, cap = 2 * np.pi * r * 2 * h, np.pi * r * r
        on_side = rng.uniform(size=count) < side / (side + 2 * cap)
        theta = rng.uniform(0.0, 2 * np.pi, size=count)
        radius = np.where(on_side, r, r * np.sqrt(rng.uniform(size=count)))
        z = np.where(
            on_side, rng.uniform(-h, h, size=count), np.where(rng.uniform(size=count) < 0.5, h, -h)
        )
        points = np.column_stack([radius * np.cos(theta), radius * np.sin(theta), z])
        normals = np.where(
            on_side[:, None],
            np.column_stack([np.cos(theta), np.sin(theta), np.zeros(count)]),
            np.column_stack([np.zeros(count), np.zeros(count), np.sign(z)]),
        )
        return points, normals
    triangles, normals = _triangles(shape)
    areas = 0.5 * np.linalg.norm(
        np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0]), axis=1
    )
    chosen = rng.choice(len(triangles), size=count, p=areas / areas.sum())
    u, v = rng.uniform(size=(2, count))
    flip = u + v > 1.0
    u, v = np.where(flip, 1.0 - u, u), np.where(flip, 1.0 - v, v)
    t = triangles[chosen]
    points = t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])
    return points, normals[chosen]


def _shape_of(obj: object) -> tuple[coal.CollisionGeometry, pin.SE3]:
    from ..scene.scene import Scene, load_scene

    if isinstance(obj, Scene):
        return obj.object_shape, obj.oMg
    if isinstance(obj, str | os.PathLike):
        scene = load_scene(obj)
        return scene.object_shape, scene.oMg
    raise InvalidTypeError("obj", "a Scene, a shipped object's name or a path", obj)


def surface_samples(
    obj: object, count: int, *, seed: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """``count`` points uniform by area on the object's surface, with inward unit normals.

    Args:
        obj: a :class:`~pingrasp.Scene`, a shipped object's name or a URDF/mesh path.
        count: how many points.
        seed: the random seed (same seed, same points).

    Returns:
        ``(points, inward_normals)``, each (count, 3), in the object frame [m], [-].
    """
    count = check_int(count, "count", 1, 10_000_000)
    shape, oMg = _shape_of(obj)
    rng = np.random.default_rng(check_seed(seed))
    points, outward = _samples_in_geometry_frame(shape, count, rng)
    return points @ oMg.rotation.T + oMg.translation, -(outward @ oMg.rotation.T)


def antipodal(points: np.ndarray, inward_normals: np.ndarray, mu: float) -> np.ndarray:
    """Whether each pair ``(points[b, 0], points[b, 1])`` satisfies the antipodal rule (B,) bool.

    :math:`\\angle(p_2 - p_1, n_1) \\le \\arctan\\mu` and :math:`\\angle(p_1 - p_2, n_2) \\le
    \\arctan\\mu`, written as :math:`n_1^T d \\ge \\cos(\\arctan\\mu) \\|d\\|` with
    :math:`d = p_2 - p_1` (and the same at the other end); coincident points are not antipodal.
    """
    d = points[:, 1] - points[:, 0]
    length = np.linalg.norm(d, axis=1)
    cosine = np.cos(np.arctan(check_friction(mu, "mu")))
    first = np.einsum("bi,bi->b", inward_normals[:, 0], d) >= cosine * length
    second = np.einsum("bi,bi->b", inward_normals[:, 1], -d) >= cosine * length
    return first & second & (length > 0)


def sample_contacts(
    obj: object,
    n_contacts: int,
    n_grasps: int,
    *,
    mu: float,
    seed: int | None = None,
    cone: str = "exact",
    cone_edges: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Candidate contact sets on the object's surface (see the module docstring for the rules).

    Args:
        obj: a :class:`~pingrasp.Scene`, a shipped object's name or a URDF/mesh path.
        n_contacts: contacts per grasp (2: antipodal pairs; 3 or more: force-closure sets).
        n_grasps: how many grasps to return at most.
        mu: Coulomb friction coefficient [-].
        seed: the random seed.
        cone: the cones of the closure test (three or more contacts): ``"exact"`` or
            ``"pyramid"`` (:func:`~pingrasp.score_grasps`).
        cone_edges: pyramid edges of that test, with ``cone="pyramid"``.

    Returns:
        ``(points, inward_normals)`` of shape (B, n_contacts, 3), B <= n_grasps (fewer when the
        object has fewer such grasps among the samples drawn), object frame.
    """
    n_contacts = check_int(n_contacts, "n_contacts", 2, 64)
    n_grasps = check_int(n_grasps, "n_grasps", 1, 1_000_000)
    mu = check_friction(mu, "mu")
    rng = np.random.default_rng(check_seed(seed))
    count = max(64, SAMPLES_PER_GRASP * n_grasps)
    shape, oMg = _shape_of(obj)
    local, outward = _samples_in_geometry_frame(shape, count, rng)
    points = local @ oMg.rotation.T + oMg.translation
    normals = -(outward @ oMg.rotation.T)
    if n_contacts == 2:
        i, j = np.triu_indices(min(count, 2000), k=1)
        pairs_p = np.stack([points[i], points[j]], axis=1)
        pairs_n = np.stack([normals[i], normals[j]], axis=1)
        good = np.flatnonzero(antipodal(pairs_p, pairs_n, mu))
        chosen = rng.permutation(good)[:n_grasps]
        return pairs_p[chosen], pairs_n[chosen]
    from ..analysis.batch import score_grasps

    found_p: list[np.ndarray] = []
    found_n: list[np.ndarray] = []
    tries = 0
    while sum(len(p) for p in found_p) < n_grasps and tries < 20:
        tries += 1
        sets = rng.integers(0, count, size=(4 * n_grasps, n_contacts))
        p, n = points[sets], normals[sets]
        scores = score_grasps(
            p, n, mu=mu, cone=cone, cone_edges=cone_edges, margin=False, epsilon=False
        )
        found_p.append(p[scores.is_force_closure])
        found_n.append(n[scores.is_force_closure])
    p, n = np.concatenate(found_p)[:n_grasps], np.concatenate(found_n)[:n_grasps]
    return p, n
