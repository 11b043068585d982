"""Internal forces, manipulable grasps and manipulability ellipsoids (MLS §5.4-5.5), worked.

1. The symmetric tripod: three point contacts with friction at 120 degrees around a circle of
   radius r, normals towards the centre. G is 6 x 9 of rank 6, so its null space has 3
   dimensions; the largest internal squeeze with total normal force 1 N pushes 1/3 N along each
   normal with no tangential part (by symmetry), printed beside the LP's answer.
2. Fingertips that move freely (J_h = c I): A = G G^T / c^2, so the velocity semi-axes are
   c / sigma_i(G) and the force semi-axes sigma_i(G) / c.
3. The three-finger hand on the cylinder: its hand Jacobian from Pinocchio, whether the grasp is
   manipulable (range(G^T) within range(J_h)), and its ellipsoids when it is.

    python examples/manipulation.py
    python examples/manipulation.py --mu 0.3 --radius 0.04 --object sphere
"""

from __future__ import annotations

import argparse

import numpy as np

import pingrasp as pg
from pingrasp.scene.scene import SHIPPED_OBJECTS


def tripod(radius: float, mu: float) -> list[pg.Contact]:
    angles = np.deg2rad([90.0, 210.0, 330.0])
    points = radius * np.c_[np.cos(angles), np.sin(angles), np.zeros(3)]
    return [pg.Contact.from_point_normal(p, -p / radius, "point_friction", mu) for p in points]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mu", type=float, default=0.5, help="friction coefficient [-]")
    parser.add_argument("--radius", type=float, default=0.05, help="tripod radius [m]")
    parser.add_argument("--c", type=float, default=2.0, help="fingertip gain of J_h = c I")
    parser.add_argument("--object", default="cylinder", choices=SHIPPED_OBJECTS)
    args = parser.parse_args(argv)
    np.set_printoptions(precision=4, suppress=True, linewidth=110)
    if not (args.mu > 0 and args.radius > 0 and args.c > 0):
        parser.error("--mu, --radius and --c must be > 0")

    contacts = tripod(args.radius, args.mu)
    internal = pg.internal_forces(contacts)
    normal_parts = internal.squeeze.reshape(3, 3)[:, 2]
    print("1. symmetric tripod")
    print(f"   null(G): {internal.basis.shape[1]} directions (rank G = {internal.rank})")
    print(f"   largest squeeze, normal parts: {normal_parts} N (closed form: 1/3 N each)")
    print(f"   |normal parts - 1/3| = {np.abs(normal_parts - 1 / 3).max():.2e}")
    tangential = np.linalg.norm(internal.squeeze.reshape(3, 3)[:, :2], axis=1)
    print(f"   tangential parts: {tangential} N (closed form: 0)")

    G = pg.grasp_map(contacts)
    ellipsoids = pg.manipulability_ellipsoids(G, args.c * np.eye(9))
    sigma = np.sort(np.linalg.svd(G, compute_uv=False))
    print(f"2. fingertips with J_h = {args.c:g} I")
    print(f"   velocity semi-axes {np.sort(ellipsoids.velocity_radii)}")
    print(f"   c / sigma_i(G)     {np.sort(args.c / sigma)}")
    print(f"   force semi-axes    {np.sort(ellipsoids.force_radii)}")
    print(f"   sigma_i(G) / c     {np.sort(sigma / args.c)}")
    error = max(
        np.abs(np.sort(ellipsoids.velocity_radii) - np.sort(args.c / sigma)).max(),
        np.abs(np.sort(ellipsoids.force_radii) - np.sort(sigma / args.c)).max(),
    )
    print(f"   |ellipsoids - closed form| = {error:.2e}")

    scene = pg.load_scene(args.object)
    grasp = scene.close_hand(mu=args.mu)
    G = pg.grasp_map(grasp.contacts)
    J = scene.hand_jacobian(grasp.q, grasp)
    manipulable = pg.is_manipulable(G, J)
    print(f"3. three-finger hand on the {args.object}: {len(grasp.contacts)} contacts")
    print(
        f"   G {G.shape[0]} x {G.shape[1]}, J_h {J.shape[0]} x {J.shape[1]}; manipulable: {manipulable}"
    )
    if manipulable:
        e = pg.manipulability_ellipsoids(G, J)
        print(f"   velocity semi-axes {e.velocity_radii} [per rad/s]")
        print(f"   force semi-axes    {e.force_radii} [per N m]")
    else:
        # The object twist the fingers can follow worst: the least-squares residual of
        # J_h qdot = G^T V over unit twists V (along G's right singular vectors).
        residuals = [
            np.linalg.norm(J @ np.linalg.lstsq(J, G.T @ V, rcond=None)[0] - G.T @ V)
            for V in np.linalg.svd(G)[0].T
        ]
        print(
            f"   range(G^T) is not within range(J_h) (rank {np.linalg.matrix_rank(J)}): some object "
            f"twists need contact velocities the fingers cannot make (worst least-squares residual "
            f"{max(residuals):.3f} per unit twist), so moving the object that way would break a "
            "contact (MLS Definition 5.4)"
        )


if __name__ == "__main__":
    main()
