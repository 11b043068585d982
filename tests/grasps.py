"""Grasps shared by the tests: random spatial grasps, planar grasps, the tilted tripod."""

from __future__ import annotations

import numpy as np

import pingrasp as pg


def random_grasp(
    rng: np.random.Generator, n: int, contact_model: str, mu: float = 0.5
) -> list[pg.Contact]:
    points = rng.normal(size=(n, 3))
    points *= 0.05 / np.linalg.norm(points, axis=1, keepdims=True)
    normals = -points / 0.05 + 0.4 * rng.normal(size=(n, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return [
        pg.Contact.from_point_normal(p, m, contact_model, mu, 0.002)
        for p, m in zip(points, normals, strict=True)
    ]


def planar(points, normals, contact_model="frictionless", mu=0.0):
    return [
        pg.Contact.from_point_normal([*p, 0.0], [*n, 0.0], contact_model, mu)
        for p, n in zip(points, normals, strict=True)
    ]


def tilted_tripod(beta: float, mu: float) -> list[pg.Contact]:
    """The seed's tilted tripod (pingrasp.textbook.grasps.tilted_tripod), turned by 0.3 rad so that no
    contact lies on an axis."""
    return pg.textbook.grasps.tilted_tripod(beta, mu, phase=0.3)


def random_batch(num: int, n: int, seed: int, noise: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
    """``num`` random grasps of ``n`` contacts on a 5 cm sphere, inward normals tilted by ``noise``:
    points and unit normals (num, n, 3)."""
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(num, n, 3))
    points *= 0.05 / np.linalg.norm(points, axis=2, keepdims=True)
    normals = -points / 0.05 + noise * rng.normal(size=points.shape)
    return points, normals / np.linalg.norm(normals, axis=2, keepdims=True)


def dexgraspbench_qpos(palm, joints):
    """A palm pose (``pin.SE3``) and a scene configuration's hand joints as DexGraspBench's
    ``*_qpos``: ``[x, y, z, qw, qx, qy, qz]`` then the joints (the object's 7 left off)."""
    import pinocchio as pin

    x, y, z, qx, qy, qz, qw = pin.SE3ToXYZQUAT(palm)
    return np.r_[x, y, z, qw, qx, qy, qz, joints[:-7]]
