"""Robust quality: the batched Monte Carlo against a plain loop of the one-grasp functions on the
same perturbations, and the analytic closure tolerances against sampled perturbations."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pingrasp as pg
from pingrasp.analysis.robust import _rotations, perturbed_grasps

from .grasps import random_batch


def grasps(num: int, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    return random_batch(num, n, seed)


def test_rotations_equal_pinocchio_exp3():
    omega = np.random.default_rng(0).normal(size=(50, 3)) * np.logspace(-12, 0.5, 50)[:, None]
    for w, R in zip(omega, _rotations(omega), strict=True):
        np.testing.assert_allclose(R, pin.exp3(w), atol=1e-14)


def test_robust_quality_equals_a_loop_of_single_calls_on_the_same_perturbations():
    points, normals = grasps(6, 3, 1)
    options = dict(
        mu=0.5, mu_sigma=0.1, position_sigma=0.003, normal_sigma=0.05, samples=20, seed=7
    )
    result = pg.robust_quality(points, normals, **options)
    moved, turned, x, mus = perturbed_grasps(points, normals, **options)
    scales = 1.0 / np.linalg.norm(points, axis=2).max(axis=1)  # the rule, on the unperturbed grasps
    np.testing.assert_allclose(result.torque_scale, scales, rtol=1e-15)
    for b in range(6):
        verdicts, epsilons = [], []
        for s in range(20):
            row = b * 20 + s
            contacts = [
                pg.Contact.from_point_normal(p, n, "point_friction", mus[row], x_axis=a)
                for p, n, a in zip(moved[row], turned[row], x[row], strict=True)
            ]
            verdicts.append(pg.force_closure(contacts).is_force_closure)
            epsilons.append(pg.ferrari_canny(contacts, torque_scale=scales[b]).epsilon)
        assert result.p_force_closure[b] == pytest.approx(np.mean(verdicts), abs=1e-15)
        assert result.epsilon_mean[b] == pytest.approx(np.mean(epsilons), rel=1e-9, abs=1e-14)
        assert result.epsilon_p5[b] == pytest.approx(
            np.percentile(epsilons, 5), rel=1e-9, abs=1e-14
        )
    assert 0.0 < result.p_force_closure.mean() < 1.0  # the perturbations change verdicts
    again = pg.robust_quality(points, normals, **options)  # the seed fixes everything
    np.testing.assert_array_equal(again.epsilon_mean, result.epsilon_mean)


def test_zero_sigmas_give_the_deterministic_verdict_and_epsilon_exactly():
    points, normals = grasps(30, 4, 2)
    result = pg.robust_quality(points, normals, mu=0.5, samples=25)
    scores = pg.score_grasps(points, normals, mu=0.5)
    np.testing.assert_array_equal(result.p_force_closure, scores.is_force_closure.astype(float))
    np.testing.assert_array_equal(result.epsilon_mean, scores.epsilon)
    np.testing.assert_array_equal(result.epsilon_p5, scores.epsilon)
    assert result.samples == 1


def test_closure_tolerances_never_exceed_the_monte_carlo_radius():
    # For each force-closure grasp and each kind of error alone, perturb by sizes up to 3x the
    # bound: no perturbation within the bound loses closure, so the smallest size that does (the
    # Monte-Carlo radius) is at least the bound; and some beyond it do (the bound is not vacuous).
    points, normals = grasps(40, 4, 3)
    mu = 0.5
    tolerance = pg.closure_tolerances(points, normals, mu=mu)
    closure = tolerance.epsilon > 0
    assert closure.sum() >= 10
    rng = np.random.default_rng(4)
    rotations = pg.core.grasp.batch_contact_rotations(normals)
    lost_beyond = 0
    for b in np.flatnonzero(closure)[:10]:
        for kind in ("position", "rotation", "friction"):
            bound = getattr(tolerance, kind)[b]
            sizes = bound * rng.uniform(0.0, 3.0, size=60)
            sizes[:20] = bound * rng.uniform(0.0, 0.999, size=20)
            P = np.repeat(points[b : b + 1], 60, axis=0)
            frames = np.repeat(rotations[b : b + 1], 60, axis=0)
            mus = np.full(60, mu)
            if kind == "position":
                step = rng.normal(size=P.shape)
                P = P + sizes[:, None, None] * step / np.linalg.norm(step, axis=2, keepdims=True)
            elif kind == "rotation":
                axis = rng.normal(size=P.shape)
                axis /= np.linalg.norm(axis, axis=2, keepdims=True)
                frames = _rotations(sizes[:, None, None] * axis) @ frames
            else:
                mus = np.maximum(mu + sizes * rng.choice([-1.0, 1.0], size=60), 0.0)
            scores = pg.score_grasps(
                P, frames[..., :, 2], mu=mus, x_axes=frames[..., :, 0], epsilon=False, margin=False
            )
            lost = ~scores.is_force_closure
            radius = sizes[lost].min() if lost.any() else np.inf
            assert radius >= bound, (b, kind, radius, bound)
            lost_beyond += int(lost.any())
    assert lost_beyond > 0


def test_robust_quality_refuses_bad_input():
    points, normals = grasps(2, 3, 5)
    for bad in (
        dict(mu_sigma=-0.1),
        dict(position_sigma=np.nan),
        dict(normal_sigma="0.1"),
        dict(samples=0),
        dict(samples=10**6),
        dict(samples=2.5),
        dict(torque_scale="dexnet"),
    ):
        with pytest.raises(pg.PingraspError):
            pg.robust_quality(points, normals, mu=0.5, **bad)
    with pytest.raises(pg.ShapeError):
        pg.robust_quality(points, normals[:1], mu=0.5)
    with pytest.raises(pg.PingraspError):
        pg.score_grasps(points, normals, mu=[0.5, 0.5, 0.5])  # one mu per grasp: shape (2,)
    with pytest.raises(pg.InvalidFrictionError):
        pg.score_grasps(points, normals, mu=[0.5, -0.5])


def test_scene_form_equals_a_loop_of_closing_and_single_calls():
    scene = pg.load_scene("cylinder", free_object=True)
    grasp = scene.close_hand(mu=0.5)
    radius = scene.object_radius
    result = pg.robust_quality_in_scene(
        scene, grasp, mu=0.5, translation_sigma=0.008, rotation_sigma=0.05, samples=12, seed=4
    )
    poses = pg.analysis.robust.perturbed_object_poses(
        pin.XYZQUATToSE3(grasp.q[-7:]),
        translation_sigma=0.008,
        rotation_sigma=0.05,
        samples=12,
        seed=4,
    )
    verdicts, epsilons = [], []
    for pose in poses:
        q = scene.neutral()
        q[-7:] = pin.SE3ToXYZQUAT(pose)
        try:
            contacts = scene.close_hand(q, mu=0.5).contacts
        except pg.InvalidInputError:
            contacts = []
        if not contacts:
            verdicts.append(False)
            epsilons.append(0.0)
            continue
        verdicts.append(pg.force_closure(contacts).is_force_closure)
        epsilons.append(pg.ferrari_canny(contacts, object_radius=radius).epsilon)
    assert result.p_force_closure[0] == pytest.approx(np.mean(verdicts), abs=1e-15)
    assert result.epsilon_mean[0] == pytest.approx(np.mean(epsilons), rel=1e-9, abs=1e-14)
    assert result.epsilon_p5[0] == pytest.approx(np.percentile(epsilons, 5), rel=1e-9, abs=1e-14)
    exact = pg.robust_quality_in_scene(scene, grasp, mu=0.5)  # zero sigmas: the grasp itself
    assert exact.epsilon_mean[0] == pg.ferrari_canny(grasp.contacts, object_radius=radius).epsilon
    with pytest.raises(pg.InvalidInputError, match="free_object"):
        fixed = pg.load_scene("cylinder")
        pg.robust_quality_in_scene(fixed, fixed.close_hand(mu=0.5), mu=0.5)
