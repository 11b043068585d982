"""The Allegro hand (from example-robot-data) closes on the shipped objects: a whole-hand grasp.

Each finger closes along its synergy (GraspIt!'s autoGrasp): a phalanx that touches the object stops
the joints before it and the joints beyond keep closing, so phalanges and fingertips both hold. For
each object pingrasp prints, per finger, whether it touched and with which links, then the closure
verdict, epsilon and the smallest forces that hold the object against gravity.

    python examples/allegro_grasp.py
    python examples/allegro_grasp.py --objects cylinder --mu 0.3 --convex
"""

from __future__ import annotations

import argparse

import pingrasp as pg
from pingrasp.scene.scene import SHIPPED_OBJECTS


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", nargs="+", default=list(SHIPPED_OBJECTS), help="objects")
    parser.add_argument("--hand", default="allegro", help="a shipped hand or a hand URDF")
    parser.add_argument("--mu", type=float, default=0.5, help="friction coefficient [-]")
    parser.add_argument("--convex", action="store_true", help="use meshes through their hulls")
    args = parser.parse_args(argv)
    for name in args.objects:
        try:
            scene = pg.load_scene(name, hand=args.hand, convex=args.convex)
            grasp = scene.close_hand(mu=args.mu)
        except pg.PingraspError as exc:
            parser.error(str(exc))
        print(f"== {args.hand} on the {name} ({scene.object_geometry})")
        sc = grasp.scene_contacts
        for finger, status in grasp.finger_status.items():
            links = sorted(
                {link for f, link in zip(sc.fingers, sc.links, strict=True) if f == finger}
            )
            print(f"   {finger:>7}: {status:<8} {', '.join(links)}")
        if not grasp.contacts:
            continue
        closure = pg.force_closure(grasp.contacts)
        eps = pg.ferrari_canny(grasp.contacts, object_radius=scene.object_radius)
        hold = pg.optimal_contact_forces(grasp.contacts, scene.gravity_wrench(grasp.q))
        mass = scene.object_inertia.mass * 1e3
        print(
            f"   {len(grasp.contacts)} contacts; force closure: "
            f"{'yes' if closure.is_force_closure else 'no'} ({closure.status}); "
            f"epsilon {eps.epsilon:.4f} N (torque scale {eps.torque_scale:.1f} 1/m)"
        )
        if hold.feasible:
            print(f"   holds its {mass:.0f} g with |f| = {hold.norm:.3f} N")
        else:
            print(f"   cannot hold its {mass:.0f} g within the friction cones")


if __name__ == "__main__":
    main()
