"""The three-finger hand closes on each shipped object: contacts, grasp map, closure and quality.

For each object (box, cylinder, sphere, bottle) the hand closes from the open pose until its
fingertips touch (coal distance queries on the URDF collision geometry); the contacts come out in the
object frame, and pingrasp prints them, the grasp map G (seed eq. 13), the force-closure verdict with
its depth of closure, the Ferrari-Canny epsilon and the smallest forces that hold the object against
gravity, all from one ``pg.analyze_grasp`` call.

    python examples/hand_grasp.py
    python examples/hand_grasp.py --objects sphere --mu 0.3 --model soft_finger
"""

from __future__ import annotations

import argparse

import numpy as np

import pingrasp as pg
from pingrasp.scene.scene import SHIPPED_OBJECTS


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--objects", nargs="+", default=list(SHIPPED_OBJECTS), help="objects to grasp"
    )
    parser.add_argument("--mu", type=float, default=0.5, help="friction coefficient [-]")
    parser.add_argument("--model", default="point_friction", help="contact model")
    parser.add_argument("--torsion-mu", type=float, default=0.002, help="soft-finger torsion [m]")
    parser.add_argument("--show-g", action="store_true", help="print the grasp map G")
    args = parser.parse_args(argv)
    np.set_printoptions(precision=4, suppress=True, linewidth=110)

    for name in args.objects:
        try:
            scene = pg.load_scene(name)
            grasp = scene.close_hand(
                contact_model=args.model, mu=args.mu, torsion_mu=args.torsion_mu
            )
        except pg.PingraspError as exc:
            parser.error(str(exc))
        print(
            f"== {name}: fingers touching {', '.join(grasp.fingers) or 'none'}"
            + (f"; missed {', '.join(grasp.missed)}" if grasp.missed else "")
            + (f"; blocked {', '.join(grasp.blocked)}" if grasp.blocked else "")
        )
        print("   q =", grasp.q)
        for finger, contact in zip(grasp.fingers, grasp.contacts, strict=True):
            gap = grasp.scene_contacts.distances[finger] * 1e3
            print(
                f"   {finger:>5}: point {contact.point} m, inward normal {contact.normal}, gap {gap:.3f} mm"
            )
        if not grasp.contacts:
            continue
        # The demo's pipeline in one call: closure, epsilon, holding forces, Pinocchio's check.
        report = pg.analyze_grasp(scene, grasp)
        G = pg.grasp_map(grasp.contacts)
        print(f"   G: {G.shape[0]} x {G.shape[1]}, rank {report.grasp_map_rank}")
        if args.show_g:
            print(G + 0.0)
        closure, epsilon, hold = report.closure, report.epsilon, report.holding
        print(
            f"   epsilon {epsilon.epsilon:.4f} N (L1, torque scale 1/{1 / epsilon.torque_scale:.3f} m); "
            f"force closure: {closure.is_force_closure} ({closure.status}), depth {closure.margin:.4f}"
        )
        if not closure.is_force_closure:
            print(f"   unresisted wrench: {closure.unresisted_wrench}")
        mass = scene.object_inertia.mass
        if hold.feasible:
            print(f"   holding its {mass * 1e3:.0f} g against gravity: |f| = {hold.norm:.3f} N")
        else:
            print(
                f"   cannot hold its {mass * 1e3:.0f} g against gravity (certificate {hold.certificate})"
            )
        if report.dynamics is not None and report.dynamics.skipped is None:
            print(
                f"   Pinocchio's contact dynamics with those forces' torques: max acceleration "
                f"{report.dynamics.max_acceleration:.1e}"
            )


if __name__ == "__main__":
    main()
