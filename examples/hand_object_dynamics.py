"""Hand-object dynamics: the grasp's KKT system against Pinocchio's contact dynamics.

The hand closes on a free-floating object; at that configuration, for a few velocities and joint
torques, pingrasp solves the grasp formulation (object: M_o Vdot + C_o = G f + F_ext; hand:
M_h qddot + C_h = tau - J_h^T f; constraint J_h qdot = G^T V_o) as one KKT system, and Pinocchio's
constraintDynamics solves the same with 3-D point contacts. The table prints both and their
differences. Last, the static case: tau = C_h + J_h^T f* with the optimal forces f* against gravity
holds the object still.

    python examples/hand_object_dynamics.py --object cylinder
"""

from __future__ import annotations

import argparse

import numpy as np

import pingrasp as pg
from pingrasp.dynamics import grasp_dynamics, holding_torques, pinocchio_contact_dynamics
from pingrasp.scene.scene import SHIPPED_OBJECTS


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--object", default="sphere", choices=SHIPPED_OBJECTS)
    parser.add_argument("--trials", type=int, default=4)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    scene = pg.load_scene(args.object, free_object=True)
    grasp = scene.close_hand()
    q, nv = grasp.q, scene.model.nv
    rng = np.random.default_rng(args.seed)

    print(
        f"{args.object}: {len(grasp.contacts)} fingertip contacts, model nv = {nv} (hand 8 + object 6)"
    )
    print(
        f"{'trial':>5} {'max |f| [N]':>12} {'max |qddot|':>12} {'|df| [N]':>10} {'|dqddot|':>10} {'|dVdot|':>10}"
    )
    for trial in range(args.trials):
        v = 0.3 * rng.normal(size=nv)
        tau = 0.2 * rng.normal(size=nv - 6)
        ours = grasp_dynamics(scene, q, v, tau, grasp)
        theirs = pinocchio_contact_dynamics(scene, q, v, tau, grasp)
        print(
            f"{trial:5d} {np.abs(ours.forces).max():12.4f} {np.abs(ours.qddot).max():12.4f} "
            f"{np.abs(ours.forces - theirs.forces).max():10.1e} "
            f"{np.abs(ours.qddot - theirs.qddot).max():10.1e} "
            f"{np.abs(ours.object_acceleration - theirs.object_acceleration).max():10.1e}"
        )

    weight = scene.gravity_wrench(q)
    hold = pg.optimal_contact_forces(grasp.contacts, weight)
    tau = holding_torques(scene, q, grasp, hold.forces)
    still = pinocchio_contact_dynamics(scene, q, np.zeros(nv), tau, grasp)
    print(f"\nstatic hold of {scene.object_inertia.mass * 1e3:.0f} g: tau = {tau.round(4)} N m")
    print(
        f"  Pinocchio accelerations: hand {np.abs(still.qddot).max():.1e}, "
        f"object {np.abs(still.object_acceleration).max():.1e}; "
        f"|f - f*| = {np.abs(still.forces - hold.forces).max():.1e} N"
    )


if __name__ == "__main__":
    main()
