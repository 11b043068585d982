"""Seed problem 2: the grasp map of a rectangle of sides l and 2l held by three fingers.

Layout (the seed's figure is missing; see pingrasp.textbook.grasps): the long side 2l runs along x_o, the short
side l along y_o, z_o out of the page, o at the centre. Fingers touch the side centres: c1 left
(-l, 0), c2 top (0, l/2), c3 right (l, 0); the fourth contact of part 3 is the bottom (0, -l/2).
Each contact frame has z along the inward normal and x out of the page.

Prints Ad^T_{g_oc_i} (the seed's notation for the wrench transform [[R, 0], [p^ R, R]]) for each
contact, the 6 x 9 grasp map for point contacts with friction, and the shape with a fourth contact.

    python examples/02_rectangle_grasp_map.py --l 0.1
"""

from __future__ import annotations

import argparse

import numpy as np

import pingrasp as pg
from pingrasp.textbook.grasps import rectangle_contacts


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--l", type=float, default=1.0, help="short side of the rectangle [m]")
    args = parser.parse_args(argv)
    np.set_printoptions(precision=4, suppress=True, linewidth=120)

    try:
        contacts = rectangle_contacts(
            args.l, ("left", "top", "right"), contact_model="point_friction"
        )
    except pg.PingraspError as exc:
        parser.error(str(exc))
    for i, contact in enumerate(contacts, start=1):
        print(f"c{i}: point {contact.point}, inward normal {contact.normal}")
        print(f"Ad^T_g_oc{i} =\n{pg.wrench_transform(contact.oMc) + 0.0}\n")  # + 0.0: no "-0."

    G = pg.grasp_map(contacts)
    print(f"G (point contacts with friction), shape {G.shape[0]} x {G.shape[1]}:\n{G + 0.0}\n")
    print(f"rank G = {np.linalg.matrix_rank(G)}")

    four = rectangle_contacts(
        args.l, ("left", "top", "right", "bottom"), contact_model="point_friction"
    )
    G4 = pg.grasp_map(four)
    print(f"With a fourth contact (bottom): G has shape {G4.shape[0]} x {G4.shape[1]}")


if __name__ == "__main__":
    main()
