"""Object files, hostile and impossible: each loads as the object it describes or is refused with a
ModelError that says what is wrong. The test decides validity from the physics, independently."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pingrasp as pg


def urdf(
    mass: str, inertia: tuple[float, float, float], geometry: str, inertial: bool = True
) -> str:
    ixx, iyy, izz = inertia
    block = (
        f'<inertial><mass value="{mass}"/><inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" '
        f'iyz="0" izz="{izz}"/></inertial>'
        if inertial
        else ""
    )
    return (
        f'<?xml version="1.0"?><robot name="thing"><link name="object">{block}'
        f"<collision><geometry>{geometry}</geometry></collision></link></robot>"
    )


def physical(
    mass: float, inertia: tuple[float, float, float], sizes: list[float], kind: str = "box"
) -> bool:
    """A rigid body: positive mass and sizes, principal moments > 0 obeying the triangle rule, and
    an inertia its geometry can hold: tr(I) <= 2 m h^2, h the half diagonal of its bounding box."""
    a, b, c = sorted(inertia)
    if not (mass > 0 and min(sizes) > 0 and a > 0 and a + b >= c):
        return False
    box = {
        "box": sizes,
        "sphere": [2 * sizes[0]] * 3,
        "cylinder": [2 * sizes[0], 2 * sizes[0], sizes[1] if len(sizes) > 1 else 0.0],
    }[kind]
    half_diagonal = 0.5 * float(np.linalg.norm(box))
    return a + b + c <= 2 * mass * half_diagonal**2


GEOMETRIES = {
    "box": (lambda s: f'<box size="{s[0]} {s[1]} {s[2]}"/>', 3),
    "sphere": (lambda s: f'<sphere radius="{s[0]}"/>', 1),
    "cylinder": (lambda s: f'<cylinder radius="{s[0]}" length="{s[1]}"/>', 2),
}
sizes = st.sampled_from([-0.03, 0.0, 0.02, 0.04, 0.05])
moments = st.sampled_from([-1e-4, 0.0, 1e-4, 2e-4, 5e-4])


@settings(max_examples=60)
@given(
    mass=st.sampled_from([-1.0, 0.0, 1e-3, 0.2, 3.0]),
    inertia=st.tuples(moments, moments, moments),
    kind=st.sampled_from(sorted(GEOMETRIES)),
    size=st.lists(sizes, min_size=3, max_size=3),
)
def test_urdf_objects_load_iff_physical(tmp_path_factory, mass, inertia, kind, size):
    make, count = GEOMETRIES[kind]
    path = tmp_path_factory.mktemp("urdf") / "thing.urdf"
    path.write_text(urdf(str(mass), inertia, make(size)))
    # Placed high above the palm: only the object itself is on trial here.
    pose = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.3]))
    if physical(mass, inertia, size[:count], kind):
        scene = pg.load_scene(path, object_pose=pose)
        assert scene.object_inertia.mass == pytest.approx(mass)
    else:
        with pytest.raises(pg.ModelError):
            pg.load_scene(path, object_pose=pose)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            urdf("0.2", (1e-4, 1e-4, 1e-4), '<box size="0.05 0.05 0.05"/>', inertial=False),
            "mass 0 kg",
        ),
        (
            urdf("nan", (1e-4, 1e-4, 1e-4), '<box size="0.05 0.05 0.05"/>'),
            "could not parse the URDF",
        ),
        (
            urdf("abc", (1e-4, 1e-4, 1e-4), '<box size="0.05 0.05 0.05"/>'),
            "could not parse the URDF",
        ),
        ("<robot><link", "could not"),
        ("not xml at all", "could not"),
    ],
)
def test_broken_urdfs_are_one_error(tmp_path, capfd, text, message):
    path = tmp_path / "thing.urdf"
    path.write_text(text)
    with pytest.raises(pg.ModelError, match=message):
        pg.load_scene(path)
    assert "Error" not in capfd.readouterr().err  # urdfdom's lines are in the error, not loose


def stl(triangles: np.ndarray) -> str:
    lines = ["solid test"]
    for a, b, c in triangles:
        n = np.cross(b - a, c - a)
        n = n / (np.linalg.norm(n) or 1.0)
        lines += [f"facet normal {n[0]} {n[1]} {n[2]}", "outer loop"]
        lines += [f"vertex {v[0]} {v[1]} {v[2]}" for v in (a, b, c)]
        lines += ["endloop", "endfacet"]
    return "\n".join([*lines, "endsolid test"]) + "\n"


def cube(half: float) -> np.ndarray:
    """A closed cube as 12 outward-wound triangles."""
    triangles = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            u, v = [np.eye(3)[(axis + k) % 3] for k in (1, 2)]
            centre = sign * half * np.eye(3)[axis]
            corners = [
                centre + half * (su * u + sv * v) for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1))
            ]
            quad = [corners[0], corners[1], corners[2], corners[3]]
            if sign < 0:
                quad = quad[::-1]
            triangles += [(quad[0], quad[1], quad[2]), (quad[0], quad[2], quad[3])]
    return np.array(triangles)


def fan_cone(segments: int) -> np.ndarray:
    """A closed cone whose apex and base centre each have ``segments`` neighbours."""
    angles = 2 * np.pi * np.arange(segments) / segments
    rim = np.column_stack([0.03 * np.cos(angles), 0.03 * np.sin(angles), np.zeros(segments)])
    apex, base = np.array([0.0, 0.0, 0.05]), np.zeros(3)
    triangles = []
    for i in range(segments):
        a, b = rim[i], rim[(i + 1) % segments]
        triangles += [(a, b, apex), (b, a, base)]
    return np.array(triangles)


def test_a_closed_mesh_loads_free_and_fixed_with_its_exact_mass(tmp_path):
    path = tmp_path / "cube.stl"
    path.write_text(stl(cube(0.025)))
    for free in (False, True):
        scene = pg.load_scene(path, free_object=free)
        # 1000 kg/m^3 times (5 cm)^3, and the cube's inertia m a^2 / 6 about each axis (to the
        # float32 precision in which the mesh loader keeps the vertices).
        assert scene.object_inertia.mass == pytest.approx(0.125, rel=1e-6)
        np.testing.assert_allclose(
            np.diag(scene.object_inertia.inertia), 0.125 * 0.05**2 / 6, rtol=1e-6
        )
        assert scene.model.nq == 8 + (7 if free else 0)


@pytest.mark.parametrize(
    ("triangles", "message"),
    [
        (cube(0.025)[:, ::-1], "encloses no volume"),  # inside out
        (cube(0.025) * np.array([1.0, 1.0, 0.0]), "encloses no volume"),  # flat
    ],
    ids=["inverted", "flat"],
)
def test_impossible_meshes_are_refused(tmp_path, triangles, message):
    path = tmp_path / "bad.stl"
    path.write_text(stl(triangles))
    with pytest.raises(pg.ModelError, match=message):
        pg.load_scene(path)


def test_a_vertex_with_300_neighbours_works_as_a_mesh_not_as_coal_hull(tmp_path):
    # coal's convex hulls allow at most 255 neighbours per vertex ("Too many neighbors"); the mesh
    # itself (a BVH) has no such limit.
    path = tmp_path / "fan.stl"
    path.write_text(stl(fan_cone(300)))
    assert pg.load_scene(path).object_geometry == "mesh"
    with pytest.raises(pg.ModelError, match="at most 255 neighbours"):
        pg.load_scene(path, convex=True)


def test_garbage_mesh_files_are_refused(tmp_path):
    path = tmp_path / "noise.stl"
    path.write_bytes(np.random.default_rng(0).bytes(300))
    with pytest.raises(pg.ModelError):
        pg.load_scene(path)
    with pytest.raises(pg.ModelError, match=r"expected a \.urdf file or a mesh"):
        pg.load_scene(__file__)


def test_an_object_through_the_palm_is_refused():
    with pytest.raises(pg.ModelError, match="penetrates the palm"):
        pg.load_scene("box", object_pose=pin.SE3(np.eye(3), np.zeros(3)))


def test_a_quaternion_that_is_not_unit_is_refused():
    scene = pg.load_scene("sphere", free_object=True)
    for quaternion in ([0, 0, 0, 2], [0, 0, 0, 0], [0.5, 0.5, 0.5, 0.4]):
        q = scene.neutral()
        q[-4:] = quaternion
        with pytest.raises(pg.InvalidInputError, match="quaternion"):
            scene.contacts(q)
