"""Coal shapes as triangles, and the mass properties of a body made of several shapes.

Coal computes a shape's volume, centre and moments (``computeVolume``,
``computeMomentofInertiaRelatedToCOM``: exact for primitives and closed meshes); what it does not
give is a primitive's triangles, which a body of several pieces (a convex decomposition) needs
to be one contact surface. A primitive is triangulated through the convex hull of points on it
(64 around, 32 up for round ones), so its triangles lie on or inside its surface.
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin

from ..errors import ModelError

__all__ = ["merged_mesh", "mesh_data", "shape_mesh", "unit_density_inertia", "with_mass"]


def mesh_data(shape: coal.CollisionGeometry) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) and triangles (m, 3) of a coal mesh or convex, in its frame [m]."""
    if isinstance(shape, coal.BVHModelBase):
        vertices = np.array(shape.vertices(), dtype=float).reshape(-1, 3)
        faces = np.array(
            [[t[0], t[1], t[2]] for t in (shape.tri_indices(i) for i in range(shape.num_tris))],
            dtype=np.int64,
        ).reshape(-1, 3)
        return vertices, faces
    vertices = np.array(shape.points(), dtype=float).reshape(-1, 3)
    triangles: list[list[int]] = []
    for i in range(shape.num_polygons):
        polygon = shape.polygons(i)
        ids = [polygon[k] for k in range(polygon.size())]
        triangles += [[ids[0], ids[k], ids[k + 1]] for k in range(1, len(ids) - 1)]
    return vertices, np.array(triangles, dtype=np.int64).reshape(-1, 3)


def _round_points(shape: coal.CollisionGeometry) -> np.ndarray:
    """Points on a sphere, cylinder, capsule or cone (64 around, 32 up), their hull the shape's."""
    around = np.linspace(0.0, 2 * np.pi, 64, endpoint=False)
    ring = np.stack([np.cos(around), np.sin(around), np.zeros_like(around)], axis=1)
    if isinstance(shape, coal.Sphere):
        rows = [ring * np.sin(t) + [0, 0, np.cos(t)] for t in np.linspace(0, np.pi, 33)[1:-1]]
        return shape.radius * np.vstack([*rows, [[0, 0, 1.0], [0, 0, -1.0]]])
    r, h = shape.radius, shape.halfLength
    if isinstance(shape, coal.Cylinder):
        return np.vstack([r * ring + [0, 0, -h], r * ring + [0, 0, h]])
    if isinstance(shape, coal.Cone):
        return np.vstack([r * ring + [0, 0, -h], [[0, 0, h]]])
    caps = [r * (ring * np.sin(t) + [0, 0, np.cos(t)]) for t in np.linspace(0, np.pi / 2, 9)]
    top = np.vstack(caps) + np.array([0.0, 0.0, h])
    return np.vstack([top, top * [1, 1, -1]])


def _hull(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The convex hull of points as (its vertices, outward triangles)."""
    from scipy.spatial import ConvexHull

    hull = ConvexHull(vertices)
    points = vertices[hull.vertices]
    index = {int(v): k for k, v in enumerate(hull.vertices)}
    faces = np.array([[index[int(v)] for v in s] for s in hull.simplices], dtype=np.int64)
    centre = points.mean(axis=0)
    a, b, c = points[faces[:, 0]], points[faces[:, 1]], points[faces[:, 2]]
    inward = np.einsum("ij,ij->i", np.cross(b - a, c - a), a - centre) < 0
    faces[inward] = faces[inward][:, [0, 2, 1]]
    return points, faces


def shape_mesh(shape: coal.CollisionGeometry, *, hull: bool = False) -> tuple[np.ndarray, ...]:
    """Vertices (n, 3) and outward triangles (m, 3) of a coal shape, in its frame [m].

    A mesh as it is (or its convex hull with ``hull=True``), a convex by its hull, a box by its 8
    corners, a sphere, cylinder, capsule or cone by the hull of points on it.

    Raises:
        ModelError: a shape coal cannot describe by triangles (a plane, a height field).
    """
    if isinstance(shape, coal.Box):
        corners = [[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
        return _hull(np.array(corners, dtype=float) * np.asarray(shape.halfSide))
    if isinstance(shape, coal.Sphere | coal.Cylinder | coal.Capsule | coal.Cone):
        return _hull(_round_points(shape))
    if isinstance(shape, coal.BVHModelBase | coal.ConvexBase):
        vertices, faces = mesh_data(shape)
        if hull or isinstance(shape, coal.ConvexBase):
            return _hull(vertices)
        return vertices, faces
    raise ModelError(f"a {type(shape).__name__} has no triangles to build a mesh from")


def merged_mesh(pieces: list[tuple[coal.CollisionGeometry, pin.SE3]]) -> coal.BVHModelOBBRSS:
    """One coal mesh of several shapes, each placed in a common frame (``(shape, fMs)``).

    Its triangles are the pieces' (so a point outside all of them finds its nearest point on the
    union's outer surface: a face between two touching pieces is inside the union, never nearer).
    """
    vertices, faces, base = [], [], 0
    for shape, fMs in pieces:
        v, t = shape_mesh(shape)
        vertices.append(v @ fMs.rotation.T + fMs.translation)
        faces.append(t + base)
        base += len(v)
    mesh = coal.BVHModelOBBRSS()
    mesh.beginModel(int(sum(len(t) for t in faces)), base)
    points = coal.StdVec_Vec3s()
    points.extend(list(np.vstack(vertices)))
    triangles = coal.StdVec_Triangle()
    triangles.extend(coal.Triangle(int(a), int(b), int(c)) for a, b, c in np.vstack(faces))
    mesh.addSubModel(points, triangles)
    mesh.endModel()
    return mesh


def unit_density_inertia(shape: coal.CollisionGeometry) -> pin.Inertia:
    """The shape's inertia at density 1 (mass = volume) in its frame, from coal's moments
    [m^3, m, m^5]. A mesh must be closed (its hull's moments are the caller's choice)."""
    volume = float(shape.computeVolume())
    com = np.array(shape.computeCOM())
    return pin.Inertia(volume, com, np.array(shape.computeMomentofInertiaRelatedToCOM()))


def with_mass(inertia: pin.Inertia, mass: float) -> pin.Inertia:
    """The same body at another mass [kg]: the centre of mass stays, the rotational inertia
    about it scales by ``mass / inertia.mass`` (the same shape, denser or lighter)."""
    return pin.Inertia(mass, inertia.lever, inertia.inertia * (mass / inertia.mass))
