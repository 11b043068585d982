"""Grasp synthesis: samplers, the planner, and the plan command.

Second methods: the sphere's and box's surfaces in closed form, the antipodal rule re-derived here
with arccos, force_closure on the planned contacts, and `pingrasp score` on the written file.
"""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

import pingrasp as pg
from pingrasp.cli import main
from pingrasp.planning.planner import MAX_PENETRATION, plan_grasps, random_grasps
from pingrasp.planning.sampling import antipodal, sample_contacts, surface_samples

SPHERE_RADIUS = 0.04
BOX_HALF = np.array([0.05, 0.025, 0.02])


@pytest.fixture(scope="module")
def plan():
    return plan_grasps("sphere", n_samples=40, refine=40, seed=3)


def test_surface_samples_lie_on_the_surface_with_inward_normals():
    points, normals = surface_samples("sphere", 500, seed=1)
    np.testing.assert_allclose(np.linalg.norm(points, axis=1), SPHERE_RADIUS, atol=1e-12)
    np.testing.assert_allclose(normals, -points / SPHERE_RADIUS, atol=1e-12)
    points, normals = surface_samples("box", 500, seed=1)
    on_face = np.isclose(np.abs(points), BOX_HALF, atol=1e-12)
    assert on_face.any(axis=1).all() and (np.abs(points) <= BOX_HALF + 1e-12).all()
    axis = np.argmax(np.abs(normals), axis=1)
    np.testing.assert_allclose(
        np.sign(points[np.arange(500), axis]), -normals[np.arange(500), axis]
    )


@pytest.mark.parametrize("obj", ["box", "cylinder", "sphere", "bottle"])
def test_antipodal_pairs_satisfy_the_rule_exactly(obj):
    mu = 0.4
    points, normals = sample_contacts(obj, 2, 200, mu=mu, seed=0)
    assert len(points) > 20
    d = points[:, 1] - points[:, 0]
    unit = d / np.linalg.norm(d, axis=1, keepdims=True)
    angle_1 = np.arccos(np.clip(np.einsum("bi,bi->b", unit, normals[:, 0]), -1, 1))
    angle_2 = np.arccos(np.clip(np.einsum("bi,bi->b", -unit, normals[:, 1]), -1, 1))
    assert (angle_1 <= np.arctan(mu) + 1e-12).all() and (angle_2 <= np.arctan(mu) + 1e-12).all()
    # Soft fingers on a pair strictly inside the cones are force closure for the true cones
    # (MLS Prop. 5.7), decided exactly (inner and outer pyramids).
    inside = np.flatnonzero(np.maximum(angle_1, angle_2) < np.arctan(mu) - 1e-2)[:15]
    assert len(inside) >= 5
    for b in inside:
        contacts = [
            pg.Contact.from_point_normal(points[b, i], normals[b, i], "soft_finger", mu, 0.005)
            for i in (0, 1)
        ]
        assert pg.force_closure(contacts, cone="exact").is_force_closure
    # And the rule refuses what it should: the same pairs with one normal flipped.
    assert not antipodal(points, normals * np.array([1.0, -1.0])[None, :, None], mu).any()


def test_three_contact_sets_are_force_closure():
    points, normals = sample_contacts("cylinder", 3, 30, mu=0.5, seed=2)
    assert len(points) == 30
    for p, n in zip(points, normals, strict=True):
        contacts = [
            pg.Contact.from_point_normal(a, b, "point_friction", 0.5)
            for a, b in zip(p, n, strict=True)
        ]
        assert pg.force_closure(contacts).is_force_closure


def test_planned_grasps_are_on_the_surface_and_rescore(plan):
    assert len(plan.grasps) >= 10 and plan.closed > 0
    scene = pg.load_scene("sphere", free_object=True)  # the scene plan_grasps("sphere") loads
    epsilons = [g.epsilon for g in plan.grasps]
    assert epsilons == sorted(epsilons, reverse=True)
    for grasp in plan.grasps:
        assert grasp.is_force_closure and grasp.penetration <= MAX_PENETRATION
        for contact in grasp.contacts:
            assert abs(np.linalg.norm(contact.point) - SPHERE_RADIUS) < 1e-4
        rebuilt = [
            pg.Contact.from_point_normal(c.point, c.normal, "point_friction", 0.5)
            for c in grasp.contacts
        ]
        again = pg.force_closure(rebuilt)
        assert again.is_force_closure
        eps = pg.ferrari_canny(rebuilt, torque_scale=grasp.torque_scale).epsilon
        assert eps == pytest.approx(grasp.epsilon, rel=1e-9)
        assert grasp.holding is not None and grasp.holding.feasible
        # The scene's configuration at the grasp puts the object where its contacts say.
        found = scene.contacts(grasp.scene_q, mu=0.5)
        np.testing.assert_allclose(
            np.array([c.point for c in found.contacts]),
            np.array([c.point for c in grasp.contacts]),
            atol=1e-9,
        )
    # The torque scale is the object's: 1 / its bounding sphere's radius about the origin.
    assert plan.grasps[0].torque_scale == pytest.approx(1.0 / (SPHERE_RADIUS * np.sqrt(3)))


def test_the_same_seed_gives_the_same_plan(plan):
    again = plan_grasps("sphere", n_samples=40, refine=40, seed=3)
    assert [g.epsilon for g in again.grasps] == [g.epsilon for g in plan.grasps]
    assert all(
        a.palm_pose.isApprox(b.palm_pose) for a, b in zip(again.grasps, plan.grasps, strict=True)
    )
    other = plan_grasps("sphere", n_samples=40, refine=0, seed=4)
    assert [g.epsilon for g in other.grasps] != [g.epsilon for g in plan.grasps]


def test_bad_input_and_impossible_objects(tmp_path):
    with pytest.raises(pg.ModelError, match="unknown hand"):
        plan_grasps("sphere", hand="octopus")
    for kwargs in ({"n_samples": 0}, {"time_budget": 0.0}, {"metric": "beauty"}, {"n_samples": -5}):
        with pytest.raises(pg.InvalidInputError):
            plan_grasps("sphere", **kwargs)
    with pytest.raises(pg.InvalidInputError, match="free object"):
        plan_grasps(pg.load_scene("sphere"))
    # A sphere of 1 m radius: the open hand is always inside or against it, nothing can be grasped.
    big = tmp_path / "big.urdf"
    big.write_text(
        '<robot name="big"><link name="object"><inertial><mass value="10"/><inertia ixx="4" ixy="0" '
        'ixz="0" iyy="4" iyz="0" izz="4"/></inertial><collision><geometry><sphere radius="1.0"/>'
        "</geometry></collision></link></robot>"
    )
    scene = pg.load_scene(
        big, free_object=True, object_pose=pin.SE3(np.eye(3), np.array([0, 0, 1.2]))
    )
    empty = plan_grasps(scene, n_samples=20, refine=0, seed=0)
    assert empty.grasps == [] and "no force-closure grasp" in empty.reason


def test_a_scene_carries_its_hand_and_another_one_is_refused():
    scene = pg.load_scene("box", hand="parallel_jaw", free_object=True)
    with pytest.raises(pg.InvalidInputError, match="holds the 'parallel_jaw' hand"):
        plan_grasps(scene, hand="allegro", n_samples=2, refine=0)
    plan = plan_grasps(scene, hand="parallel_jaw", n_samples=2, refine=0)  # its own: fine
    assert plan.closed + plan.skipped == 2


def test_a_time_budget_stops_the_search_cleanly():
    plan = plan_grasps("box", n_samples=100_000, time_budget=0.5, seed=0)
    assert plan.stopped_by_budget and plan.closed + plan.skipped < 100_000


def test_plan_command_writes_a_grasp_file_that_score_reads_back(tmp_path, capsys):
    out = tmp_path / "plan.json"
    assert (
        main(["plan", "--object", "box", "-n", "30", "--top", "5", "--out", str(out), "--json"])
        == 0
    )
    summary = json.loads(capsys.readouterr().out)
    assert summary["grasps"] and summary["grasp_file"] == str(out)
    assert main(["score", str(out), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["id"] for r in rows] == [g["id"] for g in summary["grasps"]]
    assert all(r["force_closure"] for r in rows)
    for row, grasp in zip(rows, summary["grasps"], strict=True):
        assert row["epsilon"] == pytest.approx(grasp["epsilon"], rel=1e-9)
    assert main(["plan", "--object", "box", "-n", "0"]) == 2
    assert "-n must be >= 1" in capsys.readouterr().err


def test_random_grasps_close_the_hand_at_reproducible_random_poses():
    scene = pg.load_scene("sphere", free_object=True)
    first = random_grasps(scene, 6, seed=4)
    again = random_grasps(scene, 6, seed=4)
    assert 0 < len(first) <= 6 and len(first) == len(again)
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a.q, b.q)
    poses = {tuple(np.round(g.q[-7:], 9)) for g in first}
    assert len(poses) == len(first)  # each at its own object pose
    for g in first:  # a closed hand: every finger reports how it ended
        assert set(g.finger_status) == set(scene.hand.finger_names)
    with pytest.raises(pg.InvalidInputError):
        random_grasps(pg.load_scene("sphere"), 3)
    with pytest.raises(pg.InvalidInputError):
        random_grasps(scene, 0)


def test_no_approach_pose_is_wasted_and_each_is_backed_off_only_as_far_as_needed():
    scene = pg.load_scene("box", hand="allegro", free_object=True)
    plan = plan_grasps(scene, n_samples=12, refine=0, seed=3)
    assert plan.skipped == 0 and plan.closed == 12 and plan.skip_reasons == {}
    assert plan.backed_off > 0  # the Allegro's open hand touched the box at some poses
    # backed_off at a pose that touches: clear by the margin afterwards, not 0.2 mm before.
    axis = scene.hand.object_pose.translation / np.linalg.norm(scene.hand.object_pose.translation)
    q = scene.neutral()
    q[-7:-4] -= 0.03 * axis  # the box 3 cm nearer: through the Allegro's palm
    assert scene.open_gap(q) < 0.0
    cleared = scene.backed_off(q)
    gap = scene.open_gap(cleared)
    assert gap >= pg.scene.PLACEMENT_CLEARANCE - 1e-9
    moved = float(np.dot(cleared[-7:-4] - q[-7:-4], axis))
    np.testing.assert_allclose(cleared[-7:-4] - q[-7:-4], moved * axis, atol=1e-12)  # along it
    nearer = cleared.copy()
    nearer[-7:-4] -= 2e-4 * axis
    assert scene.open_gap(nearer) < pg.scene.PLACEMENT_CLEARANCE
    np.testing.assert_array_equal(scene.backed_off(cleared), cleared)  # clear: unchanged
    with pytest.raises(pg.InvalidInputError, match="non-zero"):
        scene.backed_off(q, axis=[0.0, 0.0, 0.0])
    with pytest.raises(pg.InvalidInputError, match="free object"):
        pg.load_scene("box").backed_off(pg.load_scene("box").neutral())


def test_the_plan_spends_its_budget_when_no_sample_is_force_closure():
    """The Panda gripper cannot hold the 80 mm sphere: refinement still runs, from the best
    graded candidates, and the plan uses every call it was given."""
    plan = plan_grasps("sphere", hand="panda_gripper", n_samples=4, refine=6, seed=0)
    assert plan.grasps == [] and plan.closed == 10 and plan.reason


def test_validate_runs_the_hold_test_and_ranks_held_grasps_first():
    pytest.importorskip("mujoco")
    scene = pg.load_scene("box", hand="three_finger", free_object=True)
    plan = plan_grasps(scene, n_samples=16, refine=0, seed=1, validate=3, validate_engine="mujoco")
    tested = [g for g in plan.grasps if g.held is not None]
    assert len(tested) + plan.validation_errors == min(3, len(plan.grasps)) and tested
    order = [{True: 0, None: 1, False: 2}[g.held] for g in plan.grasps]
    assert order == sorted(order)
    for g in tested:  # the verdict is the hold test's, run again here
        again = pg.simulate_hold(scene, g, engine="mujoco")
        assert again.held == g.held
        assert g.displacement == pytest.approx(again.max_translation, abs=1e-12)
    # A plan grid's tiles say which grasps held (and nothing for those not tested).
    from pingrasp.viz.viewer import _tile_label

    for rank, g in enumerate(plan.grasps):
        label = _tile_label(rank, g)
        assert label.startswith(f"#{rank + 1}  epsilon {g.epsilon:.4f} N")
        assert ("held: yes" in label) == (g.held is True)
        assert ("held: no" in label) == (g.held is False)
    with pytest.raises(pg.InvalidInputError, match="validate_engine"):
        plan_grasps(scene, n_samples=2, validate=1, validate_engine="bullet")


def l_prism() -> np.ndarray:
    """An L-shaped prism (arms 8 cm long and 3 cm wide, 3 cm thick) as one closed outward surface:
    a non-convex solid with no inner faces."""
    outline = np.array([[0, 0], [8, 0], [8, 3], [3, 3], [3, 8], [0, 8]], float) * 0.01 - 0.03
    fan = [(3, 4, 5), (3, 5, 0), (3, 0, 1), (3, 1, 2)]  # from the reflex corner
    low, high = -0.015, 0.015
    triangles = []
    for a, b, c in fan:
        triangles.append([[*outline[a], high], [*outline[b], high], [*outline[c], high]])
        triangles.append([[*outline[a], low], [*outline[c], low], [*outline[b], low]])
    for k in range(6):
        p, q = outline[k], outline[(k + 1) % 6]
        quad = [[*p, low], [*q, low], [*q, high], [*p, high]]
        triangles += [[quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]]
    return np.array(triangles)


def winding_number(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """The generalised winding number of a closed surface at each point (1 inside, 0 outside), by
    the solid angle of each triangle (Van Oosterom and Strackee)."""
    a = triangles[None, :, 0] - points[:, None]
    b = triangles[None, :, 1] - points[:, None]
    c = triangles[None, :, 2] - points[:, None]
    la, lb, lc = (np.linalg.norm(v, axis=2) for v in (a, b, c))
    det = np.einsum("ptk,ptk->pt", a, np.cross(b, c))
    dot = lambda u, v: np.einsum("ptk,ptk->pt", u, v)  # noqa: E731
    denominator = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la
    return (2.0 * np.arctan2(det, denominator)).sum(axis=1) / (4.0 * np.pi)


def surface_points(shape) -> np.ndarray:
    """Points on a link's collision shape, in its frame: a box's faces on a 7 x 7 grid, a sphere's
    and a cylinder's surface, a mesh's vertices and face centres."""
    import coal

    if isinstance(shape, coal.Box):
        g = np.linspace(-1.0, 1.0, 7)
        grid = np.array(np.meshgrid(g, g, g)).reshape(3, -1).T
        return grid[np.abs(grid).max(axis=1) == 1.0] * np.asarray(shape.halfSide)
    rng = np.random.default_rng(0)
    if isinstance(shape, coal.Sphere):
        d = rng.normal(size=(400, 3))
        return shape.radius * d / np.linalg.norm(d, axis=1, keepdims=True)
    if isinstance(shape, coal.Cylinder | coal.Capsule):
        t = rng.uniform(0, 2 * np.pi, 400)
        z = rng.uniform(-shape.halfLength, shape.halfLength, 400)
        return np.column_stack([shape.radius * np.cos(t), shape.radius * np.sin(t), z])
    from pingrasp.scene._shapes import mesh_data

    vertices, faces = mesh_data(shape)
    return np.vstack([vertices, vertices[faces].mean(axis=1)])


def test_the_1_mm_rule_holds_by_a_point_in_mesh_test_on_a_non_convex_mesh(tmp_path):
    """Every planned grasp of an L-shaped mesh: points on every finger link and the palm that
    lie inside the mesh (by winding number) are within 1 mm of its surface (brute-force distance
    to its triangles); coal's mesh depth is not used."""
    from tests.hostile.test_models import stl
    from tests.test_hands import closest_on_triangles

    triangles = l_prism()
    probes = np.array([[-0.015, 0.02, 0.0], [0.02, 0.02, 0.0], [0.0, 0.0, 0.02]])
    np.testing.assert_allclose(winding_number(probes, triangles), [1.0, 0.0, 0.0], atol=1e-9)
    path = tmp_path / "l.stl"
    path.write_text(stl(triangles))
    worst, tested = 0.0, 0
    for hand in ("three_finger", "allegro"):
        scene = pg.load_scene(path, hand=hand, free_object=True)
        assert scene.object_geometry == "mesh"
        plan = plan_grasps(scene, n_samples=12, refine=12, seed=0)
        assert plan.grasps, hand
        for grasp in plan.grasps[:6]:
            state = scene.at(grasp.scene_q)
            for i, g in enumerate(scene.collision_model.geometryObjects):
                if i == scene.object_geometry_id:
                    continue
                wMg = state.geometry_data.oMg[i]
                points = surface_points(g.geometry) @ wMg.rotation.T + wMg.translation
                local = (points - state.wMo.translation) @ state.wMo.rotation  # object frame
                tested += len(local)
                inside = local[winding_number(local, triangles) > 0.5]
                for p in inside:
                    worst = max(worst, float(closest_on_triangles(p, triangles).min()))
    assert tested > 10_000
    assert worst <= MAX_PENETRATION + 1e-5, worst


def test_the_cross_entropy_search_spends_the_same_budget_reproducibly():
    scene = pg.load_scene("bottle", hand="three_finger", free_object=True)
    plans = [plan_grasps(scene, n_samples=10, refine=12, seed=4, method="cem") for _ in range(2)]
    assert plans[0].closed + plans[0].skipped == 22
    assert [g.epsilon for g in plans[0].grasps] == [g.epsilon for g in plans[1].grasps]
    assert all(g.is_force_closure and g.penetration <= MAX_PENETRATION for g in plans[0].grasps)
    with pytest.raises(pg.InvalidInputError, match="'anneal', 'cem'"):
        plan_grasps(scene, n_samples=2, method="bayes")


def test_metric_hold_ranks_by_the_holding_margin_recomputed_from_the_plan():
    """plan_grasps(metric="hold") ranks its grasps by hold_margin, and each grasp's margin is the
    one hold_margin gives when called again on the planned grasp (its palm pose and joints)."""
    scene = pg.load_scene("box", free_object=True)
    plan = pg.plan_grasps(scene, n_samples=20, seed=0, metric="hold")
    margins = [g.hold_margin for g in plan.grasps]
    assert len(margins) >= 3 and all(m is not None and m > 0 for m in margins)
    assert margins == sorted(margins, reverse=True)
    for g in plan.grasps[:3]:
        assert pg.hold_margin(scene, g).margin == pytest.approx(g.hold_margin, rel=1e-6)
    assert all(g.hold_margin is None for g in pg.plan_grasps(scene, n_samples=5, seed=0).grasps)
