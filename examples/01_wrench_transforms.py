"""Seed problem 1: the wrench transform of eq. (4) is Ad^T of g_ab^{-1} (eq. 6).

For a pose g_ab (random, or given with --rpy/--p), prints the matrix of eq. (4), compares it with the
transpose of the adjoint of g_ab^{-1} and with Pinocchio's action on a force, and checks the hint
(R p)^ = R p^ R^T and the invariance of power F . V.

    python examples/01_wrench_transforms.py --seed 1
    python examples/01_wrench_transforms.py --rpy 0 0 1.5708 --p 1 0 0
"""

from __future__ import annotations

import argparse

import numpy as np
import pinocchio as pin

import pingrasp as pg


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0, help="seed of the random pose and wrench")
    parser.add_argument("--rpy", type=float, nargs=3, help="roll, pitch, yaw of R_ab [rad]")
    parser.add_argument("--p", type=float, nargs=3, help="p_ab [m]")
    args = parser.parse_args(argv)

    rng = np.random.default_rng(args.seed)
    R = pin.rpy.rpyToMatrix(*args.rpy) if args.rpy else pin.exp3(rng.normal(size=3))
    p = np.array(args.p) if args.p else rng.normal(size=3)
    aMb = pin.SE3(R, p)
    F_b = rng.normal(size=6)
    V_b = rng.normal(size=6)

    np.set_printoptions(precision=4, suppress=True, linewidth=120)
    W = pg.wrench_transform(aMb)
    print("g_ab: R_ab =\n", R, "\n      p_ab =", p)
    print("\nEq. (4): [[R, 0], [p^ R, R]] =\n", W)
    print(
        "\nEq. (6): |eq.(4) - Ad(g_ab^-1)^T|      =", np.abs(W - pg.adjoint(aMb.inverse()).T).max()
    )
    print(
        "Hint:    |(R p)^ - R p^ R^T|            =",
        np.abs(pg.hat(R @ p) - R @ pg.hat(p) @ R.T).max(),
    )

    F_a = pg.transform_wrench(aMb, F_b)
    V_a = pg.adjoint(aMb) @ V_b
    print("\nF_b =", F_b, "\nF_a =", F_a, "(aMb.act(pin.Force(F_b)))")
    print("|F_a - eq.(4) F_b|                      =", np.abs(F_a - W @ F_b).max())
    print(f"Power: F_a . V_a = {F_a @ V_a:.12f},  F_b . V_b = {F_b @ V_b:.12f}")


if __name__ == "__main__":
    main()
