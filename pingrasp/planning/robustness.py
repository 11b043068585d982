"""Robustness of a hand grasp to the object's pose: the hand closes again on each moved object.

The perturbation is Dex-Net's object-pose robustness (:data:`~pingrasp.analysis.robust.
DEXNET_OBJECT_DEFAULTS`); it needs a scene and the hand's closing, so it sits with planning, above
the analysis stage whose batch scoring it uses.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .._validation import check_int, check_nonnegative
from ..analysis.batch import score_grasps
from ..analysis.robust import MAX_SAMPLES, RobustQuality, perturbed_object_poses
from ..core.grasp_batch import GraspBatch
from ..errors import InvalidInputError
from ..scene.scene import Scene
from ..scene.state import HandGrasp

__all__ = ["robust_quality_in_scene"]


def robust_quality_in_scene(
    scene: Scene,
    grasp: HandGrasp,
    *,
    mu: float,
    translation_sigma: float = 0.0,
    rotation_sigma: float = 0.0,
    samples: int = 25,
    seed: int | None = None,
    q_open: npt.ArrayLike | None = None,
    epsilon: bool = True,
) -> RobustQuality:
    """Closure and epsilon of a hand grasp when the object sits off its nominal pose (Dex-Net's
    object-pose robustness).

    The object's pose (a free-flyer: load the scene with ``free_object=True``) is perturbed by
    :func:`perturbed_object_poses`, and at each pose the hand closes again from ``q_open`` (as
    Dex-Net closes its fingers again, :meth:`~pingrasp.Scene.close_hand`); each sample's contacts
    are scored with the object's torque scale (1 / :attr:`~pingrasp.Scene.object_radius`). A
    sample where the open hand already touches the object, or that makes no contact, is not force
    closure. With both sigmas 0 the grasp's own contacts are scored: its verdict and epsilon come
    back exactly.

    Args:
        scene: the scene, with ``free_object=True``.
        grasp: the grasp (its ``q`` holds the object's nominal pose in its last 7 entries).
        mu: friction coefficient [-].
        translation_sigma, rotation_sigma: standard deviations of the pose's translation [m] and
            rotation vector [rad], in the object's frame (Dex-Net: 0.01 and 0.01).
        samples, seed: as in :func:`robust_quality`.
        q_open: the hand's open configuration to close from (default: the scene's neutral one).
        epsilon: compute the epsilon statistics.

    Returns:
        A :class:`RobustQuality` with one entry.
    """
    if not scene.free_object:
        raise InvalidInputError(
            "the object must be free to move: load the scene with free_object=True"
        )
    sigmas = (
        check_nonnegative(translation_sigma, "translation_sigma", "[m]"),
        check_nonnegative(rotation_sigma, "rotation_sigma", "[rad]"),
    )
    samples = check_int(samples, "samples", 1, MAX_SAMPLES)
    q0 = np.asarray(grasp.q, dtype=float)
    radius = scene.object_radius
    if not any(sigmas):
        sets = [grasp.contacts]
        count = 1
    else:
        start = scene.neutral() if q_open is None else np.array(q_open, dtype=float)
        poses = perturbed_object_poses(
            pin.XYZQUATToSE3(q0[-7:]),
            translation_sigma=sigmas[0],
            rotation_sigma=sigmas[1],
            samples=samples,
            seed=seed,
        )
        sets = []
        for pose in poses:
            q = start.copy()
            q[-7:] = pin.SE3ToXYZQUAT(pose)
            try:
                sets.append(scene.close_hand(q, mu=mu).contacts)
            except InvalidInputError:  # the open hand already touches the object there
                sets.append([])
        count = samples
    closure = np.zeros(count, dtype=bool)
    eps = np.zeros(count)
    failed = np.zeros(count, dtype=bool)
    index = [s for s, found in enumerate(sets) if found]
    if index:
        batch = GraspBatch.from_arrays(
            [[c.point for c in sets[s]] for s in index],
            [[c.normal for c in sets[s]] for s in index],
            mu=mu,
        )
        scores = score_grasps(batch, object_radius=radius, epsilon=epsilon, margin=False)
        closure[index] = scores.is_force_closure
        eps[index] = scores.epsilon
        failed[index] = scores.status == "failed"
    counted = ~failed
    p = float(closure[counted].mean()) if counted.any() else np.nan
    if epsilon and counted.any():
        mean = float(np.mean(eps[counted]))
        p5 = float(np.percentile(eps[counted], 5.0))
    else:
        mean = p5 = np.nan
    return RobustQuality(
        np.array([p]),
        np.array([mean]),
        np.array([p5]),
        np.array([1.0 / radius]),
        np.array([int(failed.sum())]),
        count,
        seed,
    )
