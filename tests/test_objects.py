"""Object sets as users download them: placeholder inertia, URDF mesh scales, convex decompositions
of several pieces, and a default placement that never starts in collision.

Second methods: closed forms (a box's and an L-shape's inertia by the parallel-axis theorem, written
here), MuJoCo's own inertia from its geoms, and coal distances measured at the returned placement.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pingrasp as pg
from pingrasp.scene.closing import PLACEMENT_CLEARANCE, clearing_offset
from pingrasp.scene.hands import SHIPPED_HANDS
from pingrasp.scene.scene import SHIPPED_OBJECTS

from .hostile.test_models import cube, stl

PLACEHOLDER = '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="0"/>'


def urdf(tmp_path, name: str, collisions: list[str], inertial: str = "", mass: float = 0.1) -> str:
    """A one-link object URDF; ``inertial`` defaults to random_urdfs' placeholder."""
    inertia = inertial or PLACEHOLDER
    body = "".join(f"<collision>{c}</collision>" for c in collisions)
    path = tmp_path / f"{name}.urdf"
    path.write_text(
        f'<robot name="{name}"><link name="{name}"><inertial><origin xyz="0 0 0"/>'
        f'<mass value="{mass}"/>{inertia}</inertial>{body}</link></robot>'
    )
    return str(path)


def box_inertia(mass: float, size: np.ndarray) -> np.ndarray:
    x, y, z = size
    return mass / 12.0 * np.diag([y * y + z * z, x * x + z * z, x * x + y * y])


def l_shape_inertia(density: float, a: np.ndarray, ca: np.ndarray, b: np.ndarray, cb: np.ndarray):
    """(mass, centre, inertia about it) of two boxes (sizes a, b at centres ca, cb), closed form."""
    ma, mb = density * np.prod(a), density * np.prod(b)
    com = (ma * ca + mb * cb) / (ma + mb)
    total = np.zeros((3, 3))
    for m, size, c in ((ma, a, ca), (mb, b, cb)):
        r = c - com
        total += box_inertia(m, size) + m * (r @ r * np.eye(3) - np.outer(r, r))
    return ma + mb, com, total


def test_a_placeholder_inertia_is_refused_by_default_and_recomputed_on_request(tmp_path):
    (tmp_path / "cube.stl").write_text(stl(cube(0.5)))  # a unit cube, scaled in the URDF
    mesh = '<geometry><mesh filename="cube.stl" scale="0.03 0.05 0.07"/></geometry>'
    path = urdf(tmp_path, "blob", [mesh])
    with pytest.raises(pg.ModelError, match=r'inertia="geometry".*--inertia geometry'):
        pg.load_scene(path)
    scene = pg.load_scene(path, inertia="geometry")
    size = np.array([0.03, 0.05, 0.07])  # the URDF's non-uniform scale is honoured
    assert scene.inertia_source == "geometry"
    assert scene.object_inertia.mass == pytest.approx(0.1)  # the file's mass
    np.testing.assert_allclose(scene.object_inertia.inertia, box_inertia(0.1, size), atol=1e-12)
    np.testing.assert_allclose(scene.object_inertia.lever, 0.0, atol=1e-12)
    heavy = pg.load_scene(path, inertia="geometry", mass=0.4)
    np.testing.assert_allclose(heavy.object_inertia.inertia, box_inertia(0.4, size), atol=1e-12)
    dense = pg.load_scene(path, inertia="geometry", density=500.0)
    assert dense.object_inertia.mass == pytest.approx(500.0 * np.prod(size))
    # scale= multiplies on top of the URDF's own scale
    doubled = pg.load_scene(path, inertia="geometry", scale=2.0)
    np.testing.assert_allclose(
        doubled.object_inertia.inertia, box_inertia(0.1, 2 * size), rtol=1e-9, atol=1e-15
    )


def test_mass_and_density_rules(tmp_path):
    good = '<inertia ixx="2e-5" ixy="0" ixz="0" iyy="2e-5" iyz="0" izz="2e-5"/>'
    path = urdf(tmp_path, "ball", ['<geometry><sphere radius="0.03"/></geometry>'], good)
    scaled = pg.load_scene(path, mass=0.2)  # the file's inertia, scaled to the new mass
    assert scaled.inertia_source == "file"
    np.testing.assert_allclose(scaled.object_inertia.inertia, 4e-5 * np.eye(3), rtol=1e-12)
    with pytest.raises(pg.InvalidInputError, match="not both"):
        pg.load_scene(path, mass=0.2, density=100.0)
    with pytest.raises(pg.InvalidInputError, match="inertia='geometry'"):
        pg.load_scene(path, density=100.0)
    with pytest.raises(pg.InvalidInputError, match="'file', 'geometry'"):
        pg.load_scene(path, inertia="mesh")
    for bad in (0.0, -1.0, float("nan"), "heavy"):
        with pytest.raises(pg.PingraspError, match="mass"):
            pg.load_scene(path, mass=bad)
    ball = pg.load_scene(path, inertia="geometry", density=1000.0)  # a primitive, coal's moments
    m = 1000.0 * 4.0 / 3.0 * np.pi * 0.03**3
    assert ball.object_inertia.mass == pytest.approx(m)
    np.testing.assert_allclose(ball.object_inertia.inertia, 0.4 * m * 0.03**2 * np.eye(3))


def two_pieces(tmp_path, as_meshes: bool) -> tuple[str, tuple]:
    """An L of two boxes (a convex decomposition), as primitives or as two mesh files."""
    a, ca = np.array([0.06, 0.02, 0.02]), np.array([0.0, 0.0, 0.0])
    b, cb = np.array([0.02, 0.02, 0.05]), np.array([0.02, 0.0, 0.035])
    pieces = []
    for k, (size, centre) in enumerate(((a, ca), (b, cb))):
        origin = f'<origin xyz="{centre[0]} {centre[1]} {centre[2]}"/>'
        if as_meshes:
            (tmp_path / f"piece_{k}.stl").write_text(stl(cube(0.5)))
            scale = " ".join(str(x) for x in size)
            pieces.append(f'{origin}<geometry><mesh filename="piece_{k}.stl" scale="{scale}"/>')
        else:
            pieces.append(f'{origin}<geometry><box size="{size[0]} {size[1]} {size[2]}"/>')
        pieces[-1] += "</geometry>"
    name = "l_mesh" if as_meshes else "l_box"
    return urdf(tmp_path, name, pieces), (a, ca, b, cb)


@pytest.mark.parametrize("as_meshes", [True, False])
def test_a_convex_decomposition_loads_as_one_object_of_several_pieces(tmp_path, as_meshes):
    path, (a, ca, b, cb) = two_pieces(tmp_path, as_meshes)
    scene = pg.load_scene(
        path,
        inertia="geometry",
        density=800.0,
        object_pose=pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.12])),
    )
    assert len(scene.object_pieces) == 2
    mass, com, inertia = l_shape_inertia(800.0, a, ca, b, cb)
    assert scene.object_inertia.mass == pytest.approx(mass)
    np.testing.assert_allclose(scene.object_inertia.lever, com, atol=1e-12)
    np.testing.assert_allclose(scene.object_inertia.inertia, inertia, atol=1e-12)
    # The joined mesh is one contact surface: a point outside finds the union's outer surface.
    import coal

    for probe, expected in (
        ([-0.02, 0.0, 0.03], 0.02),  # above the long bar, 3 cm from the upright: the bar's top
        ([0.02, 0.0, 0.08], 0.02),  # above the upright
        ([-0.05, 0.0, 0.0], 0.02),  # beyond the bar's end
    ):
        result = coal.DistanceResult()
        d = coal.distance(
            coal.Sphere(1e-6),
            coal.Transform3s(np.eye(3), np.asarray(probe)),
            scene.object_shape,
            coal.Transform3s(scene.oMg.rotation, scene.oMg.translation),
            coal.DistanceRequest(),
            result,
        )
        assert d + 1e-6 == pytest.approx(expected, abs=1e-9), probe


def test_mujoco_simulates_each_convex_piece_with_its_own_inertia(tmp_path):
    mujoco = pytest.importorskip("mujoco")
    from pingrasp.dynamics import HoldSettings, mujoco_spec

    path, (a, ca, b, cb) = two_pieces(tmp_path, as_meshes=True)
    scene = pg.load_scene(path, inertia="geometry", density=1000.0, free_object=True)
    spec = mujoco_spec(scene, HoldSettings(object_mass=None))
    model = spec.compile()
    body = model.body("object").id
    geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == body]
    assert len(geoms) == 2  # the two pieces, not their hull
    # MuJoCo's own inertia of the pieces (from its geoms, at density 1000) is ours, to the float32
    # in which MuJoCo stores mesh vertices.
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_TRUE
    own = spec.compile()
    assert own.body_mass[body] == pytest.approx(scene.object_inertia.mass, rel=1e-6)
    mass, com, inertia = l_shape_inertia(1000.0, a, ca, b, cb)
    assert own.body_mass[body] == pytest.approx(mass, rel=1e-6)
    np.testing.assert_allclose(own.body_ipos[body], com, atol=1e-8)
    moments = np.linalg.eigvalsh(scene.object_inertia.inertia)
    np.testing.assert_allclose(np.sort(own.body_inertia[body]), moments, rtol=1e-5)
    np.testing.assert_allclose(moments, np.linalg.eigvalsh(inertia), rtol=1e-12)


def test_the_default_placement_never_starts_in_collision(tmp_path):
    """For every shipped hand and object, and an object larger than any open hand: the open hand
    clears the object by the set margin at the default placement, measured at the scene built."""
    (tmp_path / "big.stl").write_text(stl(cube(0.07)))  # a 14 cm cube
    for hand in SHIPPED_HANDS:
        for obj in (*SHIPPED_OBJECTS, str(tmp_path / "big.stl")):
            scene = pg.load_scene(obj, hand=hand)
            state = scene.at(scene.neutral())
            results = state.geometry_data.distanceResults
            gap = min(
                [*state.link_distances.values()]
                + [results[i].min_distance for i in scene._palm_pairs]
            )
            assert gap >= PLACEMENT_CLEARANCE - 1e-9, (hand, obj, gap)
            scene.close_hand()  # no "already touches the object in q_open"
    # The Panda gripper's palm went 2.56 mm into the sphere at the hand's default pose.
    panda = pg.load_scene("sphere", hand="panda_gripper")
    default = pg.load_hand("panda_gripper").object_pose.translation
    moved = panda.object_placement(panda.neutral()).translation - default
    assert moved[2] > 2.56e-3 + PLACEMENT_CLEARANCE - 1e-4  # backed off along the approach axis
    # ... and not farther than needed: 0.2 mm nearer, the open hand is within the margin.
    nearer = pin.SE3(np.eye(3), default + moved - [0.0, 0.0, 2e-4])
    state = pg.load_scene("sphere", hand="panda_gripper", object_pose=nearer).at(panda.neutral())
    assert min(state.link_distances.values()) < PLACEMENT_CLEARANCE
    # An explicit pose is the user's: refused, not moved.
    with pytest.raises(pg.ModelError, match="penetrates the palm"):
        pg.load_scene("sphere", hand="panda_gripper", object_pose=pin.SE3(np.eye(3), default))


def test_the_clearing_offset_is_the_least_clear_offset():
    assert clearing_offset(lambda t: 1.0, 0.5, reach=1.0) == 0.0
    t = clearing_offset(lambda t: t - 0.0123, 0.002, reach=1.0, tol=1e-6)
    assert 0.0143 <= t <= 0.0143 + 1e-6
    with pytest.raises(pg.ModelError, match="still touches"):
        clearing_offset(lambda t: -1.0, 0.002, reach=0.1)


def test_a_coacd_urdf_of_fixed_links_without_masses_loads_as_one_object(tmp_path):
    """DexGraspBench's CoACD URDFs: one link per convex piece, joined by fixed joints, each with an
    ``<inertial>`` that gives no mass (urdfdom refuses those)."""
    a, ca = np.array([0.06, 0.02, 0.02]), np.array([0.0, 0.0, 0.0])
    b, cb = np.array([0.02, 0.02, 0.05]), np.array([0.02, 0.0, 0.035])
    (tmp_path / "meshes").mkdir()
    links, joints = [], []
    for k, (size, centre) in enumerate(((a, ca), (b, cb))):
        (tmp_path / "meshes" / f"piece_{k}.stl").write_text(stl(cube(0.5) * size + centre))
        links.append(
            f'<link name="piece_{k}.obj"><inertial><origin xyz="0 0 0"/></inertial><collision>'
            f'<geometry><mesh filename="meshes/piece_{k}.stl"/></geometry></collision></link>'
        )
        if k:
            joints.append(
                f'<joint name="j{k}" type="fixed"><parent link="piece_0.obj"/>'
                f'<child link="piece_{k}.obj"/></joint>'
            )
    path = tmp_path / "coacd.urdf"
    path.write_text(f'<robot name="root">{"".join(links)}{"".join(joints)}</robot>')
    with pytest.raises(pg.ModelError, match=r'mass element.*inertia="geometry"'):
        pg.load_scene(path)
    scene = pg.load_scene(path, inertia="geometry", density=1000.0, free_object=True)
    assert len(scene.object_pieces) == 2 and scene.object_frame == "piece_0.obj"
    mass, com, inertia = l_shape_inertia(1000.0, a, ca, b, cb)
    assert scene.object_inertia.mass == pytest.approx(mass)
    np.testing.assert_allclose(scene.object_inertia.lever, com, atol=1e-12)
    np.testing.assert_allclose(scene.object_inertia.inertia, inertia, atol=1e-12)
    moving = tmp_path / "moving.urdf"
    limit = '<axis xyz="0 0 1"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>'
    text = path.read_text().replace('type="fixed"', 'type="revolute"')
    moving.write_text(text.replace("</joint>", limit))
    with pytest.raises(pg.ModelError, match="one rigid body"):
        pg.load_scene(moving, inertia="geometry")


def test_a_urdf_is_parsed_again_only_when_it_or_a_mesh_changed(tmp_path):
    # Loading the same hand or object again reuses the parsed models (the Panda's visual meshes
    # take a second), as copies; editing the URDF or any mesh it names is seen at once.
    import os

    from pingrasp.scene import _urdf

    mesh = tmp_path / "part.stl"
    mesh.write_text(stl(cube(0.02)))
    path = urdf(tmp_path, "part", ['<geometry><mesh filename="part.stl"/></geometry>'])
    calls = []
    original = _urdf._parse_urdf

    def counted(*args):
        if str(args[0]) == path:  # the object's URDF (not the hand's)
            calls.append(args[0])
        return original(*args)

    def extent(scene):  # the cube's edge, from its bounding box
        corners = scene._object_corners()
        return float(np.ptp(corners, axis=0).max())

    try:
        _urdf._parse_urdf = counted
        first = pg.load_scene(path, inertia="geometry")
        second = pg.load_scene(path, inertia="geometry")
        assert len(calls) == 1 and extent(first) == pytest.approx(extent(second))
        # Independent copies: changing one scene's model leaves the other's alone.
        first.model.lowerPositionLimit[:] = -123.0
        assert not np.any(second.model.lowerPositionLimit == -123.0)
        # A mesh edited in place (bigger cube, new time stamp) is read again.
        mesh.write_text(stl(cube(0.03)))
        os.utime(mesh, ns=(0, os.stat(mesh).st_mtime_ns + 10**9))
        third = pg.load_scene(path, inertia="geometry")
        assert len(calls) == 2 and extent(third) == pytest.approx(0.06, rel=1e-6)
        # So is the URDF itself (here, the same mesh scaled).
        text = open(path).read().replace('filename="part.stl"', 'filename="part.stl" scale="2 2 2"')
        with open(path, "w") as f:
            f.write(text)
        fourth = pg.load_scene(path, inertia="geometry")
        assert len(calls) == 3 and extent(fourth) == pytest.approx(0.12, rel=1e-6)
    finally:
        _urdf._parse_urdf = original
