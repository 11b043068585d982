"""The expanding-polytope epsilon (pingrasp.analysis._epa) against qhull, closed forms and the
support function it must minimise; its refusals and qhull fallbacks."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

import pingrasp as pg
from pingrasp.analysis import _epa
from pingrasp.analysis._hull import (
    _qhull_epsilon,
    batch_hull_epsilon,
    hull_epsilon,
    minkowski_epsilon,
    minkowski_vertices,
)
from pingrasp.textbook.grasps import (
    box_seven_contacts,
    circle_contacts,
    planar_gallery,
    rectangle_contacts,
)

from .grasps import random_grasp


def qhull_inradius(points: np.ndarray) -> float:
    """Default qhull (merged facets): the smallest facet offset."""
    return float((-ConvexHull(np.unique(points, axis=0)).equations[:, -1]).min())


def wrenches(contacts, edges=8, scale=20.0, planar=False):
    W = pg.primitive_wrenches(contacts, cone_edges=edges, planar=planar)
    W[2 if planar else slice(3, 6)] *= scale
    return W


def closure_grasps(rng, n, count, contact_model="point_friction", mu=0.5, edges=8):
    found = []
    while len(found) < count:
        contacts = random_grasp(rng, n, contact_model, mu)
        if pg.force_closure(contacts, cone="pyramid", cone_edges=edges).is_force_closure:
            found.append(contacts)
    return found


def epa(points, groups=0, certify=True):
    eps, normal, facets, status = _epa.batch_epa_epsilon(
        np.asarray(points)[None], groups=groups, certify=certify
    )
    return float(eps[0]), normal[0], int(facets[0]), int(status[0])


@pytest.mark.parametrize("n", [3, 4, 5])
@pytest.mark.parametrize("contact_model", ["point_friction", "soft_finger"])
def test_l1_equals_default_qhull(n, contact_model):
    rng = np.random.default_rng(n)
    for contacts in closure_grasps(rng, n, 12, contact_model):
        W = wrenches(contacts)
        eps, normal, facets, status = epa(W.T)
        assert status == _epa.OK
        assert eps == pytest.approx(qhull_inradius(W.T), rel=1e-9)
        # The nearest facet's normal is where the support function is smallest: h(n) = eps.
        assert np.linalg.norm(normal) == pytest.approx(1.0, abs=1e-12)
        assert (W.T @ normal).max() == pytest.approx(eps, rel=1e-9)
        assert 0 < facets


def test_seed_grasps_and_planar_hulls_equal_qhull():
    cases = [(contacts, True) for _, contacts, _ in planar_gallery()] + [
        (rectangle_contacts(0.1, ("left", "top", "right", "bottom"), mu=0.3), False),
        (circle_contacts(0.05, [0.0, 2.1, 4.2], contact_model="point_friction", mu=0.5), False),
        (box_seven_contacts(), False),
        (box_seven_contacts() + random_grasp(np.random.default_rng(1), 1, "point_friction"), False),
    ]
    checked = 0
    for contacts, planar in cases:
        if not pg.force_closure(contacts, planar=planar).is_force_closure:
            continue
        W = wrenches(contacts, planar=planar)
        eps, _, _, status = epa(W.T)
        assert status == _epa.OK
        assert eps == pytest.approx(qhull_inradius(W.T), rel=1e-9)
        checked += 1
    assert checked >= 5


def test_closed_forms():
    # The cross-polytope conv{+-r e_i} in R^d: facets x . 1 = r (signs), at r / sqrt(d).
    # The cube [-r, r]^d: epsilon r. Its 2^d vertices are coplanar in fours: a degenerate hull.
    for d in (2, 3, 6):
        r = 0.7
        cross = r * np.vstack([np.eye(d), -np.eye(d)])
        assert epa(cross)[0] == pytest.approx(r / np.sqrt(d), rel=1e-12)
        corners = np.array(np.meshgrid(*[[-r, r]] * d)).reshape(d, -1).T
        eps, _, _, status = epa(corners)
        assert status == _epa.OK and eps == pytest.approx(r, rel=1e-12)
        # Shifted off centre by t along e_0, the nearest face is x_0 = -r + t... at r - t.
        assert epa(corners + np.r_[0.2 * r, np.zeros(d - 1)])[0] == pytest.approx(
            0.8 * r, rel=1e-12
        )


def test_linf_equals_qhull_of_the_minkowski_sum():
    rng = np.random.default_rng(3)
    for n, edges in ((3, 4), (3, 8), (4, 4)):
        for contacts in closure_grasps(rng, n, 2 if edges == 8 else 4, edges=edges):
            W = wrenches(contacts, edges)
            sets = np.split(W, n, axis=1)
            eps, normal, _, status = epa(W.T, groups=n)
            assert status == _epa.OK
            expected = qhull_inradius(minkowski_vertices(sets))
            assert eps == pytest.approx(expected, rel=1e-9)
            support = sum(max(0.0, (S.T @ normal).max()) for S in sets)
            assert support == pytest.approx(eps, rel=1e-9)
            assert minkowski_epsilon(sets)[0] == pytest.approx(expected, rel=1e-9)


def test_linf_of_four_contacts_needs_no_enumeration():
    # 9^4 = 6,561 candidate vertices (qhull: 458,659 facets, about 12 s) and 8 contacts (9^8):
    # the support function at the answer's normal equals it, and in no sampled direction is it
    # smaller (epsilon = min over unit u of h(u)).
    rng = np.random.default_rng(4)
    for n in (4, 8):
        contacts = closure_grasps(rng, n, 1)[0]
        result = pg.ferrari_canny(contacts, norm="Linf", torque_scale=20.0)
        sets = np.split(wrenches(contacts), n, axis=1)

        def support(u, sets=sets):
            return sum(np.maximum(0.0, S.T @ u).max() for S in sets)

        assert support(result.weakest_wrench) == pytest.approx(result.epsilon, rel=1e-9)
        directions = rng.normal(size=(20_000, 6))
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        h = sum(np.maximum(0.0, directions @ S).max(axis=1) for S in sets)
        assert h.min() >= result.epsilon * (1 - 1e-12)
        # The L1 space is inside the Linf one.
        assert result.epsilon >= pg.ferrari_canny(contacts, torque_scale=20.0).epsilon


def test_origin_outside_and_flat_sets_are_reported():
    rng = np.random.default_rng(5)
    outside = rng.normal(size=(30, 6)) + np.r_[3.0, np.zeros(5)]
    assert epa(outside)[3] == _epa.NOT_INSIDE and epa(outside)[0] == 0.0
    flat = rng.normal(size=(30, 6))
    flat[:, 5] = 0.0
    assert epa(flat)[3] == _epa.DEGENERATE
    assert epa(np.zeros((10, 6)))[3] == _epa.DEGENERATE
    assert epa(np.full((10, 6), np.nan))[3] == _epa.DEGENERATE


def test_qhull_decides_where_the_polytope_declines(monkeypatch):
    rng = np.random.default_rng(6)
    contacts = closure_grasps(rng, 4, 3)
    W = np.array([wrenches(c).T for c in contacts])
    expected = [qhull_inradius(w) for w in W]
    assert _qhull_epsilon(W[0])[0] == pytest.approx(expected[0], rel=1e-9)

    def declines(points, *, groups=0, tol=1e-12, certify=True, parallel=False):
        B, _, d = points.shape
        return np.zeros(B), np.zeros((B, d)), np.zeros(B, int), np.full(B, _epa.DEGENERATE)

    monkeypatch.setattr(_epa, "batch_epa_epsilon", declines)  # read at each call
    np.testing.assert_allclose(batch_hull_epsilon(W), expected, rtol=1e-9)
    assert hull_epsilon(W[1])[0] == pytest.approx(expected[1], rel=1e-9)
    small = np.split(wrenches(contacts[0], edges=3).astype(float), 4, axis=1)
    assert minkowski_epsilon(small)[0] == pytest.approx(
        qhull_inradius(minkowski_vertices(small)), rel=1e-9
    )
    five = np.hstack([W[0].T, W[1].T[:, :8]])  # 9^5 candidate vertices, too many for qhull
    with pytest.raises(pg.HullError, match="59049"):
        minkowski_epsilon(np.split(five, 5, axis=1))


def test_certificate_and_batch_agree_with_single_calls():
    rng = np.random.default_rng(7)
    contacts = closure_grasps(rng, 3, 40)
    W = np.array([wrenches(c).T for c in contacts])
    serial = _epa.batch_epa_epsilon(W)
    parallel = _epa.batch_epa_epsilon(W, parallel=True)
    unchecked = _epa.batch_epa_epsilon(W, certify=False)
    for a, b in ((serial, parallel), (serial, unchecked)):
        np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(batch_hull_epsilon(W), serial[0])
    for w, e in zip(W, serial[0], strict=True):
        assert hull_epsilon(w)[0] == e


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    scale=st.floats(1e-6, 1e6),
    n=st.integers(3, 5),
)
def test_invariances(seed, scale, n):
    # Rotations and permutations of wrench space leave epsilon alone; scaling scales it.
    rng = np.random.default_rng(seed)
    contacts = closure_grasps(rng, n, 1)[0]
    W = wrenches(contacts).T
    base = epa(W)[0]
    Q, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    assert epa(W @ Q.T)[0] == pytest.approx(base, rel=1e-9)
    assert epa(W[rng.permutation(len(W))])[0] == pytest.approx(base, rel=1e-9)
    assert epa(scale * W)[0] == pytest.approx(scale * base, rel=1e-9)


def test_near_the_closure_boundary():
    # Three fingers around an equator close the grasp with any friction; as mu goes to 0 so does
    # epsilon, which still equals qhull's.
    angles = np.deg2rad([0.0, 120.0, 240.0])
    points = 0.05 * np.c_[np.cos(angles), np.sin(angles), np.zeros(3)]
    last = np.inf
    for mu in (0.3, 0.05, 1e-3, 1e-5):
        contacts = [
            pg.Contact.from_point_normal(p, -p / 0.05, "point_friction", mu) for p in points
        ]
        assert pg.force_closure(contacts).is_force_closure
        W = wrenches(contacts).T
        eps, _, _, status = epa(W)
        assert status == _epa.OK
        assert eps == pytest.approx(qhull_inradius(W), rel=1e-7)
        assert 0 < eps < last
        last = eps


def test_degenerate_wrench_sets_equal_qhull():
    # Pads (contacts on a grid on two opposite faces), rings of contacts at one height, axis-
    # aligned contacts and a repeated contact: many coplanar wrenches, the sets qhull has to merge.
    grid = np.array([[x, y] for x in (-0.02, 0.0, 0.02) for y in (-0.02, 0.0, 0.02)])
    angles = np.linspace(0, 2 * np.pi, 7)[:-1]
    ring = np.c_[0.04 * np.cos(angles), 0.04 * np.sin(angles), np.zeros(6)]
    axes = np.array([[1.0, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]])
    cases = [
        (
            np.vstack([np.c_[np.full(9, 0.05), grid], np.c_[np.full(9, -0.05), grid]]),
            np.repeat([[-1.0, 0, 0], [1, 0, 0]], 9, axis=0),
        ),
        (ring, -ring / 0.04),
        (
            np.vstack([ring, ring + np.r_[0, 0, 0.02], ring - np.r_[0, 0, 0.02]]),
            np.tile(-ring / 0.04, (3, 1)),
        ),
        (0.05 * axes, -axes),
        (0.05 * axes[[0, 0, 1, 2]], -axes[[0, 0, 1, 2]]),
    ]
    for points, normals in cases:
        for edges in (4, 8):
            contacts = [
                pg.Contact.from_point_normal(p, n, "point_friction", 0.5)
                for p, n in zip(points, normals, strict=True)
            ]
            assert pg.force_closure(contacts, cone="pyramid", cone_edges=edges).is_force_closure
            W = wrenches(contacts, edges, scale=10.0).T
            eps, _, _, status = epa(W)
            assert status == _epa.OK
            assert eps == pytest.approx(_qhull_epsilon(W)[0], rel=1e-9)


@pytest.mark.parametrize("size", [1e-200, 1e-100, 1e100, 1e200])
def test_extreme_magnitudes(size):
    # Squares of 1e200 overflow and of 1e-200 underflow: the polytope works on normalised points.
    rng = np.random.default_rng(8)
    contacts = closure_grasps(rng, 4, 1)[0]
    W = wrenches(contacts).T
    base = epa(W)[0]
    eps, _, _, status = epa(size * W)
    assert status == _epa.OK and eps == pytest.approx(size * base, rel=1e-12)
    sets = np.split(size * W.T, 4, axis=1)
    assert epa(size * W, groups=4)[0] == pytest.approx(size * epa(W, groups=4)[0], rel=1e-12)
    assert minkowski_epsilon(sets)[0] > 0
