"""Internal forces and manipulable grasps (MLS 5.4-5.5), and the GWS volume, against closed forms
and second methods."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial import Delaunay

import pingrasp as pg

from .grasps import random_grasp, tilted_tripod


def test_internal_squeeze_of_the_symmetric_tripod_is_its_closed_form():
    # Three fingers at 120 degrees on the equator, normals radial: the deepest internal force with
    # total normal force 1 N is 1/3 N along each normal, no tangential part; each of the k pyramid
    # facets c = [s_j - s_j+1, c_j+1 - c_j, mu sin(2 pi / k)] / |c| is then at
    # mu sin(2 pi/k) / |c| / 3 from it, and |c|^2 = 2 - 2 cos(2 pi/k) + mu^2 sin^2(2 pi/k).
    mu, k = 0.5, 8
    contacts = tilted_tripod(0.0, mu)
    result = pg.internal_forces(contacts, cone_edges=k)
    step = 2 * math.pi / k
    depth = mu * math.sin(step) / math.sqrt(2 - 2 * math.cos(step) + (mu * math.sin(step)) ** 2) / 3
    assert result.depth == pytest.approx(depth, rel=1e-9)
    np.testing.assert_allclose(
        result.squeeze.reshape(3, 3), np.tile([0, 0, 1 / 3], (3, 1)), atol=1e-9
    )
    G = pg.grasp_map(contacts)
    assert result.rank == 6 and result.basis.shape == (9, 3)
    np.testing.assert_allclose(G @ result.basis, 0.0, atol=1e-12)
    np.testing.assert_allclose(result.basis.T @ result.basis, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(G @ result.squeeze, 0.0, atol=1e-9)


def test_mls_proposition_5_2_closure_iff_onto_and_a_strictly_internal_force():
    rng = np.random.default_rng(11)
    agreed, seen = 0, set()
    for _ in range(80):
        contacts = random_grasp(rng, int(rng.integers(2, 5)), "point_friction", mu=0.4)
        closure = pg.force_closure(contacts, cone="pyramid")
        if closure.status == "boundary":
            continue  # both tests are at their tolerances there
        internal = pg.internal_forces(contacts)
        by_proposition = internal.rank == 6 and internal.depth > 1e-9
        assert by_proposition == closure.is_force_closure
        agreed += 1
        seen.add((closure.is_force_closure, internal.rank == 6))
    assert agreed > 60 and len(seen) == 3  # closure; onto but not closure; not onto


def test_is_manipulable_by_ranks_and_by_least_squares_on_the_shipped_hand():
    G = pg.grasp_map(tilted_tripod(0.2, 0.5))
    assert pg.is_manipulable(G, np.eye(9))  # fingertips that move freely in every direction
    # A hand that cannot move the contacts along the first normal cannot produce every motion.
    blocked = np.eye(9)[:, [0, 1, 3, 4, 5, 6, 7, 8]]
    blocked[2] = 0.0
    assert not pg.is_manipulable(G, blocked)
    scene = pg.load_scene("cylinder")
    grasp = scene.close_hand(mu=0.5)
    G = pg.grasp_map(grasp.contacts)
    J = scene.hand_jacobian(grasp.q, grasp)
    # A second method: every object twist V (here a basis) must be reached by J qdot = G^T V.
    residual = max(
        np.linalg.norm(J @ np.linalg.lstsq(J, G.T @ V, rcond=None)[0] - G.T @ V) for V in np.eye(6)
    )
    assert pg.is_manipulable(G, J) == (residual < 1e-9)
    with pytest.raises(pg.ShapeError):
        pg.is_manipulable(G, J[:-1])


def test_gws_volume_against_delaunay_and_its_torque_scaling():
    contacts = tilted_tripod(0.3, 0.6)
    W = pg.primitive_wrenches(contacts)
    volume = pg.gws_volume(contacts, torque_scale=1.0)
    simplices = Delaunay(W.T).simplices  # a second method: sum of simplex volumes
    total = sum(abs(np.linalg.det(W.T[s[1:]] - W.T[s[0]])) / math.factorial(6) for s in simplices)
    assert volume == pytest.approx(total, rel=1e-9)
    assert pg.gws_volume(contacts, torque_scale=10.0) == pytest.approx(1e3 * volume, rel=1e-9)
    # Planar: the area-like volume scales by s; a flat set has volume 0.
    flat = [pg.Contact(c.oMc, "point_friction", 0.6) for c in tilted_tripod(0.0, 0.6)[:1]]
    assert pg.gws_volume(flat) == 0.0
    with pytest.raises(pg.InvalidInputError):
        pg.gws_volume(contacts, norm="L2")


def test_manipulability_ellipsoids_closed_form_and_definitions():
    # Worked example: J_h = c I gives A = G G^T / c^2, semi-axes c / sigma_i and sigma_i / c.
    G = pg.grasp_map(tilted_tripod(0.2, 0.5))
    c = 2.5
    result = pg.manipulability_ellipsoids(G, c * np.eye(9))
    sigma = np.linalg.svd(G, compute_uv=False)
    np.testing.assert_allclose(np.sort(result.velocity_radii), np.sort(c / sigma), rtol=1e-12)
    np.testing.assert_allclose(np.sort(result.force_radii), np.sort(sigma / c), rtol=1e-12)
    # On the shipped hand, from the definitions: along each axis, the least-norm joint velocity
    # that moves the object by radius * axis has norm 1 (and produces it), and the least joint
    # torque that exerts radius * axis (internal forces free) has norm 1.
    scene = pg.load_scene("cylinder")
    grasp = scene.close_hand(mu=0.5)
    G = pg.grasp_map(grasp.contacts)
    J = scene.hand_jacobian(grasp.q, grasp)
    J = J[:, np.abs(J).sum(axis=0) > 0]  # the hand's joints (the object's columns are zero)
    if np.linalg.matrix_rank(J) < J.shape[0]:
        with pytest.raises(pg.InvalidInputError, match="singular"):
            pg.manipulability_ellipsoids(G, J)
        J = np.hstack([J, np.eye(J.shape[0])])  # a hand with a free wrist at each contact
    result = pg.manipulability_ellipsoids(G, J)
    N = np.linalg.svd(G)[2][G.shape[0] :].T  # internal-force directions
    for v, r, R in zip(result.axes.T, result.velocity_radii, result.force_radii, strict=True):
        qdot = np.linalg.lstsq(J, G.T @ (r * v), rcond=None)[0]
        assert np.linalg.norm(qdot) == pytest.approx(1.0, rel=1e-8)
        np.testing.assert_allclose(J @ qdot, G.T @ (r * v), atol=1e-9)
        f0 = np.linalg.lstsq(G, R * v, rcond=None)[0]  # G f = F, then the best internal part
        z = np.linalg.lstsq(J.T @ N, -J.T @ f0, rcond=None)[0]
        assert np.linalg.norm(J.T @ (f0 + N @ z)) == pytest.approx(1.0, rel=1e-8)
