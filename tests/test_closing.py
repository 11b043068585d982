"""Closing the hand: against the record of the closing it replaced (``scripts/record_closing.py``),
and the distance bounds that let it skip coal's queries, checked by Pinocchio and coal."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import pingrasp as pg
from pingrasp.scene.closing import _Probe, _reach
from pingrasp.scene.hands import SHIPPED_HANDS

RECORD = json.loads((Path(__file__).parent / "data" / "closing_reference.json").read_text())
SCENES: dict[tuple[str, str], pg.Scene] = {}


def _scene(hand: str, obj: str) -> pg.Scene:
    if (hand, obj) not in SCENES:
        SCENES[hand, obj] = pg.load_scene(obj, hand=hand, free_object=True)
    return SCENES[hand, obj]


@pytest.mark.parametrize(
    "hand", sorted({case["hand"] for case in RECORD["cases"]}), ids=lambda hand: hand
)
def test_close_hand_makes_the_recorded_contacts(hand: str) -> None:
    """Every recorded closing (four objects, six poses each, three with other tol or steps) gives
    the same configuration to 1e-9 and the same contacts to 1e-6 m, with the same fingers and
    statuses: bounding distances below (conservative advancement) skips queries, never a touch."""
    cases = [case for case in RECORD["cases"] if case["hand"] == hand]
    assert len(cases) >= 20
    for case in cases:
        scene = _scene(hand, case["object"])
        grasp = scene.close_hand(np.array(case["q_open"]), **case["settings"])
        where = f"{hand} on {case['object']} with {case['settings']}"
        np.testing.assert_allclose(grasp.q, case["q"], rtol=0, atol=1e-9, err_msg=where)
        assert list(grasp.fingers) == case["fingers"], where
        assert grasp.finger_status == case["status"], where
        points = np.array([c.point for c in grasp.contacts]).reshape(-1, 3)
        normals = np.array([c.normal for c in grasp.contacts]).reshape(-1, 3)
        np.testing.assert_allclose(
            points, np.reshape(case["points"], (-1, 3)), rtol=0, atol=1e-6, err_msg=where
        )
        np.testing.assert_allclose(
            normals, np.reshape(case["normals"], (-1, 3)), rtol=0, atol=1e-6, err_msg=where
        )
        np.testing.assert_allclose(grasp.pregrasp_q, case["pregrasp_q"], rtol=0, atol=1e-9)
        np.testing.assert_allclose(grasp.squeeze_q, case["squeeze_q"], rtol=0, atol=1e-9)


def _sphere_points(scene: pg.Scene, geometry: int, data) -> np.ndarray:
    """Points on a geometry's bounding sphere (coal's aabb_center and aabb_radius, which the
    levers bound), in the world at the placements in data."""
    g = scene.collision_model.geometryObjects[geometry]
    g.geometry.computeLocalAABB()
    grid = (
        np.array(np.meshgrid(*[(-1.0, 0.0, 1.0)] * 3))
        .reshape(3, -1)
        .T[[*range(13), *range(14, 27)]]
    )
    local = np.asarray(g.geometry.aabb_center) + g.geometry.aabb_radius * (
        grid / np.linalg.norm(grid, axis=1, keepdims=True)
    )
    wMg = data.oMi[g.parentJoint] * g.placement
    return np.array([wMg.act(p) for p in local])


@pytest.mark.parametrize("hand", SHIPPED_HANDS)
def test_the_levers_bound_how_far_every_link_moves(hand: str) -> None:
    """For 60 random pairs of configurations, no point of any link's bounding sphere moves farther
    than sum_i rho_li |dq_i| (Pinocchio's forward kinematics), and no link's or finger pair's
    coal distance falls by more than that bound: the closing skips only queries it may."""
    scene = pg.load_scene("box", hand=hand, free_object=True)
    reach = _reach(scene)
    assert reach.levers.shape == (len(scene._links), scene.model.nq)
    assert not reach.unbounded.any()
    model, rng = scene.model, np.random.default_rng(7)
    low, high = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
    hand_q = slice(0, model.nq - 7)
    data_a, data_b = model.createData(), model.createData()
    tight = 0.0
    for _ in range(60):
        qa, qb = scene.neutral(), scene.neutral()
        qa[hand_q] = rng.uniform(low[hand_q], high[hand_q])
        qb[hand_q] = rng.uniform(low[hand_q], high[hand_q])
        pin.forwardKinematics(model, data_a, qa)
        pin.forwardKinematics(model, data_b, qb)
        bound = reach.levers @ np.abs(qb - qa)
        for k, link in enumerate(scene._links):
            moved = np.linalg.norm(
                _sphere_points(scene, link.geometry, data_b)
                - _sphere_points(scene, link.geometry, data_a),
                axis=1,
            ).max()
            assert moved <= bound[k] + 1e-12, (link.name, moved, bound[k])
            tight = max(tight, moved / bound[k]) if bound[k] > 0 else tight
        state_a, state_b = scene.at(qa), scene.at(qb)
        ra, rb = state_a.geometry_data.distanceResults, state_b.geometry_data.distanceResults
        for k, index in enumerate(reach.link_pairs.tolist()):
            assert rb[index].min_distance >= ra[index].min_distance - bound[k] - 1e-6
        for k, index in enumerate(reach.finger_pairs.tolist()):
            a, b = reach.pair_ends[k]
            fall = ra[index].min_distance - rb[index].min_distance
            assert fall <= bound[a] + bound[b] + 1e-6
    assert tight > 0.2  # the bound is not vacuous: some motion comes within 5x of it


def test_a_probe_answers_coal_where_it_matters_and_bounds_elsewhere() -> None:
    """The probe's values are coal's distance at or below its threshold and lower bounds above it,
    against a full distance pass at the same configuration (the Allegro on the box)."""
    scene = pg.load_scene("box", hand="allegro", free_object=True)
    reach, rng = _reach(scene), np.random.default_rng(3)
    q0 = scene.neutral()
    probe = _Probe(scene, 1e-2, q0)
    probe.sphere_bounds(q0)
    rows = np.arange(len(scene._links) + len(reach.finger_pairs))
    low, high = scene.model.lowerPositionLimit, scene.model.upperPositionLimit
    q = q0.copy()
    for _ in range(40):
        q[:-7] = np.clip(q[:-7] + rng.normal(0.0, 0.05, len(q) - 7), low[:-7], high[:-7])
        values, _ = probe(q.copy(), rows)
        links, pairs = values[: len(scene._links)], values[len(scene._links) :]
        results = scene.at(q).geometry_data.distanceResults
        exact = np.array([results[i].min_distance for i in reach.link_pairs.tolist()])
        exact_pairs = np.array([results[i].min_distance for i in reach.finger_pairs.tolist()])
        # Coal's GJK answers to its tolerance (about 1e-6 m here), from where its last query
        # on the same data left off: two passes agree to that, not to the last bit.
        for value, truth in ((links, exact), (pairs, exact_pairs)):
            near = value <= 1e-2
            np.testing.assert_allclose(value[near], truth[near], rtol=0, atol=1e-6)
            assert (value[~near] <= truth[~near] + 1e-6).all()
            assert (value[~near] > 1e-2).all()
