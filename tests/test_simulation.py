"""Frictional contact simulation: closed forms, Pinocchio's bilateral dynamics, energy."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

from pingrasp.dynamics.simulation import ContactSimulator, SimContacts
from pingrasp.errors import InvalidInputError, InvalidTypeError, SimulationError
from pingrasp.scene.scene import load_scene

G = 9.81


def box_on_plane(mass=2.0, side=(0.2, 0.1, 0.05), tilt=0.0):
    """A free box resting on the plane z = 0; an incline of ``tilt`` [rad] is the plane with
    gravity turned about y (the box slides along +x)."""
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "box")
    model.appendBodyToJoint(joint, pin.Inertia.FromBox(mass, *side), pin.SE3.Identity())
    model.gravity = pin.Motion(G * np.array([np.sin(tilt), 0.0, -np.cos(tilt)]), np.zeros(3))
    geometry = pin.GeometryModel()
    plane = coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)
    geometry.addGeometryObject(pin.GeometryObject("ground", 0, pin.SE3.Identity(), plane))
    geometry.addGeometryObject(
        pin.GeometryObject("box", joint, pin.SE3.Identity(), coal.Box(*side))
    )
    q = pin.neutral(model)
    q[2] = side[2] / 2
    return model, geometry, q


def run(sim, q, v, steps):
    for _ in range(steps):
        step = sim.step(q, v)
        q, v = step.q, step.v
    return q, v, step


@pytest.mark.parametrize(("solver", "tol", "rel"), [("admm", 1e-9, 1e-7), ("pgs", 1e-7, 1e-4)])
def test_box_rests_on_a_plane_with_its_weight_on_the_four_corners(solver, tol, rel):
    """(PGS converges slowly on the four redundant corners: a looser tolerance and accuracy.)"""
    model, geometry, q = box_on_plane(mass=2.0)
    sim = ContactSimulator(
        model, geometry, [(0, 1)], mu=0.5, dt=1e-3, solver=solver, tol=tol, max_iterations=20000
    )
    q, v, step = run(sim, q, np.zeros(6), 200)
    assert len(step.contacts) == 4  # coal's patch: the four corners of the bottom face
    corners = np.array([f.translation[:2] for f in step.contacts.frames])
    assert np.allclose(np.sort(np.abs(corners), axis=0), [[0.1, 0.05]] * 4, atol=1e-9)
    forces = step.impulses / sim.dt
    assert np.sum(forces[:, 2]) == pytest.approx(2.0 * G, rel=rel)
    # Tangential forces may cancel pairwise (the four corners are statically indeterminate).
    assert np.allclose(forces[:, :2].sum(axis=0), 0.0, atol=rel * G)
    assert np.allclose(v, 0.0, atol=rel)
    assert q[2] == pytest.approx(0.025, abs=1e-6)


@pytest.mark.parametrize("mu", [0.3, 0.7])
@pytest.mark.parametrize("ratio", [0.5, 0.9, 1.1, 1.6])
def test_block_on_an_incline_sticks_below_atan_mu_and_slides_at_g_sin_minus_mu_cos(mu, ratio):
    """tan(theta) = ratio * mu: below 1 it sticks, above it slides with a = g (sin - mu cos)."""
    theta = np.arctan(ratio * mu)
    model, geometry, q = box_on_plane(mass=1.3, tilt=theta)
    dt, steps = 1e-3, 300
    sim = ContactSimulator(model, geometry, [(0, 1)], mu=mu, dt=dt)
    q, v, step = run(sim, q, np.zeros(6), steps)
    expected = max(0.0, G * (np.sin(theta) - mu * np.cos(theta)))
    assert v[0] == pytest.approx(expected * steps * dt, abs=1e-7)
    assert q[0] == pytest.approx(expected * dt * dt * steps * (steps + 1) / 2, abs=1e-8)
    assert np.allclose(v[1:], 0.0, atol=1e-7)
    forces = step.impulses.sum(axis=0) / dt  # the plane holds the weight across the slope
    assert forces[2] == pytest.approx(1.3 * G * np.cos(theta), rel=1e-6)
    friction = -1.3 * G * np.sin(theta) if ratio < 1 else -mu * forces[2]
    assert forces[0] == pytest.approx(friction, rel=1e-5)


def test_without_friction_sliding_and_spinning_go_on_and_an_impact_keeps_the_tangential_motion():
    model, geometry, q0 = box_on_plane(mass=1.0)
    sim = ContactSimulator(model, geometry, [(0, 1)], mu=0.0, dt=1e-3)
    v = np.array([0.8, -0.3, 0.0, 0.0, 0.0, 2.0])  # sliding and spinning about the normal
    q, v_end, step = run(sim, q0, v, 400)
    assert len(step.contacts) == 4
    # No friction: no torque about the normal, and no force along the plane: the centre keeps its
    # world velocity (v is in the turning box frame: to the first order of the step there).
    assert np.allclose(v_end[3:], v[3:], atol=1e-12)
    R = pin.XYZQUATToSE3(q).rotation
    assert np.allclose(R @ v_end[:3], v[:3], atol=1e-3)
    assert abs(v_end[2]) < 1e-12

    q, v_end, _ = run(sim, q0, np.array([0.8, -0.3, 0, 0, 0, 0]), 400)  # sliding alone: exact
    assert np.allclose(v_end, [0.8, -0.3, 0, 0, 0, 0], atol=1e-12)
    assert q[:3] == pytest.approx([0.8 * 0.4, -0.3 * 0.4, 0.025], abs=1e-9)

    data = model.createData()
    q = q0.copy()
    q[2] = 0.1  # dropped from 7.5 cm while sliding
    v = np.array([0.5, 0.2, 0.0, 0.0, 0.0, 0.0])
    energy = [pin.computeMechanicalEnergy(model, data, q, v)]
    for _ in range(300):
        step = sim.step(q, v)
        q, v = step.q, step.v
        energy.append(pin.computeMechanicalEnergy(model, data, q, v))
    assert np.allclose(v, [0.5, 0.2, 0, 0, 0, 0], atol=1e-9)  # the impact took the normal part
    assert q[2] == pytest.approx(0.025, abs=1e-6)
    assert np.all(np.diff(energy) <= 1e-10 * energy[0])  # never grows: the impact is inelastic
    rest = 0.5 * (0.5**2 + 0.2**2) + G * 0.025
    assert energy[-1] == pytest.approx(rest, rel=1e-6)


def test_a_stuck_grasp_step_equals_pinocchio_bilateral_constraint_dynamics():
    """At rest with the gaps closed and the contact forces inside their cones, the impulses of one
    step are dt times the forces of Pinocchio's constraintDynamics with 3-D point contacts."""
    scene = load_scene("box", free_object=True)
    grasp = scene.close_hand()
    model = scene.model
    og = scene.object_geometry_id
    object_joint = model.frames[scene.object_frame_id].parentJoint
    pairs = [(i, og) for i in range(len(scene.collision_model.geometryObjects)) if i != og]
    dt = 1e-3
    sim = ContactSimulator(model, scene.collision_model, pairs, mu=0.9, dt=dt, tol=1e-12)
    found = sim.detect(grasp.q)
    contacts = SimContacts(found.pairs, found.joints, found.frames, np.zeros(len(found)))
    # Squeeze: every finger pushes 3 N along its contact normal, gravity compensated.
    data = model.createData()
    pin.computeJointJacobians(model, data, grasp.q)
    tau = pin.computeGeneralizedGravity(model, data, grasp.q)
    tau[-6:] = 0.0
    for (ja, _), wMc in zip(contacts.joints, contacts.frames, strict=True):
        J = pin.getFrameJacobian(model, data, ja, data.oMi[ja].actInv(wMc), pin.LOCAL)
        tau += J[:3].T @ np.array([0.0, 0.0, 3.0])
    step = sim.step(grasp.q, np.zeros(model.nv), tau, contacts=contacts)

    cms = pin.StdVec_RigidConstraintModel()
    for (ja, jb), wMc in zip(contacts.joints, contacts.frames, strict=True):
        assert jb == object_joint
        cms.append(
            pin.RigidConstraintModel(
                pin.ContactType.CONTACT_3D,
                model,
                ja,
                data.oMi[ja].actInv(wMc),
                jb,
                data.oMi[jb].actInv(wMc),
                pin.LOCAL,
            )
        )
    cds = pin.StdVec_RigidConstraintData()
    for cm in cms:
        cds.append(cm.createData())
    pin.initConstraintDynamics(model, data, cms, cds)
    a = pin.constraintDynamics(
        model, data, grasp.q, np.zeros(model.nv), tau, cms, cds, pin.ProximalSettings(1e-14, 0.0, 1)
    )
    bilateral = -np.array([d.contact_force.linear for d in cds])  # on the object
    mu_needed = np.linalg.norm(bilateral[:, :2], axis=1) / bilateral[:, 2]
    assert np.all(mu_needed < 0.9)  # the bilateral forces are inside the cones: nothing slips
    assert np.allclose(
        step.impulses / dt, bilateral, rtol=1e-7, atol=1e-7 * np.abs(bilateral).max()
    )
    assert np.allclose(step.v / dt, a, atol=1e-6 * np.abs(a).max())


def test_simulator_bad_input():
    model, geometry, q = box_on_plane()
    with pytest.raises(InvalidInputError, match="out of range"):
        ContactSimulator(model, geometry, [(0, 5)])
    with pytest.raises(InvalidTypeError, match=r"pinocchio\.Model"):
        ContactSimulator("box", geometry, [(0, 1)])
    with pytest.raises(InvalidTypeError, match="GeometryModel"):
        ContactSimulator(model, None, [(0, 1)])
    for pair in [("a", "b"), (0, True), (0,), 3]:
        with pytest.raises(InvalidInputError, match="two geometry indices"):
            ContactSimulator(model, geometry, [pair])
    with pytest.raises(InvalidInputError, match="stiffness"):
        ContactSimulator(model, geometry, [(0, 1)], stiffness=[1.0, 2.0])
    with pytest.raises(InvalidInputError, match="solver"):
        ContactSimulator(model, geometry, [(0, 1)], solver="lcp")
    with pytest.raises(InvalidInputError, match="dt"):
        ContactSimulator(model, geometry, [(0, 1)], dt=-1.0)
    with pytest.raises(InvalidInputError, match="max_iterations"):
        ContactSimulator(model, geometry, [(0, 1)], max_iterations=True)
    sim = ContactSimulator(model, geometry, [(0, 1)], max_iterations=1, tol=1e-14)
    with pytest.raises(SimulationError, match="did not converge") as err:
        run(sim, q, np.zeros(6), 3)
    assert set(err.value.residuals) == {"primal", "dual", "complementarity"}
    assert err.value.residuals["primal"] > 0 or err.value.residuals["dual"] > 0


@pytest.mark.parametrize("ratio", [0.5, 1.1, 1.6])
def test_the_incline_agrees_with_mujoco_elliptic_cones(ratio):
    """A second simulator: MuJoCo (elliptic cones, near-hard contacts with impratio 100) on the
    same block and slope. MuJoCo's contacts are soft: it creeps where ours sticks exactly, and
    slides within a few percent of g (sin - mu cos) t."""
    mujoco = pytest.importorskip("mujoco")
    mu, dt, steps = 0.3, 1e-3, 300
    theta = np.arctan(ratio * mu)
    gravity = G * np.array([np.sin(theta), 0.0, -np.cos(theta)])
    xml = f"""<mujoco><option timestep="{dt}" cone="elliptic" impratio="100"
        gravity="{gravity[0]} {gravity[1]} {gravity[2]}"/><worldbody>
        <geom type="plane" size="5 5 0.1" friction="{mu} 0 0" condim="3"/>
        <body pos="0 0 0.025"><freejoint/>
        <geom type="box" size="0.1 0.05 0.025" mass="1.3" friction="{mu} 0 0" condim="3"/>
        </body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    for _ in range(steps):
        mujoco.mj_step(m, d)
    model, geometry, q = box_on_plane(mass=1.3, tilt=theta)
    _, v, _ = run(ContactSimulator(model, geometry, [(0, 1)], mu=mu, dt=dt), q, np.zeros(6), steps)
    closed_form = max(0.0, G * (np.sin(theta) - mu * np.cos(theta))) * steps * dt
    assert v[0] == pytest.approx(closed_form, abs=1e-7)
    assert d.qvel[0] == pytest.approx(v[0], rel=0.03, abs=1e-4)


def test_a_force_at_the_centre_of_mass_accelerates_a_free_body_without_turning_it():
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "body")
    lever = np.array([0.03, -0.02, 0.01])  # the centre of mass off the joint origin
    inertia = pin.Inertia(2.0, lever, np.diag([0.01, 0.02, 0.03]))
    model.appendBodyToJoint(joint, inertia, pin.SE3.Identity())
    model.gravity = pin.Motion.Zero()
    sim = ContactSimulator(model, pin.GeometryModel(), [], dt=1e-3)
    q = pin.neutral(model)
    q[3:7] = pin.Quaternion(pin.AngleAxis(0.7, np.array([1.0, 2.0, 3.0]) / np.sqrt(14))).coeffs()
    v, force = np.zeros(6), np.array([1.0, -2.0, 0.5])
    q_body, v_body = q.copy(), v.copy()
    for _ in range(100):
        sim.detect(q)  # kinematics at q, as generalized_force reads it
        pin.computeJointJacobians(model, sim.data, q)
        step = sim.step(q, v, tau_ext=sim.generalized_force(joint, force))
        q, v = step.q, step.v
        # The same force given to the step itself, which uses its own kinematics at q.
        step = sim.step(q_body, v_body, body_forces=[(joint, force)])
        q_body, v_body = step.q, step.v
    np.testing.assert_array_equal(q_body, q)
    np.testing.assert_array_equal(v_body, v)
    R = pin.XYZQUATToSE3(q).rotation
    np.testing.assert_allclose(R @ (v[:3] + np.cross(v[3:], lever)), force / 2.0 * 0.1, atol=1e-12)
    np.testing.assert_allclose(v[3:], 0.0, atol=1e-12)


def sphere_on_plane(mass=0.5, radius=0.04):
    """A free sphere resting on the plane z = 0 under gravity: one contact point."""
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "ball")
    model.appendBodyToJoint(joint, pin.Inertia.FromSphere(mass, radius), pin.SE3.Identity())
    model.gravity = pin.Motion(np.array([0.0, 0.0, -G]), np.zeros(3))
    geometry = pin.GeometryModel()
    plane = coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)
    geometry.addGeometryObject(pin.GeometryObject("ground", 0, pin.SE3.Identity(), plane))
    geometry.addGeometryObject(
        pin.GeometryObject("ball", joint, pin.SE3.Identity(), coal.Sphere(radius))
    )
    q = pin.neutral(model)
    q[2] = radius
    return model, geometry, q


@pytest.mark.parametrize("mu", [0.3, 0.8])
@pytest.mark.parametrize("ratio", [0.5, 0.9, 1.2, 2.0])
def test_a_sphere_on_a_plane_spins_iff_the_torque_passes_torsion_mu_times_its_weight(mu, ratio):
    """Torsion (soft finger, MLS 5.7): one contact point resists a torque about its normal up to
    torsion_mu f_n; above it the sphere spins up at (tau - torsion_mu m g) / I_zz. Without
    torsion it spins at tau / I_zz."""
    mass, radius, torsion, dt, steps = 0.5, 0.04, 0.02, 1e-3, 200
    model, geometry, q0 = sphere_on_plane(mass, radius)
    inertia = 0.4 * mass * radius**2
    tau = ratio * torsion * mass * G
    sim = ContactSimulator(model, geometry, [(0, 1)], mu=mu, torsion_mu=torsion, dt=dt, tol=1e-10)
    q, v = q0.copy(), np.zeros(6)
    wrench = np.array([0.0, 0.0, 0.0, 0.0, 0.0, tau])
    for _ in range(steps):
        step = sim.step(q, v, tau_ext=wrench)
        q, v = step.q, step.v
    assert len(step.contacts) == 1
    spin = max(0.0, tau - torsion * mass * G) / inertia * steps * dt
    assert v[5] == pytest.approx(spin, abs=1e-6)
    assert np.allclose(v[:5], 0.0, atol=1e-7)
    assert (step.impulses.sum(axis=0) / dt)[2] == pytest.approx(mass * G, rel=1e-6)

    points = ContactSimulator(model, geometry, [(0, 1)], mu=mu, dt=dt, tol=1e-10)
    q, v = q0.copy(), np.zeros(6)
    for _ in range(20):
        step = points.step(q, v, tau_ext=wrench)
        q, v = step.q, step.v
    assert v[5] == pytest.approx(tau / inertia * 20 * dt, rel=1e-6)


def test_torsion_leaves_a_sliding_push_and_rolling_alone():
    """A horizontal force through the centre of a sphere on a plane: it slides or rolls the same
    with and without torsion (the two points share the normal row, so no rolling resistance)."""
    mass, radius, dt = 0.5, 0.04, 1e-3
    model, geometry, q0 = sphere_on_plane(mass, radius)
    runs = []
    for torsion in (0.0, 0.02):
        sim = ContactSimulator(model, geometry, [(0, 1)], mu=0.3, torsion_mu=torsion, dt=dt)
        q, v = q0.copy(), np.zeros(6)
        for _ in range(100):
            step = sim.step(q, v, body_forces=[(1, np.array([3.0, 0.0, 0.0]))])
            q, v = step.q, step.v
        runs.append((q, v))
    np.testing.assert_allclose(runs[1][0], runs[0][0], atol=1e-7)
    np.testing.assert_allclose(runs[1][1], runs[0][1], atol=1e-6)
    assert runs[0][1][0] > 0.0 and abs(runs[0][1][4]) > 0.0  # it moved and rolled


def test_torsion_needs_friction():
    model, geometry, _ = sphere_on_plane()
    with pytest.raises(InvalidInputError, match="needs mu > 0"):
        ContactSimulator(model, geometry, [(0, 1)], mu=0.0, torsion_mu=0.02)
    with pytest.raises(InvalidInputError, match="torsion_mu"):
        ContactSimulator(model, geometry, [(0, 1)], mu=0.5, torsion_mu=-1.0)
