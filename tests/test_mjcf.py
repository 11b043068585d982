"""MJCF hands: what Pinocchio's MJCF parser misses or leaves to us, checked against MuJoCo."""

from __future__ import annotations

import warnings

import coal
import mujoco
import numpy as np
import pinocchio as pin
import pytest

import pingrasp as pg
from pingrasp.scene import hands as hands_module
from pingrasp.scene._objects import _triangles
from pingrasp.scene.hands import models_dir

HAND = """<mujoco model="{model}">
  <compiler angle="radian" meshdir="meshes"/>
  <default>
    <default class="hand">
      <mesh scale="{scale}"/>
      <joint axis="0 1 0" range="0 1.5"/>
    </default>
  </default>
  <asset>
    <mesh class="hand" file="bottle.obj"/>
    {visual_asset}
  </asset>
  <worldbody>
    <body name="palm" childclass="hand">
      <geom type="box" size="0.03 0.03 0.005"/>
      {visual_geom}
      <body name="finger" pos="0.02 0 0.01">
        <joint name="finger_joint"/>
        <geom type="mesh" mesh="bottle" pos="0 0 0.03"/>
        <body name="finger_tip" pos="0 0 0.06"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def _write(tmp_path, model="tiny_hand", scale="0.25 0.25 0.25", missing_visual=False):
    """A one-finger MJCF hand whose finger is the shipped bottle (a non-convex mesh), as OBJ."""
    (tmp_path / "meshes").mkdir(exist_ok=True)
    bottle = coal.MeshLoader().load(str(models_dir() / "meshes" / "bottle.stl"), np.ones(3))
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in np.asarray(bottle.vertices())]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in _triangles(bottle)]
    (tmp_path / "meshes" / "bottle.obj").write_text("\n".join(lines) + "\n")
    visual_asset = visual_geom = ""
    if missing_visual:
        visual_asset = '<mesh name="skin" file="not_here.stl"/>'
        visual_geom = '<geom type="mesh" mesh="skin" contype="0" conaffinity="0"/>'
    path = tmp_path / "hand.xml"
    path.write_text(
        HAND.format(model=model, scale=scale, visual_asset=visual_asset, visual_geom=visual_geom)
    )
    return path


def _finger_mesh(hand):
    (geometry,) = [
        g
        for g in hand.collision_model.geometryObjects
        if "finger" in hand.model.frames[g.parentFrame].name
    ]
    return geometry


def test_a_mesh_takes_the_scale_of_its_default_class_as_mujoco_gives_it(tmp_path):
    """Pinocchio's parser reads a scale only on the <mesh> itself; MuJoCo applies the class's.
    The finger's collision mesh in its body's frame is where MuJoCo compiles it (MuJoCo turns a
    mesh onto its principal axes and moves the geom to match, so compare in the body frame)."""
    path = _write(tmp_path)
    hand = pg.load_hand(path)
    geometry = _finger_mesh(hand)
    bMg = hand.model.frames[geometry.parentFrame].placement.actInv(geometry.placement)
    points = np.asarray(geometry.geometry.points()) @ bMg.rotation.T + bMg.translation
    mj = mujoco.MjModel.from_xml_path(str(path))
    i = next(i for i in range(mj.ngeom) if mj.geom_type[i] == mujoco.mjtGeom.mjGEOM_MESH)
    k = mj.geom_dataid[i]
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, mj.geom_quat[i])
    mj_points = mj.mesh_vert[mj.mesh_vertadr[k] : mj.mesh_vertadr[k] + mj.mesh_vertnum[k]]
    mj_points = mj_points @ rotation.reshape(3, 3).T + mj.geom_pos[i]
    np.testing.assert_allclose(points.min(axis=0), mj_points.min(axis=0), atol=1e-6)
    np.testing.assert_allclose(points.max(axis=0), mj_points.max(axis=0), atol=1e-6)
    # Pinocchio alone gives the mesh at scale 1.
    bare = pin.buildGeomFromMJCF(pin.buildModelFromMJCF(str(path)), str(path), pin.COLLISION)
    raw = next(g for g in bare.geometryObjects if isinstance(g.geometry, coal.BVHModelBase))
    raw_extent = np.ptp(np.asarray(raw.geometry.vertices()), axis=0)
    np.testing.assert_allclose(np.ptp(points, axis=0), 0.25 * raw_extent, rtol=1e-6)


def test_a_collision_mesh_is_its_convex_hull_as_mujoco_collides_it(tmp_path):
    hand = pg.load_hand(_write(tmp_path, scale="0.25"))
    geometry = _finger_mesh(hand).geometry
    assert isinstance(geometry, coal.ConvexBase)
    mesh = coal.MeshLoader().load(str(tmp_path / "meshes" / "bottle.obj"), np.full(3, 0.25))
    vertices = np.asarray(mesh.vertices())
    # Every vertex of the mesh lies in the hull (the support of each hull face direction).
    hull = np.asarray(geometry.points())
    for direction in np.random.default_rng(0).normal(size=(50, 3)):
        assert (vertices @ direction).max() <= (hull @ direction).max() + 1e-12


def test_missing_visual_meshes_warn_and_the_hand_loads_with_its_collision_geometry(tmp_path):
    path = _write(tmp_path, missing_visual=True)
    with pytest.warns(UserWarning, match="visual geometry did not load.*not_here.stl"):
        hand = pg.load_hand(path)
    assert hand.visual_model.ngeoms == hand.collision_model.ngeoms


def test_a_missing_collision_mesh_is_an_error_naming_the_file(tmp_path):
    path = _write(tmp_path)
    (tmp_path / "meshes" / "bottle.obj").unlink()
    with pytest.raises(pg.ModelError, match=r"bottle\.obj"):
        pg.load_hand(path)


DESCRIPTION = {
    "frame": "palm",
    "fingers": {"only": {"joints": ["finger_joint"], "tip": "finger_tip", "synergy": [1.0]}},
    "open": {"finger_joint": 0.1},
    "object_pose": [0.05, 0.0, 0.05, 0.0, 0.0, 0.0, 1.0],
    "approach": [1.0, 0.0, 0.0],
}


def test_a_known_mjcf_model_takes_its_description(tmp_path, monkeypatch):
    monkeypatch.setitem(hands_module.MENAGERIE_DESCRIPTIONS, "tiny_hand", DESCRIPTION)
    hand = pg.load_hand(_write(tmp_path))
    assert hand.name == "tiny_hand" and hand.finger_names == ["only"]
    np.testing.assert_allclose(hand.approach, [1.0, 0.0, 0.0])
    assert hand.q_open[0] == pytest.approx(0.1)
    # A user's description overrides a key of the known one.
    hand = pg.load_hand(tmp_path / "hand.xml", {"approach": [0.0, 0.0, 1.0]})
    np.testing.assert_allclose(hand.approach, [0.0, 0.0, 1.0])
    assert hand.finger_names == ["only"]


def test_an_edited_copy_of_a_known_model_falls_back_to_the_tree(tmp_path, monkeypatch):
    edited = {**DESCRIPTION, "open": {"joint_not_in_the_file": 0.1}}
    monkeypatch.setitem(hands_module.MENAGERIE_DESCRIPTIONS, "tiny_hand", edited)
    hand = pg.load_hand(_write(tmp_path))
    assert hand.name == "hand" and hand.finger_names == ["finger_joint"]


def test_menagerie_descriptions_are_valid_descriptions():
    """Every description reads (keys, types) and names joints once; the models themselves are
    not shipped (scripts/peers/menagerie_hands.py measures them)."""
    for name, description in hands_module.MENAGERIE_DESCRIPTIONS.items():
        plain = {k: v for k, v in description.items() if k != "frame"}
        assert hands_module._read_description(plain) == plain, name
        assert isinstance(description["frame"], str), name
        joints = [j for f in description["fingers"].values() for j in f["joints"]]
        assert len(joints) == len(set(joints)), name
        assert set(description["open"]) <= set(joints), name
        for finger in description["fingers"].values():
            assert len(finger["synergy"]) == len(finger["joints"]), name
        if "approach" in description:
            assert np.linalg.norm(description["approach"]) == pytest.approx(1.0)


def test_the_approach_axis_defaults_to_the_object_direction_and_can_be_given():
    hand = pg.load_hand("three_finger")
    t = hand.object_pose.translation
    np.testing.assert_allclose(hand.approach, t / np.linalg.norm(t))
    with pytest.raises(pg.ModelError, match="unit 3-vector"):
        pg.load_hand("three_finger", {"approach": [0.0, 0.0, 2.0]})
    with pytest.raises(pg.ModelError, match="approach"):
        pg.load_hand("three_finger", {"object_pose": [0, 0, 0, 0, 0, 0, 1]})


def test_a_given_approach_axis_is_the_one_objects_back_off_along():
    """The default placement clears the open hand along the description's axis."""
    axis = np.array([0.0, 0.6, 0.8])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hand = pg.load_hand("three_finger", {"approach": axis.tolist()})
    scene = pg.load_scene("sphere", hand=hand, free_object=True)
    moved = scene.neutral()[-7:-4] - hand.object_pose.translation
    assert np.linalg.norm(np.cross(moved, axis)) < 1e-9
    assert moved @ axis >= 0.0


def test_a_known_description_s_placement_is_given_in_its_frame(tmp_path, monkeypatch):
    """object_pose and approach in the named body's frame reach the root frame through the
    kinematics at q = 0: here the finger's body, 2 cm along x and 1 cm up from the palm."""
    in_finger = {**DESCRIPTION, "frame": "finger", "approach": [0.0, 0.0, 1.0]}
    monkeypatch.setitem(hands_module.MENAGERIE_DESCRIPTIONS, "tiny_hand", in_finger)
    hand = pg.load_hand(_write(tmp_path))
    np.testing.assert_allclose(hand.object_pose.translation, [0.07, 0.0, 0.06], atol=1e-12)
    np.testing.assert_allclose(hand.approach, [0.0, 0.0, 1.0], atol=1e-12)


@pytest.mark.parametrize(
    "orientation",
    [
        'quat="0 1 0 1"',
        'axisangle="1 2 3 40"',
        'euler="10 20 30"',
        'xyaxes="1 1 0 -1 2 0.3"',
        'zaxis="0.3 -1 2"',
        'euler="10 20 30" eulerseq="XYZ"',
        'euler="0.1 0.2 0.3" angle="radian"',
        "",
    ],
)
def test_the_root_body_s_pose_is_the_one_mujoco_compiles(tmp_path, orientation):
    """Pinocchio's parser drops the root body's pose; pingrasp reads it as MuJoCo does."""
    from pingrasp.scene._urdf import mjcf_root_pose

    compiler = " ".join(p for p in orientation.split() if p.startswith(("eulerseq", "angle")))
    body = " ".join(p for p in orientation.split() if not p.startswith(("eulerseq", "angle")))
    path = tmp_path / "root.xml"
    path.write_text(
        f'<mujoco><compiler {compiler}/><worldbody><body name="b" pos="0.1 -0.2 0.3" {body}>'
        '<geom size="0.01"/></body></worldbody></mujoco>'
    )
    mj = mujoco.MjModel.from_xml_path(str(path))
    w, x, y, z = mj.body_quat[1]
    pose = mjcf_root_pose(path)
    np.testing.assert_allclose(pose.translation, mj.body_pos[1], atol=1e-12)
    expected = pin.Quaternion(w, x, y, z).toRotationMatrix()
    np.testing.assert_allclose(pose.rotation, expected, atol=1e-9)


TENDON_HAND = """<mujoco model="tendon_hand">
  <compiler angle="radian"/>
  <worldbody>
    <body name="palm" pos="0 0 0.05" quat="0 1 0 0">
      <geom type="box" size="0.03 0.03 0.005"/>
      <body name="proximal" pos="0.02 0 0.01">
        <joint name="j1" axis="0 1 0" range="0 1.5"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.04" size="0.008"/>
        <body name="distal" pos="0 0 0.04">
          <joint name="j2" axis="0 1 0" range="0 1.5"/>
          <geom type="capsule" fromto="0 0 0 0 0 0.03" size="0.008"/>
          <body name="tip" pos="0 0 0.03"/>
        </body>
      </body>
      <body name="thumb" pos="-0.02 0 0.01">
        <joint name="j3" axis="0 -1 0" range="0 1.5"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.05" size="0.008"/>
        <body name="thumb_tip" pos="0 0 0.05"/>
      </body>
    </body>
  </worldbody>
  <tendon><fixed name="t"><joint joint="j1" coef="1"/><joint joint="j2" coef="0.5"/></fixed></tendon>
  <actuator>
    <position name="a_t" tendon="t" kp="5" gear="2"/>
    <position name="a_3" joint="j3" kp="5"/>
  </actuator>
</mujoco>
"""


def test_an_mjcf_hand_runs_in_mujoco_with_its_own_actuators_and_in_its_file_s_world(tmp_path):
    """The tendon actuator's control is gear times the tendon's length (coefficients times
    joint positions); the root body sits at its file pose, and an object far from the hand
    stays where q puts it, in the root frame."""
    from pingrasp.dynamics._mujoco import MujocoEngine

    path = tmp_path / "hand.xml"
    path.write_text(TENDON_HAND)
    hand = pg.load_hand(path)
    np.testing.assert_allclose(hand.root_in_file.translation, [0.0, 0.0, 0.05])
    scene = pg.load_scene("sphere", hand=hand, free_object=True)
    engine = MujocoEngine(scene, pg.HoldSettings())
    q = scene.neutral()
    q[-7:-4] = [0.0, 0.0, 0.5]  # far in front
    q[[hand.model.joints[hand.model.getJointId(n)].idx_q for n in ("j1", "j2", "j3")]] = [
        0.2,
        0.4,
        0.3,
    ]
    engine.reset(q)
    np.testing.assert_allclose(engine.data.ctrl, [2.0 * (0.2 + 0.5 * 0.4), 0.3], atol=1e-12)
    engine.advance(q, 20, None, np.zeros(3))
    np.testing.assert_allclose(engine.trace().poses[-1], q[-7:], atol=1e-9)
    # MuJoCo's world: the object is at fMr * rMo.
    x, y, z = engine.data.qpos[engine.free_q : engine.free_q + 3]
    expected = hand.root_in_file.act(q[-7:-4])
    np.testing.assert_allclose([x, y, z], expected, atol=1e-9)


def test_the_fixed_root_does_not_collide_with_its_children_as_mujoco_s_parent_filter_would(
    tmp_path,
):
    """The proximal capsules overlap the palm box where they meet it; MuJoCo would skip that
    parent-child contact for a floating palm, not for one welded to the world."""
    from pingrasp.dynamics._mujoco import MujocoEngine

    path = tmp_path / "hand.xml"
    path.write_text(TENDON_HAND)
    scene = pg.load_scene("sphere", hand=pg.load_hand(path), free_object=True)
    engine = MujocoEngine(scene, pg.HoldSettings())
    q = scene.neutral()
    q[-7:-4] = [0.0, 0.0, 0.5]
    engine.reset(q)
    bodies = {
        tuple(
            sorted(engine.model.body(engine.model.geom_bodyid[g]).name for g in (c.geom1, c.geom2))
        )
        for c in engine.data.contact[: engine.data.ncon]
    }
    assert ("palm", "proximal") not in bodies and ("palm", "thumb") not in bodies
    spec = mujoco.MjSpec.from_file(str(path))
    raw = mujoco.MjData(model := spec.compile())
    mujoco.mj_forward(model, raw)
    assert raw.ncon > 0  # the overlap is there: a static palm collides with its children


def test_a_geom_takes_its_position_and_orientation_from_its_default_class(tmp_path):
    """As Menagerie's Allegro gives every collision box: MuJoCo's placement, not the joint's."""
    path = tmp_path / "boxes.xml"
    path.write_text(
        """<mujoco model="boxes"><default><default class="c">
      <geom type="box" size="0.01 0.02 0.03" pos="0.01 0 0.04" quat="0.9 0.1 0.2 0.3"/>
      <joint axis="0 1 0" range="0 1"/></default></default>
      <worldbody><body name="palm" childclass="c"><geom/>
        <body name="finger" pos="0 0 0.02"><joint name="j"/><geom/><geom pos="0 0 0.1"/>
          <body name="finger_tip" pos="0 0 0.1"/></body></body></worldbody></mujoco>"""
    )
    hand = pg.load_hand(path)
    mj = mujoco.MjModel.from_xml_path(str(path))
    placed = sorted(
        (
            hand.model.frames[g.parentFrame].name,
            tuple(
                np.round(
                    hand.model.frames[g.parentFrame].placement.actInv(g.placement).translation, 9
                )
            ),
        )
        for g in hand.collision_model.geometryObjects
    )
    expected = sorted(
        (
            mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_BODY, mj.geom_bodyid[i]),
            tuple(np.round(mj.geom_pos[i], 9)),
        )
        for i in range(mj.ngeom)
    )
    assert placed == expected
    for g in hand.collision_model.geometryObjects:
        i = next(
            i
            for i in range(mj.ngeom)
            if np.allclose(
                mj.geom_pos[i],
                hand.model.frames[g.parentFrame].placement.actInv(g.placement).translation,
            )
        )
        w, x, y, z = mj.geom_quat[i]
        rotation = hand.model.frames[g.parentFrame].placement.actInv(g.placement).rotation
        np.testing.assert_allclose(
            rotation, pin.Quaternion(w, x, y, z).toRotationMatrix(), atol=1e-9
        )
