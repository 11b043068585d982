"""Seed problem 3: the grasp map of a circle of radius r held by n frictionless fingers.

Layout (pingrasp.textbook.grasps): the circle lies in the y_o-z_o plane with x_o out of the page; contact i is
at the angle theta_i counter-clockwise from y_o, p_i = r (0, cos theta_i, sin theta_i), and every
contact frame has z along the inward normal and x = x_o. In closed form

    Ad^T_{g_oc} = [[R, 0], [p^ R, R]],  R = [[1, 0, 0], [0, -s, -c], [0, c, -s]],
    p^ R = r [[0, 1, 0], [s, 0, 0], [-c, 0, 0]],   c = cos theta, s = sin theta,

and the frictionless column (the seed's eq. 16) is Ad^T_{g_oc} e_3 = (0, -c, -s, 0, 0, 0): a force
through the centre, which is why frictionless fingers can never resist a torque about x_o.

    python examples/03_circle_grasp_map.py --r 0.05 --thetas 0 2.0944 4.1888
"""

from __future__ import annotations

import argparse

import numpy as np

import pingrasp as pg
from pingrasp.textbook.grasps import circle_contacts


def closed_form(r: float, theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    R = np.array([[1, 0, 0], [0, -s, -c], [0, c, -s]])
    pR = r * np.array([[0, 1, 0], [s, 0, 0], [-c, 0, 0]])
    return np.block([[R, np.zeros((3, 3))], [pR, R]])


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--r", type=float, default=1.0, help="radius [m]")
    parser.add_argument(
        "--thetas",
        type=float,
        nargs="+",
        default=[0.0, 2 * np.pi / 3, 4 * np.pi / 3],
        help="contact angles from y_o [rad]",
    )
    args = parser.parse_args(argv)
    np.set_printoptions(precision=4, suppress=True, linewidth=120)

    try:
        contacts = circle_contacts(args.r, args.thetas)
    except pg.PingraspError as exc:
        parser.error(str(exc))
    for theta, contact in zip(args.thetas, contacts, strict=True):
        W = pg.wrench_transform(contact.oMc)
        error = np.abs(W - closed_form(args.r, theta)).max()
        print(
            f"theta = {theta:.4f} rad: Ad^T_g_oc =\n{W + 0.0}\n|library - closed form| = {error:.2e}\n"
        )
    G = pg.grasp_map(contacts)
    print(
        f"G (frictionless), shape {G.shape[0]} x {G.shape[1]}; column i = (0, -cos, -sin, 0, 0, 0):"
    )
    print(G + 0.0)  # + 0.0: no "-0."


if __name__ == "__main__":
    main()
