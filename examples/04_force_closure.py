"""Seed problem 4: force closure, positive span, and the quality of a grasp.

Prints, in order:

- 4.1: a gallery of planar frictionless grasps (the seed's figure is missing; the layouts are in
  pingrasp.textbook.grasps.planar_gallery), each with its verdict and, when it is not force closure, a wrench
  (f_x, f_y, tau_z) it cannot resist;
- 4.2: the shape of G for n frictionless contacts (6 x n);
- 4.3-4.4: positive span, and why a 3-D body needs 7 frictionless fingers: 6 random ones never
  give force closure, the 7 of pingrasp.textbook.grasps.box_seven_contacts do;
- the exact Coulomb cones deciding where 8-edge pyramids cannot;
- the quality of a three-finger grasp: margin, Ferrari-Canny epsilon, singular values of G, and the
  smallest contact forces that hold 1 kg against gravity.

    python examples/04_force_closure.py --trials 100
"""

from __future__ import annotations

import argparse

import numpy as np

import pingrasp as pg
from pingrasp.textbook.grasps import (
    box_seven_contacts,
    circle_contacts,
    planar_gallery,
    tilted_tripod,
)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=200, help="random 6-finger grasps to try")
    parser.add_argument("--mu", type=float, default=0.5, help="friction coefficient [-]")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.trials < 1 or args.mu < 0:
        parser.error("--trials must be >= 1 and --mu >= 0")
    np.set_printoptions(precision=3, suppress=True)

    print("Problem 4.1: planar frictionless grasps (wrench space f_x, f_y, tau_z)")
    for name, contacts, why in planar_gallery():
        result = pg.force_closure(contacts, planar=True)
        verdict = "force closure" if result.is_force_closure else "NOT force closure"
        print(f"  {name}: {verdict} ({result.status}); {why}")
        if not result.is_force_closure:
            print(f"      cannot resist the wrench {result.unresisted_wrench + 0.0}")

    G = pg.grasp_map(circle_contacts(0.05, np.linspace(0.0, 5.0, 5)))
    print(f"\nProblem 4.2: 5 frictionless contacts give G of shape {G.shape[0]} x {G.shape[1]}")

    rng = np.random.default_rng(args.seed)
    basis = rng.normal(size=(6, 6))
    closing = -basis.sum(axis=0, keepdims=True)
    print("\nProblem 4.3-4.4: positive span in R^6")
    print(f"  6 independent vectors positively span R^6: {pg.positively_spans(basis)}")
    spans = pg.positively_spans(np.vstack([basis, closing]))
    print(f"  ... with v7 = -(v1 + ... + v6) added: {spans}")
    closures = 0
    for _ in range(args.trials):
        points = rng.normal(size=(6, 3))
        normals = -points + 0.5 * rng.normal(size=(6, 3))
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        contacts = [
            pg.Contact.from_point_normal(p, n, "frictionless", 0.0)
            for p, n in zip(points, normals, strict=True)
        ]
        closures += pg.force_closure(contacts).is_force_closure
    print(
        f"  random 6-finger frictionless grasps that are force closure: {closures} of {args.trials}"
    )
    box = pg.force_closure(box_seven_contacts())
    print(
        f"  the 7-finger frictionless box grasp: force closure = {box.is_force_closure}, "
        f"margin = {box.margin:.4f}"
    )

    print("\nExact Coulomb cones: fingers tilted by beta need tan(beta) < mu")
    for factor in (0.99, 1.01):
        contacts = tilted_tripod(np.arctan(factor * args.mu), args.mu)
        pyramid = pg.force_closure(contacts, cone="pyramid", cone_edges=8)
        exact = pg.force_closure(contacts, cone="exact")
        print(
            f"  tan(beta) = {factor:.2f} mu: 8-edge pyramid says {pyramid.is_force_closure}, "
            f"exact cones say {exact.is_force_closure} (decided with {exact.cone_edges} edges)"
        )

    contacts = tilted_tripod(0.2, args.mu)
    closure = pg.force_closure(contacts)
    l1 = pg.ferrari_canny(contacts)  # torque scale "object": 1 / max |p| without an object
    scale = l1.torque_scale
    linf = pg.ferrari_canny(contacts, torque_scale=scale, norm="Linf")
    forces = pg.optimal_contact_forces(contacts, [0.0, 0.0, -9.81, 0.0, 0.0, 0.0])
    print(f"\nQuality of a three-finger grasp of a 5 cm sphere (beta = 0.2 rad, mu = {args.mu}):")
    print(
        f"  epsilon L1 = {l1.epsilon:.4f} N, epsilon Linf = {linf.epsilon:.4f} N (torque scale "
        f"{scale:.0f} 1/m); depth of closure (margin) {closure.margin:.4f}"
    )
    print(
        f"  sigma_min(G) = {pg.min_singular_value(contacts, torque_scale=scale):.4f}, "
        f"isotropy = {pg.isotropy(contacts, torque_scale=scale):.4f}"
    )
    print(
        f"  holding 1 kg: feasible = {forces.feasible}, |f| = {forces.norm:.3f} N, "
        f"normal forces = {forces.forces[2::3]} N"
    )


if __name__ == "__main__":
    main()
