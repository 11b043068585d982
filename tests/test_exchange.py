"""Grasps in DexGraspBench's format: written, read back, refused when hostile; and DexGraspBench's
own hold test on pingrasp's grasps, replayed in pingrasp's engines."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import pingrasp as pg

from .grasps import dexgraspbench_qpos

RECORD = json.loads((Path(__file__).parent / "data/peers/dexgraspbench_hold.json").read_text())


@pytest.fixture(scope="module")
def planned():
    scene = pg.load_scene("box", hand="allegro", free_object=True)
    plan = pg.plan_grasps(scene, n_samples=12, refine=0, seed=2)
    assert plan.grasps
    return scene, plan


def test_saved_grasps_read_back_as_they_were(planned, tmp_path):
    scene, plan = planned
    files = plan.save(tmp_path / "out", format="dexgraspbench")
    assert [f.name for f in files] == [f"{i}.npy" for i in range(len(plan.grasps))]
    back = pg.load_grasps(tmp_path / "out", scene)
    assert len(back) == len(plan.grasps)
    for a, b in zip(plan.grasps, back, strict=True):
        np.testing.assert_allclose(b.q, a.q, atol=1e-12)
        np.testing.assert_allclose(b.pregrasp_q, a.pregrasp_q, atol=1e-12)
        np.testing.assert_allclose(b.squeeze_q, a.squeeze_q, atol=1e-12)
        assert np.abs(pin.log6(a.palm_pose.actInv(b.palm_pose)).vector).max() < 1e-9
        assert b.is_force_closure == a.is_force_closure
        assert b.epsilon == pytest.approx(a.epsilon, rel=1e-9)
    record = np.load(files[0], allow_pickle=True).item()
    assert set(pg.exchange.DEXGRASPBENCH_KEYS) <= set(record)
    # The object's folder as DexGraspBench reads it: its mesh and its mass.
    folder = Path(record["obj_path"])
    info = json.loads((folder / "info/simplified.json").read_text())
    assert info["mass"] == pytest.approx(scene.object_inertia.mass)
    assert (folder / "urdf/meshes/convex_piece_000.obj").is_file()


def test_the_saved_object_and_hand_are_the_scene_s(planned, tmp_path):
    """The OBJ is the box (its volume and extent), the MJCF hand has the scene's joints."""
    mujoco = pytest.importorskip("mujoco")
    scene, plan = planned
    pg.save_grasps(tmp_path / "out", scene, plan.grasps[:1])
    text = (tmp_path / "out/object/urdf/meshes/convex_piece_000.obj").read_text().splitlines()
    vertices = np.array([[float(x) for x in line.split()[1:]] for line in text if line[0] == "v"])
    half = np.array(scene.object_shape.halfSide)
    np.testing.assert_allclose(np.abs(vertices).max(axis=0), half, rtol=1e-9)
    info = json.loads((tmp_path / "out/object/info/simplified.json").read_text())
    assert info["mass"] / info["density"] == pytest.approx(8 * np.prod(half), rel=1e-9)
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "out/hand.xml"))
    assert model.njnt == model.nu == scene.model.nq - 7


@pytest.mark.parametrize("name", pg.SHIPPED_HANDS)
def test_the_written_mjcf_hand_reads_back_through_pinocchio_s_mjcf_parser(name, tmp_path):
    """The same kinematics (the MJCF keeps 6 digits of each placement) and joint limits."""
    scene = pg.load_scene("box", hand=name, free_object=True)
    pg.save_grasps(tmp_path / "out", scene, [scene.close_hand()])
    hand, original = pg.load_hand(tmp_path / "out/hand.xml"), scene.hand
    assert hand.model.nq == original.model.nq and len(hand.fingers) == len(original.fingers)
    assert len(hand.collision_model.geometryObjects) == len(
        original.collision_model.geometryObjects
    )
    low, high = original.model.lowerPositionLimit, original.model.upperPositionLimit
    np.testing.assert_allclose(hand.model.lowerPositionLimit, low, atol=1e-6)
    np.testing.assert_allclose(hand.model.upperPositionLimit, high, atol=1e-6)
    q = low + np.random.default_rng(0).uniform(size=low.size) * (high - low)
    a, b = original.model.createData(), hand.model.createData()
    pin.forwardKinematics(original.model, a, q)
    pin.forwardKinematics(hand.model, b, q)
    for i in range(1, original.model.njoints):
        assert np.abs(pin.log6(a.oMi[i].actInv(b.oMi[i])).vector).max() < 1e-5


def test_save_never_writes_over_a_folder_with_files(planned, tmp_path):
    scene, plan = planned
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "mine.txt").write_text("keep")
    with pytest.raises(pg.InvalidInputError, match="not an empty folder"):
        pg.save_grasps(tmp_path / "full", scene, plan)
    assert (tmp_path / "full" / "mine.txt").read_text() == "keep"
    with pytest.raises(pg.InvalidInputError, match="format"):
        pg.save_grasps(tmp_path / "x", scene, plan, format="graspit")
    with pytest.raises(pg.InvalidInputError, match="no grasps"):
        pg.save_grasps(tmp_path / "y", scene, [])


class Boom:
    def __reduce__(self):
        return (print, ("this ran",))


def test_a_grasp_file_cannot_run_code(planned, tmp_path, capsys):
    scene, _ = planned
    path = tmp_path / "evil.npy"
    np.save(path, np.array({"obj_pose": Boom(), "grasp_qpos": 1}, dtype=object), allow_pickle=True)
    with pytest.raises(pg.InvalidInputError, match=r"may not build builtins\.print"):
        pg.load_grasps(path, scene)
    assert "this ran" not in capsys.readouterr().out
    with pytest.raises(pg.InvalidInputError, match="not a DexGraspBench grasp"):
        np.save(tmp_path / "array.npy", np.zeros(3))
        pg.load_grasps(tmp_path / "array.npy", scene)
    (tmp_path / "junk.npy").write_bytes(b"not numpy at all")
    with pytest.raises(pg.InvalidInputError, match="cannot read it"):
        pg.load_grasps(tmp_path / "junk.npy", scene)
    with pytest.raises(pg.InvalidInputError, match=r"no \.npy"):
        (tmp_path / "empty").mkdir()
        pg.load_grasps(tmp_path / "empty", scene)


def test_joints_that_do_not_fit_the_hand_are_refused(planned):
    scene, _ = planned
    pose = [0, 0, 0, 1.0, 0, 0, 0]
    with pytest.raises(pg.InvalidInputError, match="this hand needs 7"):
        pg.grasp_from_qpos(scene, pose, np.zeros(10), np.zeros(10), np.zeros(10))
    with pytest.raises(pg.InvalidInputError, match="unit quaternion"):
        pg.grasp_from_qpos(scene, [0, 0, 0, 2.0, 0, 0, 0], *[np.zeros(23)] * 3)


def test_a_moving_palm_is_kept_as_its_offset(planned):
    """BODex's pregrasp palm differs from the grasp's: the grasp's palm serves all three, and the
    offset is reported."""
    scene, plan = planned
    g = plan.grasps[0]
    palm = pin.SE3ToXYZQUAT(g.palm_pose)
    xyz_wxyz = np.array([*palm[:3], palm[6], *palm[3:6]])
    moved = xyz_wxyz.copy()
    moved[0] -= 0.01
    grasp = pg.grasp_from_qpos(
        scene,
        [0, 0, 0, 1.0, 0, 0, 0],
        np.concatenate([moved, g.pregrasp_q]),
        np.concatenate([xyz_wxyz, g.q]),
        np.concatenate([xyz_wxyz, g.squeeze_q]),
    )
    assert grasp.parameters["palm_offsets"]["pregrasp_qpos"][0] == pytest.approx(0.01)
    assert grasp.parameters["palm_offsets"]["squeeze_qpos"] == pytest.approx((0.0, 0.0), abs=1e-12)


def test_the_record_is_dexgraspbench_s_own_run():
    assert RECORD["peer"] == "JYChen18/DexGraspBench" and len(RECORD["commit"]) == 40
    assert len(RECORD["grasps"]) >= 300
    hands = {g["hand"] for g in RECORD["grasps"]}
    assert hands == {"three_finger", "allegro", "parallel_jaw", "panda_gripper"}
    held = np.mean([g["held"] for g in RECORD["grasps"]])
    assert 0.25 <= held <= 0.75  # a set on which agreement means something


def test_pingrasp_s_mujoco_engine_gives_dexgraspbench_s_verdicts():
    """Every fifteenth grasp of the record (both held and not), replayed in pingrasp's MuJoCo engine:
    the verdicts of DexGraspBench's own fcMocapEval, and displacements within 2 cm of its."""
    pytest.importorskip("mujoco")
    scenes: dict[tuple[str, str], pg.Scene] = {}
    sample = RECORD["grasps"][::15]
    agree = []
    for entry in sample:
        key = (entry["hand"], entry["object"])
        if key not in scenes:
            scenes[key] = pg.load_scene(key[1], hand=key[0], free_object=True)
        scene = scenes[key]
        grasp = pg.grasp_from_qpos(
            scene,
            entry["obj_pose"],
            entry["pregrasp_qpos"],
            entry["grasp_qpos"],
            entry["squeeze_qpos"],
        )
        result = pg.simulate_hold(scene, grasp, engine="mujoco")
        agree.append(result.held == entry["held"])
        if result.held and entry["held"]:
            assert abs(result.max_translation - entry["delta_pos"]) < 0.02
    assert {e["held"] for e in sample} == {True, False}
    assert np.mean(agree) >= 0.95, f"{np.mean(agree):.1%} of {len(agree)}"


def test_a_moving_palm_is_written_and_read_back(tmp_path):
    """The pregrasp's palm 2 cm back and turned: save_grasps writes each stage's palm, and
    load_grasps gives the same three poses."""
    scene = pg.load_scene("box", hand="parallel_jaw", free_object=True)
    grasp = scene.close_hand()
    oMw = scene.object_placement(grasp.q).inverse()
    moved = oMw * pin.SE3(pin.exp3(np.array([0.0, 0.1, 0.0])), -0.02 * scene.hand.approach)

    qpos = dexgraspbench_qpos
    planned = pg.grasp_from_qpos(
        scene,
        [0, 0, 0, 1, 0, 0, 0],
        qpos(moved, grasp.pregrasp_q),
        qpos(oMw, grasp.q),
        qpos(oMw, grasp.squeeze_q),
    )
    (file,) = pg.save_grasps(tmp_path / "out", scene, [planned])
    (back,) = pg.load_grasps(file, scene)
    assert back.squeeze_palm_pose is None
    np.testing.assert_allclose(back.pregrasp_palm_pose.homogeneous, moved.homogeneous, atol=1e-12)
    np.testing.assert_allclose(back.palm_pose.homogeneous, oMw.homogeneous, atol=1e-12)


def test_a_squeeze_target_past_a_joint_limit_is_clamped_and_the_rest_refused():
    """The squeeze is a target (clamped, as MuJoCo clamps a position actuator's control to its
    range); a pregrasp or grasp past a limit is a state no hand reaches: refused."""
    scene = pg.load_scene("box", hand="parallel_jaw", free_object=True)
    grasp = scene.close_hand()
    oMw = scene.object_placement(grasp.q).inverse()
    x, y, z, qx, qy, qz, qw = pin.SE3ToXYZQUAT(oMw)
    palm = [x, y, z, qw, qx, qy, qz]
    high = scene.model.upperPositionLimit[0]
    squeeze = grasp.squeeze_q[:-7].copy()
    squeeze[0] = high + 0.01
    planned = pg.grasp_from_qpos(
        scene,
        [0, 0, 0, 1, 0, 0, 0],
        [*palm, *grasp.pregrasp_q[:-7]],
        [*palm, *grasp.q[:-7]],
        [*palm, *squeeze],
    )
    assert planned.squeeze_q[0] == high
    assert planned.parameters["squeeze_clamped"] == pytest.approx(0.01)
    with pytest.raises(pg.InvalidInputError, match="outside its joint limits"):
        pg.grasp_from_qpos(
            scene,
            [0, 0, 0, 1, 0, 0, 0],
            [*palm, *squeeze],
            [*palm, *grasp.q[:-7]],
            [*palm, *squeeze],
        )


def test_one_bad_file_does_not_sink_a_folder_read_when_asked_to_skip(tmp_path):
    """A grasp past a joint limit and a file that is no grasp, among two good ones: "raise" names
    the first bad file; "skip" reads the two and warns once about the others."""
    scene = pg.load_scene("box", hand="parallel_jaw", free_object=True)
    grasp = scene.close_hand()
    files = pg.save_grasps(tmp_path / "out", scene, [grasp, grasp])
    folder = files[0].parent
    record = np.load(files[0], allow_pickle=True).item()
    record["grasp_qpos"] = record["grasp_qpos"].copy()
    record["grasp_qpos"][7] = scene.model.upperPositionLimit[0] + 0.5
    np.save(folder / "2.npy", np.array(record, dtype=object), allow_pickle=True)
    np.save(folder / "3.npy", np.arange(3))  # an array, not a grasp
    with pytest.raises(pg.InvalidInputError, match=r"2\.npy.*joint limits"):
        pg.load_grasps(folder, scene)
    with pytest.warns(UserWarning, match=r"left out 2 of 4 files.*2\.npy.*3\.npy"):
        grasps = pg.load_grasps(folder, scene, on_error="skip")
    assert [Path(g.parameters["source"]).name for g in grasps] == ["0.npy", "1.npy"]
    with pytest.raises(pg.InvalidInputError, match="on_error"):
        pg.load_grasps(folder, scene, on_error="ignore")
