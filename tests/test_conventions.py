"""Peers' epsilon (Dex-Net, GraspIt!, DexGraspBench) against re-derivations written here from their
published definitions (the source files named in pingrasp.analysis.conventions), on the seed's rectangle and
circle grasps and on random grasps."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import nnls
from scipy.spatial import ConvexHull

import pingrasp as pg
from pingrasp.analysis.conventions import ObjectExtent, peer_epsilon, peer_wrenches


def grasps():
    """(name, points, normals, mu): the seed's rectangle and circle grasps in space, and random ones."""
    out = []
    for sides in (("left", "top", "right"), ("left", "top", "right", "bottom")):
        cs = pg.textbook.grasps.rectangle_contacts(0.05, sides, mu=0.6)
        out.append(
            ("rectangle " + "-".join(sides), [c.point for c in cs], [c.normal for c in cs], 0.6)
        )
    for thetas in ((0.0, 2.1, 4.2), (0.3, 1.9, 3.5, 5.0)):
        cs = pg.textbook.grasps.circle_contacts(
            0.04, thetas, contact_model="point_friction", mu=0.5
        )
        out.append((f"circle {thetas}", [c.point for c in cs], [c.normal for c in cs], 0.5))
    rng = np.random.default_rng(21)
    for i in range(8):
        n = 3 + i % 3
        p = rng.normal(size=(n, 3))
        p *= 0.05 / np.linalg.norm(p, axis=1, keepdims=True)
        v = -p / 0.05 + 0.3 * rng.normal(size=(n, 3))
        out.append((f"random {i}", p, v / np.linalg.norm(v, axis=1, keepdims=True), 0.5))
    return [(name, np.array(p), np.array(v), mu) for name, p, v, mu in out]


GRASPS = grasps()
EXTENT = ObjectExtent(np.array([0.002, -0.001, 0.003]), np.array([0.05, 0.04, 0.06]), 0.07)


def min_norm_in_simplex(vertices: np.ndarray) -> float:
    """Dex-Net's min_norm_vector_in_facet, re-derived with NNLS: min |V a| s.t. a >= 0, 1'a = 1,
    by the standard weighting trick (a large row enforcing the sum)."""
    big = 1e4
    A = np.vstack([vertices, big * np.ones((1, vertices.shape[1]))])
    b = np.zeros(A.shape[0])
    b[-1] = big
    a, _ = nnls(A, b)
    return float(np.linalg.norm(vertices @ a))


@pytest.mark.parametrize(("name", "points", "normals", "mu"), GRASPS, ids=[g[0] for g in GRASPS])
def test_dexnet_epsilon_is_the_min_over_facets_of_the_min_norm_point(name, points, normals, mu):
    # Dex-Net's measurement: torques about the centre of mass times 1 / median(bbox max), epsilon
    # = min over the triangulated facets of the min-norm point of the facet (a QP per facet),
    # re-derived here on the convention's wrenches; the wrenches themselves (the aligned tangents)
    # are checked against Dex-Net's own code in test_dexnet_as_dexnets_own_code_computes_it.
    scale = 1.0 / np.median(EXTENT.aabb_max)
    G, _ = peer_wrenches(points, normals, "dexnet", mu=mu, cone_edges=8, extent=EXTENT)
    result = peer_epsilon(points, normals, "dexnet", mu=mu, extent=EXTENT)
    assert result.torque_scale == pytest.approx(scale)
    if not result.force_closure:
        assert result.epsilon == 0.0 and result.reported == 0.0
        assert pg.positively_spans(G) is False
        return
    hull = ConvexHull(G.T)
    expected = min(min_norm_in_simplex(G[:, facet]) for facet in hull.simplices)
    assert result.epsilon == pytest.approx(expected, rel=1e-5, abs=1e-9)
    # The soft-finger columns [0; +-pi r^2 mu s n] only add points: epsilon cannot drop.
    soft = peer_epsilon(points, normals, "dexnet", mu=mu, extent=EXTENT, soft_finger_radius=0.01)
    assert soft.epsilon >= result.epsilon - 1e-12


@pytest.mark.parametrize(("name", "points", "normals", "mu"), GRASPS, ids=[g[0] for g in GRASPS])
def test_graspit_epsilon_is_the_min_plane_offset_with_its_sentinel(name, points, normals, mu):
    # GraspIt!: tangent x = n cross e_x (e_z when n is along x), torques (r x f) / maxRadius about
    # the centre of gravity; qhull "Qx QJ C-0.0001" (src/gws.cpp); -1 when a plane has a positive offset.
    columns = []
    for p, n in zip(points, normals, strict=True):
        x = np.cross(n, [1.0, 0, 0]) if abs(n[0]) < 1 - 1e-15 else np.cross(n, [0, 0, 1.0])
        x /= np.linalg.norm(x)
        y = np.cross(n, x)
        for j in range(8):
            f = n + mu * (x * np.cos(2 * np.pi * j / 8) + y * np.sin(2 * np.pi * j / 8))
            columns.append(np.r_[f, np.cross(p - EXTENT.centre_of_mass, f) / EXTENT.max_radius])
    W = np.array(columns)
    result = peer_epsilon(points, normals, "graspit", mu=mu, extent=EXTENT)
    try:
        offsets = ConvexHull(W, qhull_options="Qx QJ C-0.0001").equations[:, -1]
    except Exception:
        assert result.reported == -1.0
        return
    if (offsets > 0).any():
        assert result.reported == -1.0 and result.epsilon == 0.0
    else:
        assert result.reported == pytest.approx((-offsets).min(), rel=1e-12)


@pytest.mark.parametrize(("name", "points", "normals", "mu"), GRASPS, ids=[g[0] for g in GRASPS])
def test_dexgraspbench_q1_with_the_origin_in_the_hull(name, points, normals, mu):
    # DexGraspBench: positions centred and divided by their mean distance (+1e-6), frame from the
    # y axis (z when |n_y| > 0.99), forces [1, mu sin, mu cos] in [n, a1, a2] with float32 angles,
    # the origin appended to the points, q1 = min |b|, reported 2 - q1.
    rel = points - points.mean(axis=0)
    rel /= np.linalg.norm(rel, axis=1).mean() + 1e-6
    angles = np.arange(8).astype(np.float32) * 2 * np.pi / 8
    rows = []
    for p, n in zip(rel, normals, strict=True):
        base = np.array([0, 0, 1.0]) if abs(n[1]) > 0.99 else np.array([0, 1.0, 0])
        a1 = base - (base @ n) * n
        a1 /= np.linalg.norm(a1)
        a2 = np.cross(n, a1)
        for a in angles:
            # (DexGraspBench's miu_coef[0] is a float64 NumPy scalar: the products are float64)
            f = 1.0 * n + np.float64(mu) * np.sin(a) * a1 + np.float64(mu) * np.cos(a) * a2
            rows.append(np.r_[f, np.cross(p, f)])
    points6 = np.vstack([np.array(rows), np.zeros((1, 6))])
    q1 = min(2.0, np.abs(ConvexHull(points6).equations[:, 6]).min())
    result = peer_epsilon(points, normals, "dexgraspbench", mu=mu)
    assert result.reported == pytest.approx(2.0 - q1, abs=1e-12)


def test_conventions_through_ferrari_canny_and_their_differences():
    cs = pg.textbook.grasps.circle_contacts(
        0.04, (0.3, 1.9, 3.5, 5.0), contact_model="point_friction", mu=0.5
    )
    ours = pg.ferrari_canny(cs)
    assert ours.convention == "pingrasp" and ours.epsilon > 0
    for convention in ("dexnet", "graspit"):
        result = pg.ferrari_canny(cs, convention=convention, extent=EXTENT)
        peer = peer_epsilon(
            [c.point for c in cs], [c.normal for c in cs], convention, mu=0.5, extent=EXTENT
        )
        assert result.convention == convention and result.epsilon == peer.epsilon > 0
    # Same torque scale, same reference point, same tangents up to a rotation: Dex-Net and
    # pingrasp agree when the pyramids coincide; here at least their scales differ as stated.
    assert pg.ferrari_canny(cs, convention="dexnet", torque_scale=7.0).torque_scale == 7.0
    with pytest.raises(pg.InvalidInputError, match="torque_scale"):
        pg.ferrari_canny(cs, convention="dexnet")  # no scale and no object: say so
    with pytest.raises(pg.InvalidInputError, match="convention"):
        pg.ferrari_canny(cs, convention="graspIt")
    with pytest.raises(pg.InvalidInputError, match="L1"):
        pg.ferrari_canny(cs, convention="graspit", norm="Linf", extent=EXTENT)


def test_score_grasps_with_a_convention_equals_single_calls():
    points = np.array([g[1] for g in GRASPS if len(g[1]) == 4])
    normals = np.array([g[2] for g in GRASPS if len(g[1]) == 4])
    for convention in ("dexnet", "graspit", "dexgraspbench"):
        scores = pg.score_grasps(points, normals, mu=0.5, convention=convention, extent=EXTENT)
        ours = pg.score_grasps(points, normals, mu=0.5)
        np.testing.assert_array_equal(scores.is_force_closure, ours.is_force_closure)
        for b in range(len(points)):
            single = peer_epsilon(points[b], normals[b], convention, mu=0.5, extent=EXTENT)
            assert scores.epsilon[b] == single.epsilon
            assert scores.torque_scale[b] == single.torque_scale
    with pytest.raises(pg.InvalidInputError):
        pg.score_grasps(points, normals, mu=0.5, convention="dexnet", contact_model="soft_finger")


def test_scene_extent_feeds_the_peers_rules():
    scene = pg.load_scene("box")
    extent = scene.object_extent
    np.testing.assert_allclose(extent.centre_of_mass, scene.object_inertia.lever)
    assert extent.max_radius >= scene.object_radius - np.linalg.norm(extent.centre_of_mass) - 1e-12
    grasp = scene.close_hand(mu=0.5)
    result = pg.ferrari_canny(grasp.contacts, convention="dexnet", extent=extent)
    assert result.torque_scale == pytest.approx(1.0 / np.median(extent.aabb_max))


def test_graspit_volume_is_qhulls_volume_of_its_wrenches():
    cs = pg.textbook.grasps.circle_contacts(
        0.04, (0.3, 1.9, 3.5, 5.0), contact_model="point_friction", mu=0.5
    )
    W = np.array(
        [
            np.r_[f, np.cross(c.point - EXTENT.centre_of_mass, f) / EXTENT.max_radius]
            for c in cs
            for f in [
                c.normal + 0.5 * (np.cos(2 * np.pi * j / 8) * x + np.sin(2 * np.pi * j / 8) * y)
                for x in [
                    np.cross(c.normal, [1.0, 0, 0])
                    / np.linalg.norm(np.cross(c.normal, [1.0, 0, 0]))
                ]
                for y in [np.cross(c.normal, x) / np.linalg.norm(np.cross(c.normal, x))]
                for j in range(8)
            ]
        ]
    )
    expected = ConvexHull(W, qhull_options="Qx QJ C-0.0001").volume
    assert pg.gws_volume(cs, convention="graspit", extent=EXTENT) == pytest.approx(
        expected, rel=1e-12
    )


def peer_data(name: str) -> dict:
    """tests/data/peers/NAME.json: a peer's numbers, written by scripts/peers/NAME.py."""
    return json.loads((Path(__file__).parent / "data" / "peers" / f"{name}.json").read_text())


def test_dexnet_as_dexnets_own_code_computes_it():
    # tests/data/peers/dexnet.json: Dex-Net's contacts.py and quality.py (commit in the file) run
    # unmodified by scripts/peers/dexnet.py, with cvxopt and pyhull, on 61 fixed grasps. Its
    # friction cones come from tangents(align_axes=True), which pingrasp's convention follows.
    data = peer_data("dexnet")
    assert data["commit"].startswith("cccf933")
    compared = 0
    for grasp in data["grasps"]:
        ours = peer_epsilon(
            np.array(grasp["points"]),
            np.array(grasp["inward_normals"]),
            "dexnet",
            mu=data["mu"],
            cone_edges=data["cone_edges"],
            torque_scale=grasp["torque_scaling"],
        )
        if ours.force_closure:
            compared += 1
            # Dex-Net's per-facet distances are cvxopt QPs (tolerances about 1e-7).
            assert ours.epsilon == pytest.approx(grasp["epsilon"], rel=1e-6)
        else:
            # The documented difference: Dex-Net measures grasps whose origin lies outside the
            # hull by less than its wrench_norm_thresh (1e-3); pingrasp's exact LP says 0.
            assert grasp["epsilon"] < 1e-3
    assert compared >= 20


def test_dexgraspbench_as_its_own_code_computes_it():
    # tests/data/peers/dexgraspbench.json: DexGraspBench's calcu_q1_metric (q1.py, base.py,
    # rot_util.py at the commit in the file) run unmodified by scripts/peers/dexgraspbench.py.
    data = peer_data("dexgraspbench")
    assert data["commit"].startswith("1e7a5a6")
    # Its friction angles are float32 sines, and NumPy builds differ in the last bit of those
    # (1.26 against 2.4: 3e-9 here); with the NumPy that ran it the numbers agree to rounding.
    same = np.__version__ == data["ran_with"]["numpy"]
    for grasp in data["grasps"]:
        ours = peer_epsilon(
            np.array(grasp["points"]),
            np.array(grasp["inward_normals"]),
            "dexgraspbench",
            mu=data["mu"],
            cone_edges=data["cone_edges"],
        )
        assert ours.reported == pytest.approx(grasp["reported"], abs=1e-15 if same else 1e-8)
