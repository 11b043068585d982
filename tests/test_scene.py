"""The hand and objects in Pinocchio and coal: models, contacts, closing the hand, hand Jacobian."""

from __future__ import annotations

import subprocess
import sys

import coal
import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial import ConvexHull

import pingrasp as pg
from pingrasp.scene.scene import SHIPPED_OBJECTS, load_scene, models_dir

FINGERS = ("f1", "f2", "thumb")

BOX_HALF = np.array([0.05, 0.025, 0.02])  # the seed's rectangle 2l x l with l = 5 cm, depth 4 cm
CYLINDER = (0.035, 0.12)  # radius, length, axis along x
SPHERE = 0.04


@pytest.fixture(scope="module", params=SHIPPED_OBJECTS)
def grasp(request):
    scene = load_scene(request.param)
    return request.param, scene, scene.close_hand()


@pytest.mark.subprocess
def test_models_load_without_urdfdom_warnings():
    code = (
        "from pingrasp.scene.scene import load_scene, SHIPPED_OBJECTS\n"
        "for name in SHIPPED_OBJECTS:\n"
        "    load_scene(name, free_object=True)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stderr
    assert result.stderr == "" and result.stdout == ""


def test_hand_kinematics_and_inertias():
    model = pin.buildModelFromUrdf(str(models_dir() / "three_finger_hand.urdf"))
    assert model.nq == 8  # two spreads, and two flexion joints on each of three fingers
    names = [model.names[i] for i in range(1, model.njoints)]
    for finger in FINGERS:
        assert f"{finger}_proximal_joint" in names and f"{finger}_distal_joint" in names
    assert (model.lowerPositionLimit < model.upperPositionLimit).all()
    # Each link's inertia against Pinocchio's own formula for its primitive.
    body = {model.frames[i].name: model.frames[i].parentJoint for i in range(len(model.frames))}
    expected = {
        "f1_proximal": pin.Inertia.FromCylinder(2700 * np.pi * 0.01**2 * 0.06, 0.01, 0.06),
        "f1_distal": pin.Inertia.FromCylinder(2700 * np.pi * 0.009**2 * 0.045, 0.009, 0.045),
    }
    for link, inertia in expected.items():
        joint = body[link]
        placement = model.frames[model.getFrameId(link)].placement
        # Shift Pinocchio's centred cylinder to the link's centre, half a length up its axis.
        length = 0.06 if "proximal" in link else 0.045
        reference = placement.act(pin.SE3(np.eye(3), np.array([0, 0, length / 2])).act(inertia))
        if link == "f1_distal":  # the fingertip sphere shares the distal joint
            tip = model.frames[model.getFrameId("f1_tip")].placement
            reference = reference + tip.act(
                pin.Inertia.FromSphere(1200 * 4 / 3 * np.pi * 0.011**3, 0.011)
            )
        np.testing.assert_allclose(
            model.inertias[joint].matrix(), reference.matrix(), rtol=1e-5, atol=1e-12
        )
    for name, mass in [
        ("box", 1200 * 0.1 * 0.05 * 0.04),
        ("sphere", 1200 * 4 / 3 * np.pi * SPHERE**3),
    ]:
        obj = pin.buildModelFromUrdf(str(models_dir() / "objects" / f"{name}.urdf"))
        assert obj.inertias[0].mass == pytest.approx(mass, rel=1e-5)


def analytic(name: str, point: np.ndarray) -> tuple[float, np.ndarray]:
    """Signed distance of a point (object frame) to the object's surface, and the inward normal."""
    if name == "sphere":
        return np.linalg.norm(point) - SPHERE, -point / np.linalg.norm(point)
    if name == "cylinder":
        radial = np.array([0.0, point[1], point[2]])
        return np.linalg.norm(radial) - CYLINDER[0], -radial / np.linalg.norm(radial)
    if name == "box":
        axis = int(np.argmax(np.abs(point) / BOX_HALF))
        normal = np.zeros(3)
        normal[axis] = -np.sign(point[axis])
        return abs(point[axis]) - BOX_HALF[axis], normal
    raise AssertionError(name)


def test_every_object_is_grasped_by_three_fingertips(grasp):
    _name, scene, result = grasp
    assert result.fingers == FINGERS and not result.missed and not result.blocked
    assert len(result.contacts) == 3
    for finger, distance in result.scene_contacts.distances.items():
        assert 0.0 <= distance <= 0.5e-3, finger
    q = result.q
    hand = slice(0, scene.model.nq)
    assert (q[hand] >= scene.model.lowerPositionLimit[hand]).all()
    assert (q[hand] <= scene.model.upperPositionLimit[hand]).all()


def test_contacts_lie_on_the_surface_with_analytic_normals(grasp):
    name, _scene, result = grasp
    if name == "bottle":
        # The mesh (convex): the contact point p is on the hull, and it is the hull point nearest
        # the fingertip centre s, so (s - p) . (x - p) <= 0 for every vertex x; the inward normal
        # points from s to p (the fingertip is a sphere).
        vertices = np.asarray(_scene.object_shape.vertices())  # the mesh, used as it is
        offsets_of = ConvexHull(vertices).equations
        state = _scene.at(result.q)
        oMw = _scene.object_placement(result.q).inverse()
        for finger, c in zip(result.fingers, result.contacts, strict=True):
            assert abs((offsets_of[:, :3] @ c.point + offsets_of[:, 3]).max()) < 1e-9
            centre = oMw.act(state.data.oMf[_scene.frame_id(f"{finger}_tip")].translation)
            assert ((vertices - c.point) @ (centre - c.point)).max() < 1e-12
            np.testing.assert_allclose(
                c.normal, (c.point - centre) / np.linalg.norm(c.point - centre), atol=1e-9
            )
        return
    for c in result.contacts:
        distance, normal = analytic(name, c.point)
        assert abs(distance) < 1e-9
        np.testing.assert_allclose(c.normal, normal, atol=1e-9)


@pytest.mark.parametrize("name", ["box", "cylinder", "sphere"])
def test_grasp_map_equals_the_one_written_from_the_fingertip_centres(name):
    """The contact of a fingertip sphere (centre s) is the surface point nearest s: derived by hand."""
    scene = load_scene(name)
    result = scene.close_hand()
    state = scene.at(result.q)
    oMw = scene.object_placement(result.q).inverse()
    contacts = []
    for finger in result.fingers:
        s = oMw.act(state.data.oMf[scene.frame_id(f"{finger}_tip")].translation)
        if name == "sphere":
            point, normal = SPHERE * s / np.linalg.norm(s), -s / np.linalg.norm(s)
        elif name == "cylinder":
            radial = np.array([0.0, s[1], s[2]]) / np.hypot(s[1], s[2])
            point, normal = np.array([s[0], 0, 0]) + CYLINDER[0] * radial, -radial
        else:
            axis = int(np.argmax(np.abs(s) - BOX_HALF))
            point = s.copy()
            point[axis] = np.sign(s[axis]) * BOX_HALF[axis]
            normal = np.zeros(3)
            normal[axis] = -np.sign(s[axis])
        contacts.append(pg.Contact.from_point_normal(point, normal, "point_friction", 0.5))
    np.testing.assert_allclose(pg.grasp_map(result.contacts), pg.grasp_map(contacts), atol=1e-9)


def test_closure_of_the_cylinder_and_of_a_frictionless_pinch():
    cylinder = load_scene("cylinder")
    assert pg.force_closure(cylinder.close_hand(mu=0.5).contacts).is_force_closure
    sphere = load_scene("sphere")
    pinch = sphere.close_hand(fingers=("f1", "thumb"), mu=0.0)
    assert pinch.fingers == ("f1", "thumb")
    assert not pg.force_closure(pinch.contacts).is_force_closure


def test_approach_poses():
    """Grasps from a few approach poses: rotated and shifted objects are still held."""
    for name, pose in [
        ("box", pin.SE3(pin.rpy.rpyToMatrix(0, 0, 0.3), np.array([0.0, 0.0, 0.11]))),
        ("cylinder", pin.SE3(pin.rpy.rpyToMatrix(0.4, 0, 0), np.array([0.0, 0.005, 0.11]))),
        ("sphere", pin.SE3(np.eye(3), np.array([0.01, -0.005, 0.105]))),
        ("bottle", pin.SE3(pin.rpy.rpyToMatrix(0.2, 0, 0.15), np.array([0.015, 0.0, 0.112]))),
    ]:
        scene = load_scene(name, object_pose=pose)
        result = scene.close_hand()
        assert len(result.contacts) >= 2, name
        for c in result.contacts:
            if name in ("cylinder", "sphere"):
                distance, _normal = analytic(name, c.point)
                assert abs(distance) < 1e-9


def test_penetration_is_reported_not_accepted():
    scene = load_scene("sphere")
    q = scene.close_hand().q
    q[scene.model.joints[scene.model.getJointId("f1_distal_joint")].idx_q] += 0.2
    with pytest.raises(pg.PenetrationError) as info:
        scene.contacts(q)
    assert info.value.finger == "f1" and info.value.depth > 1e-3
    report = scene.contacts(q, on_penetration="report")
    assert "f1" in report.penetrating and "f1" not in report.fingers
    assert report.fingers == ("f2", "thumb")


def test_missed_and_separated_fingers():
    far = load_scene("sphere", object_pose=pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.5])))
    result = far.close_hand()
    assert set(result.missed) == set(FINGERS) and result.contacts == []
    assert set(result.scene_contacts.separated) == set(FINGERS)


def test_hand_jacobian_against_finite_differences():
    scene = load_scene("cylinder", free_object=True)
    result = scene.close_hand()
    q = result.q
    J = scene.hand_jacobian(q, result)
    assert J.shape == (9, scene.model.nv)
    np.testing.assert_array_equal(J[:, -6:], 0.0)
    rng = np.random.default_rng(0)
    v = rng.normal(size=scene.model.nv)
    v[-6:] = 0.0
    h = 1e-6
    state = scene.at(q)
    wMo = scene.object_placement(q)
    finite = []
    for finger, contact in zip(result.fingers, result.contacts, strict=True):
        fid = scene.frame_id(f"{finger}_tip")
        wMc = wMo * contact.oMc
        fMc = pin.SE3(state.data.oMf[fid]).inverse() * wMc  # the finger-fixed contact frame
        moved = []
        for sign in (1.0, -1.0):
            state = scene.at(pin.integrate(scene.model, q, sign * h * v))
            moved.append(pin.SE3(state.data.oMf[fid]) * fMc)
        twist = (
            pin.log6(wMc.inverse() * moved[0]).vector - pin.log6(wMc.inverse() * moved[1]).vector
        ) / (2 * h)
        finite.append(twist[:3])  # B^T for point contacts with friction: the linear part
    np.testing.assert_allclose(J @ v, np.concatenate(finite), atol=1e-8)


def test_grasp_constraint_against_pinocchio_contact_constraints():
    """For velocities that keep every contact sticking (the null space of Pinocchio's 3-D contact
    constraint Jacobian), the fingertips' contact velocities equal G^T V_o: J_h qdot = G^T V_o."""
    scene = load_scene("sphere", free_object=True)
    result = scene.close_hand()
    q = result.q
    state = scene.at(q)
    wMo = scene.object_placement(q)
    model, data = scene.model, scene.model.createData()
    object_joint = model.frames[scene.frame_id(scene.object_frame)].parentJoint
    constraints = pin.StdVec_RigidConstraintModel()
    for finger, contact in zip(result.fingers, result.contacts, strict=True):
        finger_joint = model.frames[scene.frame_id(f"{finger}_tip")].parentJoint
        wMc = wMo * contact.oMc
        constraints.append(
            pin.RigidConstraintModel(
                pin.ContactType.CONTACT_3D,
                model,
                finger_joint,
                state.data.oMi[finger_joint].inverse() * wMc,
                object_joint,
                state.data.oMi[object_joint].inverse() * wMc,
                pin.LOCAL,
            )
        )
    datas = pin.StdVec_RigidConstraintData()
    for constraint in constraints:
        datas.append(constraint.createData())
    pin.initConstraintDynamics(model, data, constraints, datas)
    zeros = np.zeros(model.nv)
    pin.constraintDynamics(
        model, data, q, zeros, zeros, constraints, datas, pin.ProximalSettings(1e-12, 1e-12, 10)
    )
    Jc = pin.getConstraintsJacobian(model, data, constraints, datas)
    _, sigma, vt = np.linalg.svd(Jc)
    sticking = vt[int((sigma > 1e-9).sum()) :]
    assert sticking.shape[0] == model.nv - 9
    J = scene.hand_jacobian(q, result)
    G = pg.grasp_map(result.contacts)
    for v in sticking:
        assert np.abs(J @ v).max() > 1e-6  # not trivially zero
        np.testing.assert_allclose(J @ v, G.T @ v[-6:], atol=1e-12)


def test_frames_and_bad_input():
    scene = load_scene("box")
    assert scene.frame_id("object") == scene.model.getFrameId("object")
    with pytest.raises(pg.FrameNotFoundError) as info:
        scene.frame_id("f4_tip")
    assert "f1_tip" in info.value.valid and "f1_tip" in str(info.value)
    with pytest.raises(pg.ModelError, match="unknown object"):
        load_scene("teapot")
    with pytest.raises(pg.ShapeError):
        scene.contacts(np.zeros(3))
    q = scene.neutral()
    q[1] = 5.0
    with pytest.raises(pg.InvalidInputError, match="outside its joint limits"):
        scene.contacts(q)
    with pytest.raises(pg.InvalidInputError, match="unknown fingers"):
        scene.close_hand(fingers=("pinky",))
    with pytest.raises(pg.InvalidPoseError):
        load_scene("box", object_pose=pin.SE3(2 * np.eye(3), np.zeros(3)))


def test_user_models(tmp_path):
    # A user's URDF with a box, a malformed URDF, and a bare mesh.
    urdf = tmp_path / "crate.urdf"
    urdf.write_text(
        '<?xml version="1.0"?><robot name="crate"><link name="crate">'
        '<inertial><mass value="0.2"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>'
        '<collision><geometry><box size="0.06 0.06 0.06"/></geometry></collision></link></robot>'
    )
    scene = load_scene(urdf)
    assert scene.object_frame == "crate"
    assert len(scene.close_hand().contacts) == 3
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot><link name='a'>")
    with pytest.raises(pg.ModelError):
        load_scene(broken)
    mesh = load_scene(models_dir() / "meshes" / "bottle.stl")
    assert mesh.object_frame == "object"
    assert mesh.model.inertias[-1].mass > 0
    with pytest.raises(pg.ModelError):
        load_scene(tmp_path / "missing.urdf")


def test_gravity_wrench_is_the_weight_at_the_centre_of_mass():
    pose = pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 0.5), np.array([0.0, 0.0, 0.11]))
    scene = load_scene("bottle", object_pose=pose)
    inertia = scene.object_inertia
    assert (
        inertia.mass > 0 and np.linalg.norm(inertia.lever) > 1e-3
    )  # the bottle's COM is off origin
    weight_at_com = pin.Force(np.array([0.0, 0.0, -9.81 * inertia.mass]), np.zeros(3))  # world axes
    oMcom = pin.SE3(pose.rotation.T, inertia.lever)  # COM frame with world-parallel axes, in o
    expected = oMcom.act(weight_at_com).vector
    np.testing.assert_allclose(scene.gravity_wrench(scene.neutral()), expected, atol=1e-12)


def test_the_shipped_bottle_has_the_exact_inertia_of_its_mesh():
    """scripts/generate_models.py writes coal's exact mesh moments (no sampling): the URDF's
    inertia equals the mesh's at the URDF's mean density, to the 6 digits the URDF keeps."""
    scene = pg.load_scene("bottle")
    mesh = coal.MeshLoader().load(str(models_dir() / "meshes" / "bottle.stl"))
    density = scene.object_inertia.mass / mesh.computeVolume()
    np.testing.assert_allclose(scene.object_inertia.lever, mesh.computeCOM(), atol=1e-7)
    inertia = density * np.asarray(mesh.computeMomentofInertiaRelatedToCOM())
    np.testing.assert_allclose(scene.object_inertia.inertia, inertia, rtol=1e-5, atol=1e-11)


TINY = """<?xml version="1.0"?>
<robot name="tiny"><link name="object">
  <inertial><origin xyz="0 0 0"/><mass value="0.01"/>
    <inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>
  <collision><geometry><sphere radius="0.004"/></geometry></collision>
  <visual><geometry><sphere radius="0.004"/></geometry></visual>
</link></robot>
"""


def test_fingers_that_meet_before_the_object_are_reported_blocked(tmp_path):
    """An object too small for the hand: the Allegro's ring finger and thumb meet above it."""
    path = tmp_path / "tiny.urdf"
    path.write_text(TINY)
    scene = pg.load_scene(path, hand="allegro")
    grasp = scene.close_hand()
    assert grasp.blocked and set(grasp.blocked) == set(grasp.blocked_by)
    for finger in grasp.blocked:
        assert grasp.finger_status[finger] == "blocked"
        other = grasp.blocked_by[finger].removeprefix("finger ")
        assert other in scene.hand.finger_names and other != finger
        assert finger not in grasp.fingers  # a blocked finger holds nothing
    # Every finger ends touched, missed or blocked: none is left in mid-air unreported.
    assert set(grasp.finger_status.values()) <= {"touched", "missed", "blocked"}
    assert set(grasp.missed) | set(grasp.blocked) | set(grasp.fingers) == set(
        scene.hand.finger_names
    )


def test_closing_from_a_configuration_that_already_touches_is_refused():
    scene = pg.load_scene("box")
    grasp = scene.close_hand()
    with pytest.raises(pg.InvalidInputError, match="already touches the object"):
        scene.close_hand(grasp.q)
