"""The hold test: DexGraspBench's numbers from its source, physics with closed forms, two engines."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import pingrasp as pg
from pingrasp.dynamics import _mujoco
from pingrasp.errors import InvalidInputError, PingraspError, UnknownOptionError

from .grasps import dexgraspbench_qpos

PEER = json.loads((Path(__file__).parent / "data/peers/dexgraspbench_protocol.json").read_text())
ENGINES = ("pinocchio", "mujoco")
#: Shorter phases for the suite: the pinch slides 5 cm within 0.2 s when it fails.
SHORT = pg.HoldSettings(approach_duration=0.2, approach_points=5, push_duration=0.4)
#: The pinches push up to 10 N: a 0.5 kg box keeps each step's travel within the contact margin.
PINCH = SHORT.replace(object_mass=0.5)


def test_the_defaults_are_dexgraspbench_numbers_read_from_its_files():
    numbers, settings = PEER["numbers"], pg.HoldSettings()
    for name in ("object_mass", "mu", "torsion_mu", "max_penetration", "max_translation"):
        assert getattr(settings, name) == numbers[name], PEER["lines"][name]
    for name in ("max_rotation", "push", "dt", "stiffness", "damping", "approach_points"):
        assert getattr(settings, name) == numbers[name], PEER["lines"][name]
    assert settings.check_interval == pytest.approx(numbers["check_steps"] * numbers["dt"])
    assert settings.push_duration == pytest.approx(
        numbers["checks"] * numbers["check_steps"] * numbers["dt"]
    )
    assert settings.approach_duration == pytest.approx(
        numbers["approach_points"] * numbers["approach_steps"] * numbers["dt"]
    )
    assert PEER["gravity_disabled"] and PEER["each_push_restarts_from_the_pregrasp"]
    assert (_mujoco.IMPRATIO, _mujoco.NOSLIP_ITERATIONS, _mujoco.CONDIM) == (
        numbers["impratio"],
        numbers["noslip_iterations"],
        numbers["condim"],
    )


@pytest.fixture(scope="module")
def pinch():
    """The parallel jaw on the box: two flat pads, each pressing with the measured force N."""
    scene = pg.load_scene("box", hand="parallel_jaw", free_object=True)
    grasp = scene.close_hand()
    pads = {}
    for engine in ENGINES:
        result = pg.simulate_hold(scene, grasp, engine=engine, settings=SHORT.replace(push=0.0))
        phase = result.phases[0]
        assert result.held and phase.translation.max() < 1e-4
        pads[engine] = phase.normal_force[phase.load_start - 1] / 2.0  # the two pads share it
    return scene, grasp, pads


def test_the_squeeze_presses_each_pad_with_stiffness_times_depth(pinch):
    """The jaws' targets sit SQUEEZE_DEPTH past the grasp, which close_hand stops a gap (at most
    tol/2) short of the box: a rigid contact (Pinocchio) presses with k (depth - gap); MuJoCo's soft
    contact gives a little of that depth back as penetration."""
    scene, grasp, pads = pinch
    k = pg.HoldSettings().prismatic_stiffness
    gap = min(scene.at(grasp.q).link_distances.values())
    assert 0.0 <= gap <= 0.5 * pg.CONTACT_TOL
    expected = k * (pg.SQUEEZE_DEPTH - gap)
    assert pads["pinocchio"] == pytest.approx(expected, rel=1e-3)
    assert 0.85 * expected < pads["mujoco"] < expected


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("mu", [0.2, 0.4, 0.8])
@pytest.mark.parametrize("ratio", [0.7, 1.4])
def test_a_pinched_box_holds_a_push_along_the_pads_iff_two_mu_n_exceed_it(pinch, engine, mu, ratio):
    """Coulomb: the pads carry a push F along them iff F <= 2 mu N (the box does not turn: the
    push is at its centre of mass, between symmetric pads)."""
    scene, grasp, pads = pinch
    force = ratio * 2.0 * mu * pads[engine]
    settings = PINCH.replace(mu=mu, push=force / PINCH.object_mass)
    result = pg.simulate_hold(scene, grasp, engine=engine, settings=settings)
    assert result.held == (ratio < 1.0), result.reason
    if not result.held:  # it failed along the pads (x first), never across them (y)
        assert result.phases[-1].name == "-x" and "moved" in result.reason
        assert [p.name for p in result.phases] == ["-x"]


@pytest.mark.parametrize("engine", ENGINES)
def test_a_frictionless_sphere_is_not_held(engine):
    scene = pg.load_scene("sphere", free_object=True)
    grasp = scene.close_hand()
    result = pg.simulate_hold(scene, grasp, engine=engine, settings=SHORT.replace(mu=0.0))
    assert not result.held and result.max_translation >= SHORT.max_translation
    with_friction = pg.simulate_hold(scene, grasp, engine=engine, settings=SHORT)
    assert with_friction.held, with_friction.reason


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("ratio", [0.7, 1.4])
def test_verdicts_do_not_change_when_dt_is_halved(pinch, engine, ratio):
    scene, grasp, pads = pinch
    settings = PINCH.replace(push=ratio * 2.0 * 0.6 * pads[engine] / PINCH.object_mass)
    if ratio < 1.0:  # a pinch that holds stays put: a short push shows it
        settings = settings.replace(push_duration=0.2)
    coarse = pg.simulate_hold(scene, grasp, engine=engine, settings=settings)
    fine = pg.simulate_hold(scene, grasp, engine=engine, settings=settings.replace(dt=0.002))
    assert coarse.held == fine.held == (ratio < 1.0)


def test_without_gravity_or_push_both_protocols_run_the_same_phase():
    scene = pg.load_scene("box", free_object=True)
    grasp = scene.close_hand()
    calm = SHORT.replace(push=0.0, gravity=0.0)
    field = pg.simulate_hold(scene, grasp, engine="mujoco", settings=calm)
    gravity = pg.simulate_hold(scene, grasp, engine="mujoco", protocol="gravity", settings=calm)
    assert field.held and gravity.held
    assert len(field.phases) == 6 and len(gravity.phases) == 1
    np.testing.assert_array_equal(field.phases[0].object_poses, gravity.phases[0].object_poses)


@pytest.mark.parametrize("engine", ENGINES)
def test_in_gravity_a_box_pinched_below_the_friction_limit_slides_onto_the_palm(pinch, engine):
    """The case DexGraspBench's protocol cannot see: 2 mu N < m g, and the box slides 25 mm down
    the pads onto the palm, where it rests (0.025 m is less than the 5 cm threshold)."""
    scene, grasp, pads = pinch
    threshold = 2.0 * SHORT.mu * pads[engine] / SHORT.gravity  # the mass 2 mu N / g
    for ratio in (0.7, 1.4):
        settings = SHORT.replace(object_mass=ratio * threshold, push=0.0)
        result = pg.simulate_hold(
            scene, grasp, protocol="gravity", engine=engine, settings=settings
        )
        assert result.held == (ratio < 1.0), result.reason
        if ratio > 1.0:
            assert "slid onto the palm" in result.reason
            assert result.max_translation < SHORT.max_translation


def test_at_the_end_of_the_gravity_phase_the_contacts_carry_the_weight():
    scene = pg.load_scene("box", free_object=True)
    grasp = scene.close_hand()
    result = pg.simulate_hold(
        scene, grasp, protocol="gravity", settings=SHORT.replace(push=0.0, push_duration=0.8)
    )
    phase = result.phases[0]
    mass, g = result.mass, SHORT.gravity
    weight = scene.object_placement(grasp.q).rotation @ np.array([0.0, 0.0, -mass * g])
    np.testing.assert_allclose(phase.forces[-1].sum(axis=0), -weight, atol=0.01 * mass * g)
    com = pin.XYZQUATToSE3(phase.object_poses[-1]).act(scene.object_inertia.lever)
    moment = np.cross(phase.points[-1] - com, phase.forces[-1]).sum(axis=0)
    assert np.linalg.norm(moment) < 0.01 * mass * g * scene.object_radius


def test_pushes_and_gravity_follow_the_world_not_the_hand():
    """Turn the object (and the hand with it) by 90 degrees about x in the world: the push that
    was along the world's y is now along the hand's z."""
    scene = pg.load_scene("box", hand="parallel_jaw", free_object=True)
    grasp = scene.close_hand()
    turn = pin.AngleAxis(np.pi / 2, np.array([1.0, 0.0, 0.0])).matrix()
    settings = SHORT.replace(push=20.0)
    plain = pg.simulate_hold(scene, grasp, engine="mujoco", settings=settings, stop_early=False)
    turned = pg.simulate_hold(
        scene, grasp, engine="mujoco", settings=settings, object_rotation=turn, stop_early=False
    )
    for a, b in zip(plain.phases, turned.phases, strict=True):
        np.testing.assert_allclose(turn.T @ a.direction, b.direction, atol=1e-12)


def test_a_pregrasp_deep_in_the_object_fails_before_any_step():
    scene = pg.load_scene("box", hand="parallel_jaw", free_object=True)
    grasp = scene.close_hand()
    deep = dataclasses.replace(grasp, pregrasp_q=grasp.squeeze_q + np.r_[0.01, 0.01, np.zeros(7)])
    result = pg.simulate_hold(scene, deep, settings=SHORT.replace(max_penetration=0.005))
    assert not result.held and result.phases == () and result.steps == 0
    assert result.pregrasp_penetration > 0.005 and "pregrasp penetrates" in result.reason


def test_the_stages_open_and_press_by_the_set_distances():
    """Prismatic jaws move exactly along their normals: the pregrasp opens PREGRASP_DISTANCE and
    the squeeze presses SQUEEZE_DEPTH, as coal measures them."""
    scene = pg.load_scene("box", hand="parallel_jaw", free_object=True)
    grasp = scene.close_hand()
    at = {
        name: scene.at(q).link_distances
        for name, q in (("grasp", grasp.q), ("pre", grasp.pregrasp_q), ("squeeze", grasp.squeeze_q))
    }
    for link, d in at["grasp"].items():
        assert at["pre"][link] == pytest.approx(d + pg.PREGRASP_DISTANCE, abs=1e-9)
        assert at["squeeze"][link] == pytest.approx(d - pg.SQUEEZE_DEPTH, abs=1e-9)
    # Revolute fingers: to first order, every touching link clears at least the distance.
    scene = pg.load_scene("box", free_object=True)
    grasp = scene.close_hand()
    pre = scene.at(grasp.pregrasp_q).link_distances
    touching = [c for c in set(grasp.scene_contacts.links)]
    assert touching
    for name, distance in pre.items():
        if any(name.startswith(t) for t in touching):
            assert distance > 0.5 * pg.PREGRASP_DISTANCE
    same = scene.grasp_stages(grasp.q)
    np.testing.assert_allclose(same[1], grasp.squeeze_q, atol=1e-12)


def test_a_planned_grasp_is_simulated_directly():
    scene = pg.load_scene("box", free_object=True)
    plan = pg.plan_grasps(scene, n_samples=16, refine=0, seed=1)
    assert plan.grasps
    best = plan.grasps[0]
    assert best.pregrasp_q.shape == best.squeeze_q.shape == best.q.shape
    as_planned = pg.simulate_hold(scene, best, engine="mujoco", settings=SHORT)
    as_q = pg.simulate_hold(scene, best.scene_q, engine="mujoco", settings=SHORT)
    assert as_planned.held == as_q.held
    np.testing.assert_allclose(
        as_planned.phases[0].object_poses, as_q.phases[0].object_poses, atol=1e-9
    )


def test_the_engines_agree_on_the_shipped_grasps():
    for hand, name in (("three_finger", "box"), ("parallel_jaw", "sphere")):
        scene = pg.load_scene(name, hand=hand, free_object=True)
        grasp = scene.close_hand()
        results = [
            pg.simulate_hold(scene, grasp, engine=e, settings=SHORT, stop_early=False)
            for e in ENGINES
        ]
        assert results[0].held == results[1].held
        for a, b in zip(results[0].phases, results[1].phases, strict=True):
            assert abs(a.translation[-1] - b.translation[-1]) < 0.005


def _engine(name, scene, settings):
    from pingrasp.dynamics.hold import _make_engine

    return _make_engine(name, scene, settings)


@pytest.mark.parametrize("engine", ENGINES)
def test_a_moving_palm_leaves_a_free_object_where_the_world_has_it(engine):
    """Far from the hand, the object flies as in empty space: its pose in the grasp's palm frame
    (the world) is the same whether or not the palm moves (a kinematic palm keeps the object's
    world pose and velocity: the velocity's frame is the one the engine must get right)."""
    scene = pg.load_scene("sphere", free_object=True)
    q = scene.neutral()
    q[-7:-4] += 0.5 * scene.hand.approach  # half a metre in front of the open hand
    rng = np.random.default_rng(4)
    palms = [pin.SE3.Identity()] + [
        pin.SE3(pin.exp3(0.3 * rng.normal(size=3)), 0.05 * rng.normal(size=3)) for _ in range(4)
    ]
    runs = []
    for moving in (False, True):
        sim = _engine(engine, scene, SHORT)
        sim.reset(q, palms[0] if moving else None)
        push = np.array([0.3, -0.2, 0.5])
        sim.advance(q, 5, push, np.zeros(3))  # a velocity and a spin to carry through
        for palm in palms[1:]:
            if moving:
                sim.move_palm(palm)
            sim.advance(q, 5, None, np.zeros(3))
        runs.append(np.array(sim.trace().poses))
    np.testing.assert_allclose(runs[1][:, :3], runs[0][:, :3], atol=1e-9)
    same_sign = np.sign(runs[1][:, 6:7] * runs[0][:, 6:7])
    np.testing.assert_allclose(same_sign * runs[1][:, 3:], runs[0][:, 3:], atol=1e-9)
    assert np.linalg.norm(runs[0][-1, :3] - runs[0][0, :3]) > 1e-4  # it did fly


def test_a_grasp_whose_palm_moves_is_simulated_from_the_pregrasp_s_palm():
    """A grasp read from DexGraspBench's format whose pregrasp palm is backed off 3 cm: the
    pregrasp's penetration is the one at that palm (coal, independently), and the run ends at
    the grasp's palm (the object where the grasp has it, relative to the palm)."""
    scene = pg.load_scene("box", hand="parallel_jaw", free_object=True)
    grasp = scene.close_hand()
    wMo = pin.SE3.Identity()
    oMw = scene.object_placement(grasp.q).inverse()
    back = pin.SE3(np.eye(3), -0.03 * scene.hand.approach)  # the palm 3 cm back, its frame

    qpos = dexgraspbench_qpos
    planned = pg.grasp_from_qpos(
        scene,
        [0, 0, 0, 1, 0, 0, 0],
        qpos(wMo * oMw * back, grasp.pregrasp_q),
        qpos(wMo * oMw, grasp.q),
        qpos(wMo * oMw, grasp.squeeze_q),
    )
    assert planned.pregrasp_palm_pose is not None and planned.squeeze_palm_pose is None
    assert planned.parameters["palm_offsets"]["pregrasp_qpos"][0] == pytest.approx(0.03)
    result = pg.simulate_hold(scene, planned, engine="mujoco", settings=SHORT.replace(push=0.0))
    pre = grasp.pregrasp_q.copy()
    pre[-7:] = pin.SE3ToXYZQUAT((oMw * back).inverse())
    state = scene.at(pre)
    expected = max(0.0, -min(r.min_distance for r in state.geometry_data.distanceResults))
    assert result.pregrasp_penetration == pytest.approx(expected, abs=2e-4)
    still = pg.simulate_hold(scene, grasp, engine="mujoco", settings=SHORT.replace(push=0.0))
    end, end_still = result.phases[0].object_poses[-1], still.phases[0].object_poses[-1]
    assert result.held and still.held
    np.testing.assert_allclose(end[:3], end_still[:3], atol=2e-3)


def l_prism(path: Path) -> Path:
    """An L-shaped prism (a non-convex mesh) 4 x 4 x 2 cm."""
    outline = [(0, 0), (4, 0), (4, 1), (1, 1), (1, 4), (0, 4)]
    vertices = [(x / 100, y / 100, z) for z in (-0.01, 0.01) for x, y in outline]
    faces = [(1, k + 2, k + 1) for k in range(1, 5)]  # bottom (a fan from vertex 1), down
    faces += [(7, 7 + k, 8 + k) for k in range(1, 5)]  # top, up
    for k in range(6):
        a, b = k + 1, (k + 1) % 6 + 1
        faces += [(a, b, b + 6), (a, b + 6, a + 6)]
    lines = [f"v {x} {y} {z}" for x, y, z in vertices] + [f"f {a} {b} {c}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_mujoco_refuses_a_non_convex_mesh_it_would_replace_by_its_hull(tmp_path):
    scene = pg.load_scene(l_prism(tmp_path / "l.obj"), free_object=True)
    with pytest.raises(InvalidInputError, match="convex=True"):
        pg.simulate_hold(scene, scene.neutral(), engine="mujoco")


def test_a_missing_mujoco_is_named(monkeypatch, pinch):
    scene, grasp, _ = pinch
    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(InvalidInputError, match=r"pingrasp\[mujoco\]"):
        pg.simulate_hold(scene, grasp, engine="mujoco")


@pytest.mark.parametrize(
    ("options", "error"),
    [
        ({"mu": True}, "friction"),
        ({"mu": -0.1}, "friction"),
        ({"dt": float("inf")}, "NaN or infinite"),
        ({"object_mass": 0.0}, "object_mass must be > 0"),
        ({"max_rotation": -5}, "max_rotation must be > 0"),
        ({"stiffness": 0.0}, "stiffness must be > 0"),
        ({"solver": "lcp"}, "'admm' or 'pgs'"),
        ({"approach_points": 2.5}, "approach_points must be an integer"),
        ({"dt": 0.5}, "longer than"),
        ({"push_duration": "1"}, "real number"),
        ({"push": 500.0}, "contacts would be found too late"),
    ],
)
def test_bad_settings_are_refused_with_a_clear_error(options, error):
    with pytest.raises(PingraspError, match=error):
        pg.HoldSettings(**options)


def test_simulate_hold_refuses_what_it_cannot_simulate(pinch):
    scene, grasp, _ = pinch
    with pytest.raises(InvalidInputError, match="free object"):
        fixed = pg.load_scene("box")
        pg.simulate_hold(fixed, fixed.close_hand())
    with pytest.raises(InvalidInputError, match="does not touch"):
        pg.simulate_hold(scene, scene.neutral())
    with pytest.raises(InvalidInputError, match="protocol must be one of"):
        pg.simulate_hold(scene, grasp, protocol="lift")
    with pytest.raises(InvalidInputError, match="engine must be one of"):
        pg.simulate_hold(scene, grasp, engine="bullet")
    with pytest.raises(pg.InvalidTypeError, match="HoldSettings"):
        pg.simulate_hold(scene, grasp, settings={"mu": 0.3})
    with pytest.raises(InvalidInputError, match="rotation matrix"):
        pg.simulate_hold(scene, grasp, object_rotation=2 * np.eye(3))
    with pytest.raises(UnknownOptionError, match="did you mean 'mu'"):
        pg.HoldSettings().replace(muu=0.3)
    with pytest.raises(InvalidInputError, match="shape"):
        pg.simulate_hold(scene, np.zeros(3))
    with pytest.raises(pg.InvalidTypeError, match="pingrasp Scene"):
        pg.simulate_hold("box", grasp)
    with pytest.raises(pg.SimulationError, match="did not converge") as err:
        pg.simulate_hold(scene, grasp, settings=SHORT.replace(max_iterations=1, tol=1e-14))
    assert err.value.residuals


def test_a_palm_inside_a_mesh_object_is_seen_and_refused_as_mujoco_refuses_it():
    """The Panda's palm is a mesh; coal's distance between two meshes is 0 wherever they
    overlap, so a pregrasp with the palm 1.5-2.6 cm inside the bottle counted as clear (and
    'held') where DexGraspBench's MuJoCo refuses it. Its hull (as MuJoCo collides) is seen."""
    from scipy.spatial import ConvexHull

    from pingrasp.scene._shapes import mesh_data
    from tests.test_planning import winding_number

    record = json.loads((Path(__file__).parent / "data/peers/dexgraspbench_hold.json").read_text())
    entries = [
        e
        for e in record["grasps"]
        if e["hand"] == "panda_gripper" and e["object"] == "bottle" and e["delta_pos"] >= 100
    ]
    assert len(entries) >= 3  # DexGraspBench's mark of a pregrasp deeper than max_pene
    scene = pg.load_scene("bottle", hand="panda_gripper", free_object=True)
    palm = next(g for g in scene.collision_model.geometryObjects if g.parentJoint == 0)
    assert isinstance(palm.geometry, pin.coal.ConvexBase)
    vertices, faces = mesh_data(scene.object_shape)
    engine = pg.dynamics._engine.PinocchioEngine(scene, pg.HoldSettings())
    rng = np.random.default_rng(3)
    for entry in entries[:3]:
        stages = (entry[k] for k in ("pregrasp_qpos", "grasp_qpos", "squeeze_qpos"))
        grasp = pg.grasp_from_qpos(scene, entry["obj_pose"], *stages)
        pregrasp = pg.dynamics.hold.grasp_configurations(scene, grasp)[0]
        state = scene.at(pregrasp)
        # Independent of coal: the palm hull's corners in the bottle mesh's frame, and points on
        # its faces inside the mesh (winding number): the two overlap.
        oMg = state.geometry_data.oMg
        gMp = oMg[scene.object_geometry_id].actInv(
            oMg[scene.collision_model.getGeometryId(palm.name)]
        )
        corners = np.array(mesh_data(palm.geometry)[0]) @ gMp.rotation.T + gMp.translation
        triangles = corners[ConvexHull(corners).simplices]  # (t, 3, 3)
        weights = rng.dirichlet(np.ones(3), size=(len(triangles), 40))  # (t, 40, 3)
        surface = np.einsum("tsk,tkd->tsd", weights, triangles).reshape(-1, 3)
        assert (winding_number(surface, vertices[faces]) > 0.5).sum() >= 5
        assert scene.open_gap(pregrasp) < -1e-3
        depth = engine.penetration(pregrasp)
        assert depth > pg.HoldSettings().max_penetration
        result = pg.simulate_hold(scene, grasp)
        assert not result.held and "penetrates" in result.reason
        if importlib.util.find_spec("mujoco") is not None:
            mujoco_depth = _mujoco.MujocoEngine(scene, pg.HoldSettings()).penetration(pregrasp)
            assert mujoco_depth == pytest.approx(depth, abs=2e-4)
