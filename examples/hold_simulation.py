"""Does the grasp hold? Close the hand on an object and simulate DexGraspBench's test.

For each push (10 m/s^2 times the object's 100 g along -x, +x, -y, +y, -z, +z of the world): from
the pregrasp, the fingers' targets move to the grasp and to the squeeze, then the push lasts
``--duration``; Coulomb friction at every hand-object contact (Pinocchio's ADMM on coal's contacts,
or MuJoCo). ``--protocol gravity`` adds gravity along the world's -z, alone first. Printed per
phase: whether it held, how far the object moved and turned, the slip and the normal force.

    python examples/hold_simulation.py --object box --hand three_finger [--engine mujoco]
"""

from __future__ import annotations

import argparse

import pingrasp as pg
from pingrasp.scene.scene import SHIPPED_OBJECTS


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--object", default="box", choices=SHIPPED_OBJECTS)
    parser.add_argument("--hand", default="three_finger", choices=pg.SHIPPED_HANDS)
    parser.add_argument("--protocol", default="dexgraspbench", choices=pg.PROTOCOLS)
    parser.add_argument("--engine", default="pinocchio", choices=pg.ENGINES)
    parser.add_argument("--duration", type=float, default=2.0, help="length of each push [s]")
    parser.add_argument("--mu", type=float, default=0.6)
    parser.add_argument("--mass", type=float, default=0.1, help="object mass [kg]")
    args = parser.parse_args(argv)
    scene = pg.load_scene(args.object, hand=args.hand, free_object=True)
    grasp = scene.close_hand(mu=args.mu)
    settings = pg.HoldSettings(
        push_duration=args.duration,
        check_interval=min(0.2, args.duration),
        mu=args.mu,
        object_mass=args.mass,
    )
    result = pg.simulate_hold(
        scene,
        grasp,
        protocol=args.protocol,
        engine=args.engine,
        settings=settings,
        stop_early=False,
    )
    print(
        f"{args.hand} on the {args.object} ({args.protocol}, {args.engine}): "
        f"{len(grasp.contacts)} contacts, mass {result.mass:.3f} kg, push {result.push:.2f} N"
    )
    print(
        f"{'phase':>8} {'held':>5} {'moved [mm]':>10} {'turned [deg]':>12} {'slip [mm]':>9} "
        f"{'normal [N]':>10}"
    )
    for phase in result.phases:
        name = phase.name
        normal = phase.normal_force[-1] if len(phase.normal_force) else 0.0
        print(
            f"{name:>8} {('yes' if phase.held else 'no'):>5} {phase.translation.max() * 1e3:10.2f} "
            f"{phase.rotation.max():12.2f} {phase.max_slip * 1e3:9.2f} {normal:10.2f}"
        )
    print(f"held: {result.held} ({result.steps} steps of {settings.dt * 1e3:g} ms)")


if __name__ == "__main__":
    main()
