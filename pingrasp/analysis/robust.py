"""Robust grasp quality: closure and epsilon under uncertain contacts and friction.

A grasp planned on a model is executed on a real object: the contacts land a few millimetres off,
the surface normals are off by a little, and nobody knows mu to better than about 0.1. Dex-Net's
robust metrics (Mahler et al., 2016-2017) therefore average a quality over Gaussian perturbations of
the grasp; :func:`robust_quality` does the same, batched on pingrasp's exact kernels:

- contact positions :math:`p_i + \\delta_i`, :math:`\\delta_i \\sim N(0, \\sigma_p^2 I)` [m];
- contact frames (so normals *and* pyramid edges) turned by :math:`\\exp(\\hat\\omega_i)`, with
  :math:`\\omega_i` a tangential rotation vector whose two components are :math:`N(0, \\sigma_n^2)`
  [rad] (the normal then tilts by about :math:`\\sigma_n`);
- one :math:`\\mu + N(0, \\sigma_\\mu^2)` per sample, clipped at 0 [-].

For each grasp it reports the probability of force closure and the mean and 5th percentile of
epsilon (L1, at the grasp's torque scale of :mod:`pingrasp.core.scaling`, fixed before perturbing). With
every sigma 0 it gives the deterministic verdict and epsilon exactly (no sampling).

:func:`closure_tolerances` gives, from epsilon alone, perturbations that a force-closure grasp
provably survives: if every primitive wrench moves by less than :math:`\\epsilon` (scaled
coordinates) the support function of the wrench hull drops by less than :math:`\\epsilon` in every
direction, so the origin stays inside. Bounding how far a position error r, a frame rotation
:math:`\\theta` or a friction error :math:`\\Delta\\mu` moves a primitive wrench
:math:`w = [f; s\\, p \\times f]` (:math:`\\|f\\| = \\sqrt{1 + \\mu^2}` for the inscribed pyramid's
edges, s the torque scale):

.. math::

    r < \\frac{\\epsilon}{s\\sqrt{1 + \\mu^2}}, \\qquad
    \\theta < \\frac{\\epsilon}{\\sqrt{1 + \\mu^2}\\sqrt{1 + s^2 \\max_i\\|p_i\\|^2}}, \\qquad
    |\\Delta\\mu| < \\frac{\\epsilon}{\\sqrt{1 + s^2 \\max_i\\|p_i\\|^2}},

each alone (position error per contact, in any direction; rotation of each contact frame by at
most :math:`\\theta`). These are sufficient conditions: the tests check that no sampled
perturbation within them loses closure (the Monte-Carlo radius is never below the bound).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .._processes import Executor
from .._validation import as_array, check_int, check_nonnegative, check_seed
from ..core.contact import ContactModel
from ..core.grasp import batch_contact_rotations
from ..core.grasp_batch import GraspBatch, refuse_given_twice, split_per_grasp
from ..core.scaling import TORQUE_SCALE_RULE, torque_scales
from ..errors import InvalidInputError, ShapeError
from .batch import CHUNK_SIZE, score_grasps

__all__ = [
    "DEXNET_DEFAULTS",
    "DEXNET_OBJECT_DEFAULTS",
    "ClosureTolerance",
    "RobustQuality",
    "closure_tolerances",
    "perturbed_grasps",
    "perturbed_object_poses",
    "robust_quality",
]

#: Dex-Net's defaults for its robust metrics (contact translation 5 mm, rotation 0.001 rad, mu
#: sigma 0.1, 25 samples), as keyword arguments of :func:`robust_quality` (read-only).
DEXNET_DEFAULTS: Mapping[str, float | int] = MappingProxyType(
    {"position_sigma": 0.005, "normal_sigma": 0.001, "mu_sigma": 0.1, "samples": 25}
)

#: Dex-Net's defaults for the object's pose relative to the gripper (translation 1 cm, rotation
#: 0.01 rad, 25 samples), as keyword arguments of
#: :func:`pingrasp.planning.robustness.robust_quality_in_scene`.
DEXNET_OBJECT_DEFAULTS: Mapping[str, float | int] = MappingProxyType(
    {"translation_sigma": 0.01, "rotation_sigma": 0.01, "samples": 25}
)

#: Most samples per grasp.
MAX_SAMPLES = 10_000


@dataclass(frozen=True, eq=False)
class RobustQuality:
    """Closure and epsilon of a batch of grasps under perturbations (see the module docstring).

    Attributes:
        p_force_closure: fraction of the samples that are force closure (B,) [-].
        epsilon_mean: mean epsilon over the samples (0 for those not force closure) (B,) [N].
        epsilon_p5: 5th percentile of epsilon over the samples (B,) [N].
        torque_scale: each grasp's torque scale, the same for all its samples (B,) [1/m].
        failed: samples whose closure LP no solver solved, left out of the statistics (B,).
        samples: samples per grasp (1 when every sigma is 0).
        seed: the seed the perturbations were drawn with.
    """

    p_force_closure: np.ndarray
    epsilon_mean: np.ndarray
    epsilon_p5: np.ndarray
    torque_scale: np.ndarray
    failed: np.ndarray
    samples: int
    seed: int | None


def _rotations(omega: np.ndarray) -> np.ndarray:
    """exp(hat(omega)) for rotation vectors (..., 3) [rad]: Rodrigues' formula, vectorised (``pin.exp3``
    takes one vector at a time; the tests compare the two)."""
    angle = np.linalg.norm(omega, axis=-1)[..., None, None]
    small = angle < 1e-8
    safe = np.where(small, 1.0, angle)
    K = np.zeros((*omega.shape[:-1], 3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -omega[..., 2], omega[..., 1], -omega[..., 0]
    K[..., 1, 0], K[..., 2, 0], K[..., 2, 1] = omega[..., 2], -omega[..., 1], omega[..., 0]
    a = np.where(small, 1.0 - angle**2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - angle**2 / 24.0, (1.0 - np.cos(safe)) / safe**2)
    return np.eye(3) + a * K + b * (K @ K)


def perturbed_grasps(
    points: npt.ArrayLike,
    inward_normals: npt.ArrayLike,
    *,
    mu: float,
    mu_sigma: float = 0.0,
    position_sigma: float = 0.0,
    normal_sigma: float = 0.0,
    samples: int = 25,
    seed: int | None = None,
    x_axes: npt.ArrayLike | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The perturbed grasps :func:`robust_quality` scores, sample-major per grasp.

    Returns:
        ``(points, normals, x_axes, mu)`` of shapes (B * S, n, 3), (B * S, n, 3), (B * S, n, 3)
        and (B * S,): sample s of grasp b is row ``b * S + s``. The x axes are the original contact
        frames' x axes turned with their normals, so the pyramids turn with the frames.
    """
    points = as_array(points, (None, None, 3), "points")
    normals = as_array(inward_normals, points.shape, "inward_normals")
    samples = check_int(samples, "samples", 1, MAX_SAMPLES)
    rng = np.random.default_rng(None if seed is None else check_seed(seed))
    num, n, _ = points.shape
    rotations = batch_contact_rotations(normals, x_axes)  # (B, n, 3, 3): [x, y, normal]
    # Tangential rotation vectors in each contact frame, mapped to the object frame.
    local = np.zeros((num, samples, n, 3))
    local[..., :2] = normal_sigma * rng.standard_normal((num, samples, n, 2))
    omega = np.einsum("bnij,bsnj->bsni", rotations, local)
    turned = _rotations(omega) @ rotations[:, None]  # (B, S, n, 3, 3)
    moved = points[:, None] + position_sigma * rng.standard_normal((num, samples, n, 3))
    mus = np.maximum(mu + mu_sigma * rng.standard_normal((num, samples)), 0.0)
    return (
        moved.reshape(num * samples, n, 3),
        turned[..., :, 2].reshape(num * samples, n, 3),
        turned[..., :, 0].reshape(num * samples, n, 3),
        mus.reshape(num * samples),
    )


def robust_quality(
    points: npt.ArrayLike | GraspBatch,
    inward_normals: npt.ArrayLike | None = None,
    *,
    mu: float | None = None,
    mu_sigma: float = 0.0,
    position_sigma: float = 0.0,
    normal_sigma: float = 0.0,
    samples: int = 25,
    seed: int | None = None,
    contact_model: ContactModel | str | None = None,
    cone: str = "exact",
    cone_edges: int | None = None,
    torsion_mu: float | None = None,
    torque_scale: float | np.ndarray | str = TORQUE_SCALE_RULE,
    object_radius: float | None = None,
    epsilon: bool = True,
    x_axes: npt.ArrayLike | None = None,
    executor: Executor | None = None,
    chunk_size: int = CHUNK_SIZE,
) -> RobustQuality:
    """Probability of force closure and epsilon statistics of each grasp under perturbations.

    All samples of all grasps are scored in one :func:`~pingrasp.score_grasps` batch (compiled
    closure kernel; the compiled expanding polytope for the epsilon of the force-closure samples).

    Args:
        points: contact points (B, n, 3) [m], object frame; or a :class:`~pingrasp.GraspBatch`
            of grasps of any contact counts, with its own normals, mu (the nominal one of each
            grasp), model, torsion_mu and x axes, whose qualities come back in its order.
        inward_normals: unit inward normals (B, n, 3) [-].
        mu: nominal friction coefficient [-] (required with arrays).
        mu_sigma: standard deviation of mu [-] (Dex-Net: 0.1).
        position_sigma: standard deviation of each coordinate of each contact position [m]
            (Dex-Net: 0.005).
        normal_sigma: standard deviation of each tangential component of each contact frame's
            rotation [rad] (Dex-Net: 0.001).
        samples: perturbations per grasp, 1 to 10,000.
        seed: seed of the perturbations (``numpy.random.default_rng``); None for fresh entropy.
        contact_model, cone, cone_edges, torsion_mu, x_axes: as in :func:`~pingrasp.score_grasps` (the
            exact cones by default; ``cone="pyramid"`` is the fastest).
        torque_scale, object_radius: the torque-scale rule (:mod:`pingrasp.core.scaling`), applied to
            the unperturbed grasps.
        epsilon: compute the epsilon statistics (one expanding polytope per force-closure sample:
            most of the time); with False they are NaN.
        executor, chunk_size: as in :func:`~pingrasp.score_grasps`.

    Returns:
        A :class:`RobustQuality`.
    """
    if isinstance(points, GraspBatch):
        refuse_given_twice(
            "robust_quality",
            inward_normals=inward_normals,
            mu=mu,
            contact_model=contact_model,
            torsion_mu=torsion_mu,
            x_axes=x_axes,
        )
        return _robust_batch(
            points,
            torque_scale,
            dict(
                mu_sigma=mu_sigma,
                position_sigma=position_sigma,
                normal_sigma=normal_sigma,
                samples=samples,
                seed=seed,
                cone=cone,
                cone_edges=cone_edges,
                object_radius=object_radius,
                epsilon=epsilon,
                executor=executor,
                chunk_size=chunk_size,
            ),
        )
    if mu is None:
        raise InvalidInputError("robust_quality needs mu, the nominal friction coefficient [-]")
    contact_model = ContactModel.POINT_FRICTION if contact_model is None else contact_model
    torsion_mu = 0.0 if torsion_mu is None else torsion_mu
    points = as_array(points, (None, None, 3), "points")
    normals = as_array(inward_normals, points.shape, "inward_normals")
    sigmas = [
        check_nonnegative(mu_sigma, "mu_sigma", "[-]"),
        check_nonnegative(position_sigma, "position_sigma", "[m]"),
        check_nonnegative(normal_sigma, "normal_sigma", "[rad]"),
    ]
    samples = check_int(samples, "samples", 1, MAX_SAMPLES)
    scales = torque_scales(torque_scale, points, object_radius=object_radius)
    options: dict[str, Any] = dict(
        contact_model=contact_model,
        cone=cone,
        cone_edges=cone_edges,
        torsion_mu=torsion_mu,
        epsilon=epsilon,
        margin=False,
        executor=executor,
        chunk_size=chunk_size,
    )
    num = points.shape[0]
    if not any(sigmas):  # deterministic: the unperturbed verdict and epsilon, exactly
        scores = score_grasps(points, normals, mu=mu, torque_scale=scales, x_axes=x_axes, **options)
        return RobustQuality(
            p_force_closure=scores.is_force_closure.astype(float),
            epsilon_mean=scores.epsilon.copy(),
            epsilon_p5=scores.epsilon.copy(),
            torque_scale=scales,
            failed=(scores.status == "failed").astype(np.int64),
            samples=1,
            seed=seed,
        )
    moved, turned, x, mus = perturbed_grasps(
        points,
        normals,
        mu=mu,
        mu_sigma=sigmas[0],
        position_sigma=sigmas[1],
        normal_sigma=sigmas[2],
        samples=samples,
        seed=seed,
        x_axes=x_axes,
    )
    scores = score_grasps(
        moved, turned, mu=mus, torque_scale=np.repeat(scales, samples), x_axes=x, **options
    )
    closure = scores.is_force_closure.reshape(num, samples)
    failed = (scores.status == "failed").reshape(num, samples)
    eps = np.where(failed, np.nan, scores.epsilon.reshape(num, samples))
    counted = samples - failed.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        p = np.where(counted > 0, (closure & ~failed).sum(axis=1) / counted, np.nan)
    all_failed = counted == 0
    if epsilon and not all_failed.all():
        mean = np.full(num, np.nan)
        p5 = np.full(num, np.nan)
        some = ~all_failed
        mean[some] = np.nanmean(eps[some], axis=1)
        p5[some] = np.nanpercentile(eps[some], 5.0, axis=1)
    else:
        mean = p5 = np.full(num, np.nan)
    return RobustQuality(p, mean, p5, scales, failed.sum(axis=1), samples, seed)


def _robust_batch(
    batch: GraspBatch, torque_scale: object, options: dict[str, Any]
) -> RobustQuality:
    """robust_quality of a GraspBatch: one call per contact count and mu, put back in order."""
    num = len(batch)
    scale_of = split_per_grasp(torque_scale, batch, "torque_scale")
    columns = {name: np.full(num, np.nan) for name in ("p", "mean", "p5", "scale")}
    failed = np.zeros(num, dtype=np.int64)
    samples = check_int(options["samples"], "samples", 1, MAX_SAMPLES)
    for group in batch.groups_by_mu:
        part = robust_quality(
            group.points,
            group.inward_normals,
            mu=float(group.mu[0]),
            contact_model=batch.contact_model,
            torsion_mu=batch.torsion_mu,
            x_axes=group.x_axes,
            torque_scale=scale_of(group.index),
            **options,
        )
        columns["p"][group.index] = part.p_force_closure
        columns["mean"][group.index] = part.epsilon_mean
        columns["p5"][group.index] = part.epsilon_p5
        columns["scale"][group.index] = part.torque_scale
        failed[group.index] = part.failed
        samples = part.samples
    return RobustQuality(
        columns["p"],
        columns["mean"],
        columns["p5"],
        columns["scale"],
        failed,
        samples,
        options["seed"],
    )


@dataclass(frozen=True, eq=False)
class ClosureTolerance:
    """Perturbations a force-closure grasp provably survives (see the module docstring).

    Attributes:
        epsilon: the grasp's epsilon (L1, at ``torque_scale``) (B,) [N].
        position: contact position error, per contact, in any direction (B,) [m].
        rotation: rotation of each contact frame (normal and pyramid) (B,) [rad].
        friction: error of mu, either sign (B,) [-].
        torque_scale: the torque scale of epsilon (B,) [1/m].
    """

    epsilon: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    friction: np.ndarray
    torque_scale: np.ndarray


def closure_tolerances(
    points: npt.ArrayLike | GraspBatch,
    inward_normals: npt.ArrayLike | None = None,
    *,
    mu: float | None = None,
    cone: str = "exact",
    cone_edges: int | None = None,
    torque_scale: float | np.ndarray | str = TORQUE_SCALE_RULE,
    object_radius: float | None = None,
    x_axes: npt.ArrayLike | None = None,
) -> ClosureTolerance:
    r"""The position, rotation and friction errors each grasp (B, n, 3) provably tolerates, from its
    epsilon (point contacts with friction; 0 for grasps that are not force closure), for the exact
    cones (the default) or the inscribed pyramids (``cone="pyramid"``, ``cone_edges``): every
    point of either set's section has :math:`\|f\| \le \sqrt{1 + \mu^2}`.

    ``points`` may be a :class:`~pingrasp.GraspBatch` of point contacts with friction (its own
    normals, mu and x axes; the tolerances come back in its order)."""
    if isinstance(points, GraspBatch):
        refuse_given_twice(
            "closure_tolerances", inward_normals=inward_normals, mu=mu, x_axes=x_axes
        )
        if points.contact_model is not ContactModel.POINT_FRICTION:
            raise InvalidInputError("closure_tolerances takes point contacts with friction")
        scale_of = split_per_grasp(torque_scale, points, "torque_scale")
        names = ("epsilon", "position", "rotation", "friction", "torque_scale")
        columns = {name: np.full(len(points), np.nan) for name in names}
        for group in points.groups_by_mu:
            part = closure_tolerances(
                group.points,
                group.inward_normals,
                mu=float(group.mu[0]),
                cone=cone,
                cone_edges=cone_edges,
                torque_scale=scale_of(group.index),
                object_radius=object_radius,
                x_axes=group.x_axes,
            )
            for name in names:
                columns[name][group.index] = getattr(part, name)
        return ClosureTolerance(**columns)
    if mu is None:
        raise InvalidInputError("closure_tolerances needs mu, the friction coefficient [-]")
    points = as_array(points, (None, None, 3), "points")
    if np.ndim(mu) != 0:
        raise ShapeError("mu", "a number", np.shape(mu))
    scores = score_grasps(
        points,
        inward_normals,
        mu=mu,
        cone=cone,
        cone_edges=cone_edges,
        torque_scale=torque_scale,
        object_radius=object_radius,
        x_axes=x_axes,
        margin=False,
    )
    if (scores.status == "failed").any():
        raise InvalidInputError(
            "the closure LP of some grasp did not solve, so no tolerance can be certified for it"
        )
    eps, s = scores.epsilon, scores.torque_scale
    edge = np.sqrt(1.0 + float(mu) ** 2)  # |f| of an inscribed pyramid edge (unit normal force)
    arm = np.sqrt(1.0 + (s * np.linalg.norm(points, axis=2).max(axis=1)) ** 2)
    return ClosureTolerance(
        epsilon=eps,
        position=eps / (s * edge),
        rotation=eps / (edge * arm),
        friction=eps / arm,
        torque_scale=s,
    )


def perturbed_object_poses(
    pose: pin.SE3,
    *,
    translation_sigma: float,
    rotation_sigma: float,
    samples: int,
    seed: int | None = None,
) -> list[pin.SE3]:
    """Poses ``pose * exp6([dt; dr])`` with dt ~ N(0, translation_sigma^2 I) [m] and
    dr ~ N(0, rotation_sigma^2 I) [rad]: the object moved in its own frame."""
    rng = np.random.default_rng(None if seed is None else check_seed(seed))
    steps = np.hstack(
        [
            translation_sigma * rng.standard_normal((samples, 3)),
            rotation_sigma * rng.standard_normal((samples, 3)),
        ]
    )
    return [pose * pin.exp6(pin.Motion(step)) for step in steps]
