"""Seed problem 6: a particle sliding on the parabola y = x^2, with a Lagrange multiplier.

Prints, for a few states, the multiplier lambda and the constraint force Gamma = A^T lambda in closed
form (eq. 43 and problem 6.5), next to Pinocchio's constrained forward dynamics (two prismatic joints,
the constraint Jacobian A and drift Adot qdot; Pinocchio's lambda has the opposite sign); then a
plot-free trace of a simulation with Baumgarte stabilisation, with its constraint drift and energy
error.

    python examples/06_parabola_lagrange.py --mass 0.5 --duration 5
"""

from __future__ import annotations

import argparse

import numpy as np
import pinocchio as pin

import pingrasp as pg
from pingrasp.textbook.lagrange import ParticleOnParabola


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mass", type=float, default=0.5, help="m [kg]")
    parser.add_argument("--gravity", type=float, default=9.81, help="g [m/s^2]")
    parser.add_argument("--duration", type=float, default=5.0, help="simulated time [s]")
    parser.add_argument("--x0", type=float, default=1.0, help="initial x [m], released at rest")
    args = parser.parse_args(argv)
    try:
        particle = ParticleOnParabola(args.mass, args.gravity)
        trajectory = particle.simulate([args.x0, args.x0**2], [0.0, 0.0], args.duration)
    except pg.PingraspError as exc:
        parser.error(str(exc))
    model = particle.pinocchio_model()
    data = model.createData()

    print("L = 1/2 m (xdot^2 + ydot^2) - m g y,  A(q) = [-2x, 1],  Adot qdot = -2 xdot^2")
    print("lambda = -m (g + 2 xdot^2) / (1 + 4 x^2)   (Upsilon = 0)\n")
    print(
        f"{'x':>6} {'xdot':>6} {'lambda [N]':>12} {'Gamma_x':>10} {'Gamma_y':>10} {'-lambda_pin':>12} {'|diff|':>9}"
    )
    for x, xdot in [(0.0, 0.0), (0.5, 0.0), (1.0, 1.0), (-0.7, 2.0), (1.5, -0.5)]:
        q, qdot = np.array([x, x * x]), np.array([xdot, 2 * x * xdot])
        lam = particle.multiplier(q, qdot)
        gamma = particle.constraint_force(q, qdot)
        pin.forwardDynamics(
            model,
            data,
            q,
            qdot,
            np.zeros(2),
            particle.A(q),
            particle.constraint.drift(q, qdot),
            0.0,
        )
        ref = -data.lambda_c[0]
        print(
            f"{x:6.2f} {xdot:6.2f} {lam:12.6f} {gamma[0]:10.5f} {gamma[1]:10.5f} {ref:12.6f} {abs(lam - ref):9.1e}"
        )

    print(
        f"\nSimulation: m = {args.mass} kg released at x = {args.x0} m, RK4, dt = 1 ms, Baumgarte alpha = 20/s"
    )
    print(f"{'t [s]':>6} {'x [m]':>9} {'y [m]':>9} {'|y - x^2| [m]':>14} {'E - E0 [J]':>12}")
    stride = max(1, len(trajectory.times) // 10)
    for i in range(0, len(trajectory.times), stride):
        x, y = trajectory.q[i]
        print(
            f"{trajectory.times[i]:6.2f} {x:9.5f} {y:9.5f} {trajectory.constraint_drift[i]:14.2e} "
            f"{trajectory.energy_error[i]:12.2e}"
        )
    print(
        f"max constraint drift {trajectory.constraint_drift.max():.2e} m (bound 1e-8), "
        f"max energy error {np.abs(trajectory.energy_error).max():.2e} J (bound 1e-6)"
    )


if __name__ == "__main__":
    main()
