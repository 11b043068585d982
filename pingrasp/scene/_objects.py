"""The object of a scene: shipped objects, meshes as they are, their inertia, and the checks that
refuse impossible ones.

A mesh is used as a mesh (a coal BVH), or through its convex hull (``convex=True``); its inertia
comes from the file's ``<inertial>`` or from the collision geometry (:func:`_geometry_inertia`);
:func:`check_object` refuses what no body can be (an inertia that needs mass farther out than the
geometry reaches, a mesh in the wrong units, one too fine to load).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from ..errors import (
    InvalidTypeError,
    ModelError,
)
from ..tolerances import INERTIA_SLACK, MASS_SLACK
from ._shapes import unit_density_inertia, with_mass
from ._urdf import _convex_hull, captured_stderr
from .hands import models_dir

__all__ = [
    "INERTIA_SOURCES",
    "MAX_TRIANGLES",
    "MESH_COLOUR",
    "MESH_DENSITY",
    "MESH_EXTENT_LIMITS",
    "MESH_EXTENT_WARNING",
    "SHIPPED_OBJECTS",
    "check_object",
]

#: Objects shipped in ``urdf/objects`` (the bottle is a mesh, ``urdf/meshes/bottle.stl``).
SHIPPED_OBJECTS = ("box", "cylinder", "sphere", "bottle")

#: Where an object's inertia comes from: its file's ``<inertial>``, or its collision geometry.
INERTIA_SOURCES = ("file", "geometry")

#: Density used for the inertia of a bare mesh object [kg/m^3].
MESH_DENSITY = 1000.0

#: The colour of a bare mesh object: the shipped objects' blue (RGBA, 0-1).
MESH_COLOUR = (0.2, 0.5, 0.8, 1.0)

#: Extents [m] outside which a mesh probably is in the wrong unit (a warning names ``scale``).
MESH_EXTENT_WARNING = (0.005, 2.0)

#: Extents [m] outside which a mesh is refused: no hand grasps a 1 um or a 10 km object, and at
#: 1e300 coal's moments overflowed ("inertia should be symmetric").
MESH_EXTENT_LIMITS = (1e-6, 1e4)

#: The most triangles of an object mesh: a 2-million-triangle mesh took over two minutes to load
#: in silence. Simplify a finer one first (e.g. fast-simplification's quadric decimation).
MAX_TRIANGLES = 500_000


def _shape_sizes(shape: coal.CollisionGeometry) -> dict[str, np.ndarray]:
    """The size parameters of a coal primitive [m] (empty for meshes and convex hulls)."""
    if isinstance(shape, coal.Box):
        return {"box half sides": np.asarray(shape.halfSide)}
    if isinstance(shape, coal.Sphere):
        return {"sphere radius": np.array([shape.radius])}
    if isinstance(shape, coal.Ellipsoid):
        return {"ellipsoid radii": np.asarray(shape.radii)}
    if isinstance(shape, coal.Cylinder | coal.Cone):
        return {"radius": np.array([shape.radius]), "half length": np.array([shape.halfLength])}
    if isinstance(shape, coal.Capsule):
        return {"radius": np.array([shape.radius]), "half length": np.array([shape.halfLength]) + 1}
    return {}


_RECOMPUTE = (
    '; or recompute it from the collision geometry: load_scene(..., inertia="geometry") '
    "(--inertia geometry on the command line), at the file's mass or mass=/density="
)


def check_object(name: str, inertia: pin.Inertia, shape: coal.CollisionGeometry) -> None:
    """Refuse a physically impossible object: non-positive mass, size or volume, or an inertia that
    is not that of a rigid body (positive definite, principal moments obeying the triangle
    inequality :math:`I_1 + I_2 \\ge I_3`).

    Raises:
        ModelError: what is wrong, with the value and how to fix it.
    """
    mass = float(inertia.mass)
    if not np.isfinite(mass) or mass <= 0.0:
        missing = " (a URDF link without <inertial> has mass 0)" if mass == 0.0 else ""
        raise ModelError(
            f"the object {name!r} has mass {mass:g} kg{missing}; give it a positive mass and "
            f"inertia{_RECOMPUTE}"
        )
    for what, sizes in _shape_sizes(shape).items():
        if not np.all(np.isfinite(sizes)) or np.any(sizes <= 0.0):
            raise ModelError(
                f"the object {name!r} has a {what} of {np.round(sizes, 6).tolist()} m; sizes must be > 0"
            )
    volume = float(shape.computeVolume()) if hasattr(shape, "computeVolume") else np.nan
    if np.isfinite(volume) and volume <= 0.0:
        raise ModelError(
            f"the object {name!r} encloses no volume ({volume:.3g} m^3): is the mesh closed, with "
            "outward-facing triangles?"
        )
    moments = np.linalg.eigvalsh(0.5 * (inertia.inertia + inertia.inertia.T))
    largest = float(moments.max())
    triangle = moments[0] + moments[1] >= moments[2] - INERTIA_SLACK * largest
    if not np.all(np.isfinite(moments)) or moments.min() <= 0.0 or not triangle:
        raise ModelError(
            f"the object {name!r} has principal moments of inertia {moments.tolist()} kg m^2; a rigid "
            f"body's are > 0 and each at most the sum of the other two{_RECOMPUTE}"
        )
    shape.computeLocalAABB()
    box = np.asarray(shape.aabb_local.max_) - np.asarray(shape.aabb_local.min_)
    extent = float(box.max())
    low, high = MESH_EXTENT_LIMITS
    if not low <= extent <= high:
        raise ModelError(
            f"the object {name!r} is {extent:.3g} m across, outside {low:g} to {high:g} m: give "
            "its size in metres (scale= for a mesh)"
        )
    # Mass inside the box lies within half its diagonal h of the box centre, so about the centre
    # of mass tr(I) = 2 sum m |r - c|^2 <= 2 m h^2: an inertia above that needs mass outside.
    reach = 0.5 * float(np.linalg.norm(box))
    if moments.sum() > 2.0 * mass * reach**2 * (1.0 + MASS_SLACK):
        raise ModelError(
            f"the object {name!r}'s inertia (principal moments {np.round(moments, 9).tolist()} kg "
            f"m^2) needs mass farther out than its geometry reaches ({reach:.3g} m from the centre "
            f"of its {mass:g} kg): the <inertial> is a placeholder or in other units; give the "
            f"real one{_RECOMPUTE}"
        )


def _triangles(mesh: coal.BVHModelBase) -> np.ndarray:
    """The vertex indices of a coal mesh's triangles (num_tris, 3)."""
    triples = (mesh.tri_indices(i) for i in range(mesh.num_tris))
    return np.array([[t[0], t[1], t[2]] for t in triples], dtype=np.int64).reshape(-1, 3)


def _open_edges(mesh: coal.BVHModelBase) -> int:
    """Edges used by one triangle only (0 for a closed, watertight mesh)."""
    triangles = _triangles(mesh)
    if triangles.size == 0:
        return 0
    edges = np.sort(
        np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1
    )
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return int((counts == 1).sum())


def _load_mesh(path: Path, scale: float | np.ndarray) -> coal.BVHModelBase:
    scale = np.broadcast_to(np.asarray(scale, dtype=float), (3,)).copy()
    try:
        with captured_stderr():
            mesh = coal.MeshLoader().load(str(path), scale)
    except Exception as exc:  # coal raises plain RuntimeError/ValueError subclasses
        raise ModelError(f"could not load the mesh {path}: {exc}") from exc
    if mesh.num_tris == 0:
        raise ModelError(f"the mesh {path} has no triangles")
    if mesh.num_tris > MAX_TRIANGLES:
        raise ModelError(
            f"the mesh {path} has {mesh.num_tris:,} triangles, more than {MAX_TRIANGLES:,}: "
            "simplify it first (for example fast_simplification.simplify(points, faces, 0.9), "
            "quadric decimation), a grasp needs far fewer"
        )
    vertices = np.asarray(mesh.vertices())
    if not np.isfinite(vertices).all():
        bad = int((~np.isfinite(vertices).all(axis=1)).sum())
        raise ModelError(f"the mesh {path} has {bad} vertices with NaN or infinite coordinates")
    extent = float((vertices.max(axis=0) - vertices.min(axis=0)).max())
    low, high = MESH_EXTENT_LIMITS
    if not low <= extent <= high:
        raise ModelError(
            f"the mesh {path} is {extent:.3g} m across (scale {_scale_text(scale)}), outside "
            f"{low:g} to {high:g} m: give scale= in the file's unit (0.001 for millimetres)"
        )
    faces = np.sort(_triangles(mesh), axis=1)
    unique = len(np.unique(faces, axis=0))
    if unique < len(faces):
        raise ModelError(
            f"the mesh {path} repeats {len(faces) - unique} of its {len(faces)} triangles (its "
            "volume and mass would count them twice): remove the duplicate faces"
        )
    return mesh


def _scale_text(scale: np.ndarray) -> str:
    return f"{scale[0]:g}" if np.all(scale == scale[0]) else " ".join(f"{x:g}" for x in scale)


def _geometry_inertia(
    pieces: Sequence[tuple[coal.CollisionGeometry, pin.SE3]],
    name: str,
    *,
    mass: float | None,
    density: float | None,
    file_mass: float = 0.0,
) -> pin.Inertia:
    """The inertia of a body made of ``pieces`` (shape, fMs) in the frame f, from coal's exact
    moments of each (a closed mesh as it is, an open one by its convex hull), at ``mass``, else
    ``density`` times the volume, else the file's mass, else :data:`MESH_DENSITY` [kg, m, kg m^2].

    .. math:: I = \\frac{m}{V} \\sum_k {}^fX_k^* I_k^{(\\rho=1)}, \\quad V = \\sum_k V_k

    The pieces of a convex decomposition meet along faces, so their volumes add up.

    Raises:
        ModelError: a closed mesh that encloses no volume (inward-facing triangles).
    """
    total = pin.Inertia.Zero()
    for shape, fMs in pieces:
        solid: coal.CollisionGeometry = shape
        if isinstance(shape, coal.BVHModelBase):
            if _open_edges(shape):  # an open mesh encloses no defined volume: its hull's
                solid = _convex_hull(shape, name)
            elif shape.computeVolume() <= 0.0:
                raise ModelError(
                    f"the mesh of {name!r} encloses no volume ({shape.computeVolume():.3g} m^3): "
                    "is it closed, with outward-facing triangles?"
                )
        total += fMs.act(unit_density_inertia(solid))
    volume = float(total.mass)
    if mass is None:
        mass = density * volume if density is not None else file_mass
    if mass is None or mass <= 0.0:
        mass = MESH_DENSITY * volume
    return with_mass(total, mass)


def _check_not_overlapping(mesh: coal.BVHModelBase, path: Path) -> None:
    """A closed surface that does not cross itself encloses a region inside its convex hull, so its
    volume (the divergence theorem's, which coal computes) is at most the hull's. More means parts
    that overlap or cross (two shells through each other, a self-intersecting surface): their
    common volume, and mass, would count twice."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = float(ConvexHull(np.asarray(mesh.vertices())).volume)
    except QhullError:  # pragma: no cover - a closed mesh with volume spans 3-D
        return
    volume = float(mesh.computeVolume())
    if volume > hull * (1.0 + MASS_SLACK):
        raise ModelError(
            f"the mesh {path} encloses {volume:.4g} m^3, more than its convex hull's {hull:.4g} "
            "m^3: parts of it overlap or its surface crosses itself, so their common volume would "
            "count twice; merge the parts into one closed surface (a mesh boolean union)"
        )


def _mesh_object(
    path: Path, free: bool, scale: float, mass: float | None, density: float | None
) -> tuple[pin.Model, pin.GeometryModel, pin.GeometryModel]:
    """A one-body model for a bare mesh file, inertia from its geometry (:func:`_geometry_inertia`:
    ``mass``, else ``density``, else :data:`MESH_DENSITY`)."""
    mesh = _load_mesh(path, scale)
    if not _open_edges(mesh) and mesh.computeVolume() > 0.0:
        _check_not_overlapping(mesh, path)
    inertia = _geometry_inertia([(mesh, pin.SE3.Identity())], path.stem, mass=mass, density=density)
    model = pin.Model()
    model.name = path.stem
    joint = 0
    if free:
        joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
    model.appendBodyToJoint(joint, inertia, pin.SE3.Identity())
    parent = model.addJointFrame(joint, 0) if free else 0
    frame = model.addBodyFrame("object", joint, pin.SE3.Identity(), parent)
    geometries = []
    for _ in ("collision", "visual"):
        gmodel = pin.GeometryModel()
        gobj = pin.GeometryObject("object_0", joint, frame, pin.SE3.Identity(), mesh, str(path))
        gobj.meshScale = np.full(3, scale)
        gobj.meshColor = np.array(MESH_COLOUR)
        gmodel.addGeometryObject(gobj)
        geometries.append(gmodel)
    return model, geometries[0], geometries[1]


def _object_files(obj: str | os.PathLike) -> tuple[Path, str]:
    if not isinstance(obj, str | os.PathLike):
        raise InvalidTypeError(
            "obj", f"a shipped object's name ({', '.join(SHIPPED_OBJECTS)}) or a path", obj
        )
    if isinstance(obj, str) and obj in SHIPPED_OBJECTS:
        return models_dir() / "objects" / f"{obj}.urdf", obj
    path = Path(obj)
    if not path.is_file():
        raise ModelError(
            f"unknown object {str(obj)!r}: not a shipped object ({', '.join(SHIPPED_OBJECTS)}) "
            "and no such file"
        )
    if path.suffix.lower() not in (".urdf", ".stl", ".obj", ".dae", ".ply"):
        raise ModelError(f"{path}: expected a .urdf file or a mesh (.stl, .obj, .dae, .ply)")
    return path, path.stem
