"""Hands and real objects: shipped and discovered hands, whole-hand closing, meshes as they are.

Second methods: a brute-force point-triangle distance written here (contacts lie on the real mesh),
HiGHS on the primal closure LP (force closure of the Allegro's grasps), closed-form masses.
"""

from __future__ import annotations

import warnings

import coal
import numpy as np
import pinocchio as pin
import pytest

import pingrasp as pg
from pingrasp.cli import main
from pingrasp.scene.hands import SHIPPED_HANDS, load_hand, models_dir

from .hostile.test_models import cube, stl
from .test_closure import linprog_closure


def test_shipped_hands():
    allegro = load_hand("allegro")
    assert allegro.model.nq == 16 and len(allegro.fingers) == 4
    assert all(len(f.joints) == 4 for f in allegro.fingers)
    assert str(allegro.source).endswith("allegro_right_hand.urdf")  # from example-robot-data
    three = load_hand("three_finger")
    assert three.finger_names == ["f1", "f2", "thumb"] and three.model.nq == 8
    jaw = load_hand("parallel_jaw")
    assert [f.joints for f in jaw.fingers] == [("left_jaw_joint",), ("right_jaw_joint",)]
    assert set(SHIPPED_HANDS) == {"three_finger", "allegro", "panda_gripper", "parallel_jaw"}


def test_the_franka_hand_is_carved_out_of_the_panda_arm():
    hand = load_hand("panda_gripper")
    assert hand.model.nq == 2 and hand.finger_names == ["left", "right"]
    names = [g.name for g in hand.collision_model.geometryObjects]
    assert "panda_hand_0" in names and not any(
        n.startswith(("panda_link", "panda_link0")) for n in names
    )
    # The finger joints keep their placement relative to the hand: compare with the arm's model.
    import importlib.metadata

    arm_urdf = next(
        f
        for f in importlib.metadata.distribution("example-robot-data").files
        if str(f).endswith("panda_description/urdf/panda.urdf")
    )
    arm = pin.buildModelFromUrdf(str(arm_urdf.locate()))
    data, hand_data = arm.createData(), hand.model.createData()
    q_arm = pin.neutral(arm)
    q_arm[-2:] = 0.03
    pin.framesForwardKinematics(arm, data, q_arm)
    pin.framesForwardKinematics(hand.model, hand_data, np.array([0.03, 0.03]))
    wMh = data.oMf[arm.getFrameId("panda_hand")]
    for frame in ("panda_leftfinger", "panda_rightfinger", "panda_hand_tcp"):
        expected = wMh.actInv(data.oMf[arm.getFrameId(frame)])
        assert hand_data.oMf[hand.model.getFrameId(frame)].isApprox(expected, 1e-12), frame
    for obj in ("box", "cylinder"):
        grasp = pg.load_scene(obj, hand="panda_gripper").close_hand()
        assert pg.force_closure(grasp.contacts).is_force_closure


def test_fingers_are_discovered_from_the_tree():
    hand = load_hand(models_dir() / "parallel_jaw_gripper.urdf")  # as a user's URDF, no description
    assert [f.joints for f in hand.fingers] == [("left_jaw_joint",), ("right_jaw_joint",)]
    assert all((f.synergy == 1.0).all() for f in hand.fingers)
    three = load_hand(models_dir() / "three_finger_hand.urdf")
    assert sorted(f.joints[-1] for f in three.fingers) == sorted(
        f"{f}_distal_joint" for f in ("f1", "f2", "thumb")
    )


@pytest.mark.parametrize(
    ("spec", "description", "message"),
    [
        ("teapot_hand", None, "unknown hand"),
        ("allegro", {"fingerz": {}}, "unknown keys"),
        (
            "allegro",
            {"fingers": {"index": {"joints": ["nope"], "tip": "link_3.0_tip"}}},
            "no joint 'nope'",
        ),
        ("allegro", {"fingers": {"index": {"joints": ["joint_0.0"], "tip": "x"}}}, "no frame 'x'"),
        (
            "allegro",
            {
                "fingers": {
                    "index": {"joints": ["joint_0.0"], "tip": "link_3.0_tip", "synergy": [0]}
                }
            },
            "synergy is zero",
        ),
    ],
)
def test_bad_hands_are_refused(spec, description, message):
    with pytest.raises(pg.ModelError, match=message):
        load_hand(spec, description)


@pytest.mark.parametrize("obj", ["cylinder", "sphere"])
def test_the_allegro_holds_the_cylinder_and_the_sphere(obj):
    scene = pg.load_scene(obj, hand="allegro")
    grasp = scene.close_hand()
    assert set(grasp.finger_status.values()) == {"touched"}
    closure = pg.force_closure(grasp.contacts)
    assert closure.is_force_closure
    assert linprog_closure(pg.primitive_wrenches(grasp.contacts))
    # Nothing penetrates, and every touching link is within the tolerance.
    state = scene.at(grasp.q)
    assert min(state.link_distances.values()) >= 0.0


def test_a_power_grasp_touches_with_a_phalanx_and_the_fingertip():
    scene = pg.load_scene("cylinder", hand="allegro")
    grasp = scene.close_hand()
    links = {}
    for finger, link in zip(grasp.scene_contacts.fingers, grasp.scene_contacts.links, strict=True):
        links.setdefault(finger, set()).add(link)
    power = [
        f for f, ls in links.items() if len(ls) >= 2 and any(link.endswith("_tip") for link in ls)
    ]
    assert power, links  # a proximal phalanx and the fingertip of one finger both hold


def closest_on_triangles(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Distance from p to each triangle (T, 3, 3), by Ericson's closest-point regions."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = (ab * ap).sum(1), (ac * ap).sum(1)
    bp = p - b
    d3, d4 = (ab * bp).sum(1), (ac * bp).sum(1)
    cp = p - c
    d5, d6 = (ab * cp).sum(1), (ac * cp).sum(1)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = 1.0 / (va + vb + vc)
        v, w = vb * denom, vc * denom
        out = a + ab * v[:, None] + ac * w[:, None]  # inside the face
        t_ab, t_ac = d1 / (d1 - d3), d2 / (d2 - d6)
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
    regions = [
        ((d1 <= 0) & (d2 <= 0), a),
        ((d3 >= 0) & (d4 <= d3), b),
        ((d6 >= 0) & (d5 <= d6), c),
        ((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + ab * t_ab[:, None]),
        ((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + ac * t_ac[:, None]),
        ((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0), b + (c - b) * t_bc[:, None]),
    ]
    chosen = np.zeros(len(tri), dtype=bool)
    for mask, point in regions:
        take = mask & ~chosen
        out[take] = point[take]
        chosen |= take
    return np.linalg.norm(out - p, axis=1)


def slotted_block() -> np.ndarray:
    """A 6 x 6 x 5 cm block with a 2 cm wide, 3 cm deep slot along y through its top (non-convex)."""
    boxes = [
        ((-0.03, -0.03, -0.025), (-0.01, 0.03, 0.025)),
        ((0.01, -0.03, -0.025), (0.03, 0.03, 0.025)),
        ((-0.01, -0.03, -0.025), (0.01, 0.03, -0.005)),
    ]
    triangles = []
    for low, high in boxes:
        centre, half = (np.add(low, high)) / 2, (np.subtract(high, low)) / 2
        unit = cube(1.0)
        triangles.append(centre + unit * half)
    return np.concatenate(triangles)  # three closed boxes that touch: a closed, non-convex solid


def test_contacts_lie_on_the_real_surface_of_a_non_convex_mesh(tmp_path):
    path = tmp_path / "slotted.stl"
    triangles = slotted_block()
    path.write_text(stl(triangles))
    for hand in ("three_finger", "allegro", "parallel_jaw"):
        scene = pg.load_scene(path, hand=hand)
        assert scene.object_geometry == "mesh"
        grasp = scene.close_hand()
        assert grasp.contacts, hand
        for contact in grasp.contacts:
            assert closest_on_triangles(contact.point, triangles).min() < 1e-4, (hand, contact)
    # Through the hull, a point over the slot is on the hull's top face, 3 cm above the slot floor.
    probe = np.array([0.0, 0.0, 0.035])
    hull = pg.load_scene(path, convex=True)
    assert hull.object_geometry == "convex hull"
    distances = []
    for scene in (pg.load_scene(path), hull):
        request, result = coal.DistanceRequest(), coal.DistanceResult()
        sphere = coal.Sphere(0.001)
        distances.append(
            coal.distance(
                sphere,
                coal.Transform3s(np.eye(3), probe),
                scene.object_shape,
                coal.Transform3s(),
                request,
                result,
            )
        )
    brute = closest_on_triangles(probe, triangles).min() - 0.001
    assert distances[0] == pytest.approx(brute, abs=1e-6)  # the mesh, as it is: down to the slot
    assert distances[1] == pytest.approx(0.035 - 0.025 - 0.001, abs=1e-6)  # the hull's lid


def test_mesh_units_and_open_meshes(tmp_path):
    millimetres = tmp_path / "cube_mm.stl"
    millimetres.write_text(stl(cube(25.0)))  # a 5 cm cube written in millimetres
    with pytest.warns(UserWarning, match="50 m across.*scale="):
        pg.load_scene(millimetres)
    scene = pg.load_scene(millimetres, scale=0.001)
    assert scene.object_inertia.mass == pytest.approx(0.125, rel=1e-6)
    opened = tmp_path / "open.stl"
    opened.write_text(stl(cube(0.025)[2:]))  # two triangles missing: a hole
    with pytest.warns(UserWarning, match="open"):
        scene = pg.load_scene(opened)
    assert scene.object_inertia.mass == pytest.approx(0.125, rel=1e-6)  # the hull's


def test_scene_states_are_frozen_and_queries_do_not_change_the_scene():
    scene = pg.load_scene("box", free_object=True)
    q0 = scene.neutral()
    first = scene.at(q0)
    grasp = scene.close_hand()
    moved = q0.copy()
    moved[-7:-4] += [0.01, 0.0, 0.0]
    scene.contacts(moved, on_penetration="report")
    again = scene.at(q0)
    assert first.wMo == again.wMo and first.link_distances == again.link_distances
    with pytest.raises(ValueError):
        first.q[0] = 1.0  # read-only
    # The state answers the queries; the scene's are shorthands for scene.at(q).query().
    np.testing.assert_allclose(first.gravity_wrench(), scene.gravity_wrench(q0))
    J = scene.at(grasp.q).hand_jacobian(grasp)
    np.testing.assert_array_equal(J, scene.hand_jacobian(grasp.q, grasp))
    assert first.wMo.isApprox(scene.object_placement(q0))
    assert first.open_gap() == scene.open_gap(q0)
    found = scene.at(grasp.q).contacts(mu=0.5)
    assert [c.point.tolist() for c in found.contacts] == [
        c.point.tolist() for c in scene.contacts(grasp.q, mu=0.5).contacts
    ]
    with pytest.raises(pg.InvalidTypeError, match="answers its own queries"):
        scene.contacts(first)  # a state is not a configuration


def test_palm_pose_places_the_hand_relative_to_the_object():
    wMo = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, 0.3), np.array([0.0, 0.0, 0.11]))
    a = pg.load_scene("cylinder", object_pose=wMo)
    b = pg.load_scene("cylinder", palm_pose=wMo.inverse())
    assert a.at(a.neutral()).wMo.isApprox(b.at(b.neutral()).wMo)
    with pytest.raises(pg.InvalidInputError, match="not both"):
        pg.load_scene("cylinder", object_pose=wMo, palm_pose=wMo.inverse())


def test_meshes_from_the_command_line_free_and_fixed(tmp_path, capsys):
    path = tmp_path / "cube.stl"
    path.write_text(stl(cube(0.025)))
    for hand in ("three_finger", "parallel_jaw"):
        assert main(["analyze", "--object", str(path), "--hand", hand, "--json"]) == 0
        report = __import__("json").loads(capsys.readouterr().out)
        assert report["object_geometry"] == "mesh" and report["hand"] == hand
        assert report["force_closure"] is True
    fixed = pg.load_scene(path)
    assert fixed.model.nq == 8 and not fixed.free_object
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert main(["analyze", "--object", str(path), "--convex", "--json"]) == 0
    assert __import__("json").loads(capsys.readouterr().out)["object_geometry"] == "convex hull"


@pytest.mark.parametrize("name", ["allegro", "panda_gripper"])
def test_a_hand_from_example_robot_data_names_the_extra_when_it_is_missing(name, monkeypatch):
    import importlib.metadata

    real = importlib.metadata.distribution

    def missing(package):
        if package == "example-robot-data":
            raise importlib.metadata.PackageNotFoundError(package)
        return real(package)

    monkeypatch.setattr(importlib.metadata, "distribution", missing)
    with pytest.raises(pg.ModelError, match=rf"the {name} hand .*pingrasp\[hands\]"):
        pg.load_hand(name)
    assert pg.load_hand("three_finger").name == "three_finger"  # shipped in the package itself
