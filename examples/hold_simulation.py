"""Does the grasp hold? Close the hand on an object and simulate DexGraspBench's test.

Gravity alone, then a push of ``--disturbance`` times the object's mass along each of +-x, +-y,
+-z of the world: Coulomb friction at every hand-object contact, contacts found by coal at each
step, solved by Pinocchio's ADMM. Printed per phase: whether it held, how far the object moved
and turned, the slip at the contacts and the normal force at the end.

    python examples/hold_simulation.py --object box --hand three_finger
"""

from __future__ import annotations

import argparse

import pingrasp as pg
from pingrasp.scene.scene import SHIPPED_OBJECTS


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--object", default="box", choices=SHIPPED_OBJECTS)
    parser.add_argument("--hand", default="three_finger", choices=("three_finger", "allegro"))
    parser.add_argument("--duration", type=float, default=0.3, help="length of each phase [s]")
    parser.add_argument("--mu", type=float, default=0.6)
    parser.add_argument("--disturbance", type=float, default=10.0, help="[m/s^2] times the mass")
    parser.add_argument("--mass", type=float, default=None, help="object mass [kg]")
    args = parser.parse_args(argv)
    scene = pg.load_scene(args.object, hand=args.hand, free_object=True)
    grasp = scene.close_hand(mu=args.mu)
    result = pg.simulate_hold(
        scene,
        grasp,
        duration=args.duration,
        mu=args.mu,
        disturbance=args.disturbance,
        object_mass=args.mass,
        stop_early=False,
    )
    print(
        f"{args.hand} on the {args.object}: {len(grasp.contacts)} contacts, mass "
        f"{result.mass:.3f} kg, push {result.disturbance:.2f} N, squeeze "
        f"{result.settings['squeeze']:.2f} N per contact"
    )
    print(
        f"{'phase':>8} {'held':>5} {'moved [mm]':>10} {'turned [deg]':>12} {'slip [mm]':>9} "
        f"{'normal [N]':>10}"
    )
    for phase in result.phases:
        name = "gravity" if phase.direction is None else _direction_name(phase.direction)
        normal = phase.normal_force[-1] if len(phase.normal_force) else 0.0
        print(
            f"{name:>8} {('yes' if phase.held else 'no'):>5} {phase.translation.max() * 1e3:10.2f} "
            f"{phase.rotation.max():12.2f} {phase.max_slip * 1e3:9.2f} {normal:10.2f}"
        )
    print(f"held: {result.held} ({result.steps} steps of {result.dt * 1e3:g} ms)")


def _direction_name(direction) -> str:
    axis = "xyz"[int(abs(direction).argmax())]
    return ("+" if direction.max() > 0 else "-") + axis


if __name__ == "__main__":
    main()
