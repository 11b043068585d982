"""Seed problem 5: the geometry of the sphere and the velocity of a contact frame along a path.

Prints, for the sphere chart of eq. (27), at a point (u, v): c_u, c_v and their dot product (5.1),
the first fundamental form I_p, the metric tensor M_p (eq. 31), the curvature tensor K_p and the
torsion form T_p (eq. 33), and the Gauss frame (a proper rotation; its z is the inward normal, since
c_u x c_v points into the sphere). Then, along the path of eq. (32), alpha(t) and alpha_dot(t)
(problem 5.4) and the body velocity of the contact frame from Theorem 1 (eq. 34-35), next to a
finite difference of the frame's placement with pin.log6. Last, a fingertip sphere rolling on the
sphere (Montana's equations): the gap between the two contact points after the roll.

    python examples/05_surface_kinematics.py --rho 0.05 --wu 0.4 --wv 1.3
    python examples/05_surface_kinematics.py --html path.html   # also draw the path (meshcat)
"""

from __future__ import annotations

import argparse
import contextlib
import io

import numpy as np
import pinocchio as pin

import pingrasp as pg
from pingrasp.textbook.surfaces import Sphere, roll


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rho", type=float, default=1.0, help="sphere radius [m]")
    parser.add_argument("--u", type=float, default=0.5, help="latitude of the point [rad]")
    parser.add_argument("--v", type=float, default=0.8, help="longitude of the point [rad]")
    parser.add_argument("--wu", type=float, default=0.4, help="omega_u of the path [rad/s]")
    parser.add_argument("--wv", type=float, default=1.3, help="omega_v of the path [rad/s]")
    parser.add_argument(
        "--html", help="write the sphere, the path and its Gauss frames to this file"
    )
    args = parser.parse_args(argv)
    np.set_printoptions(precision=5, suppress=True)
    try:
        sphere = Sphere(args.rho)
        g = sphere.geometry(args.u, args.v)
    except pg.PingraspError as exc:
        parser.error(str(exc))

    print(f"Sphere of radius rho = {args.rho} at (u, v) = ({args.u}, {args.v}):")
    print(f"  c_u = {g.c_u},  c_v = {g.c_v},  c_u . c_v = {g.orthogonality:.1e} (orthogonal)")
    print(f"  I_p =\n{g.first_fundamental_form + 0.0}")
    closed = f"diag({args.rho:.5f}, {args.rho * np.cos(args.u):.5f})"
    print(f"  M_p =\n{g.metric + 0.0}\n  closed form diag(rho, rho cos u) = {closed}")
    print(
        f"  K_p (outward normal) =\n{g.curvature + 0.0}\n  closed form I / rho = {1 / args.rho:.5f}"
    )
    tan = -np.tan(args.u) / args.rho
    print(f"  T_p = {g.torsion + 0.0}, closed form [0, -tan(u)/rho] = [0, {tan:.5f}]")
    print(
        f"  outward normal n = {g.normal}; Gauss frame (det {np.linalg.det(g.frame.rotation):.3f}):\n"
        f"{g.frame.rotation}"
    )

    print(f"\nPath (eq. 32) with w_u = {args.wu}, w_v = {args.wv}: alpha(t) = (w_u t, w_v t)")
    print(
        f"{'t':>5} {'alpha':>20} {'alpha_dot':>20} {'v_oc (Theorem 1)':>30} {'omega_oc':>30} {'|V - log6 FD|':>14}"
    )
    h = 1e-6
    for t in (0.0, 0.5, 1.0, 1.5):
        p = sphere.chart(args.wu * t, args.wv * t)
        alpha = sphere.inverse_chart(p)
        p_next, p_prev = (
            sphere.chart(args.wu * (t + h), args.wv * (t + h)),
            sphere.chart(args.wu * (t - h), args.wv * (t - h)),
        )
        alpha_dot = sphere.coordinate_rates(alpha, (p_next - p_prev) / (2 * h))
        V = sphere.contact_frame_velocity(alpha, alpha_dot)
        frames = [sphere.geometry(*sphere.inverse_chart(q)).frame for q in (p_prev, p_next)]
        here = sphere.geometry(*alpha).frame
        finite = (
            pin.log6(here.inverse() * frames[1]).vector
            - pin.log6(here.inverse() * frames[0]).vector
        ) / (2 * h)
        print(
            f"{t:5.2f} {np.array2string(alpha, precision=4):>20} {np.array2string(alpha_dot, precision=4):>20} "
            f"{np.array2string(V.linear, precision=4):>30} {np.array2string(V.angular, precision=4):>30} "
            f"{np.abs(V.vector - finite).max():14.1e}"
        )
    print(
        "  closed forms: v = (rho w_u, rho cos(u) w_v, 0), omega = (cos(u) w_v, -w_u, -sin(u) w_v)"
    )

    finger = Sphere(0.2 * args.rho)
    rolled = roll(sphere, finger, [0.2, 0.3], [-0.1, 1.0], 0.4, np.array([2.0, 1.0, 0.0]))
    alpha_o, alpha_f, oMf = rolled.alpha_o, rolled.alpha_f, rolled.oMf
    gap = np.linalg.norm(sphere.chart(*alpha_o) - oMf.act(finger.chart(*alpha_f)))
    print(
        f"\nRolling a fingertip of radius {0.2 * args.rho} for 1 s: contact moved to alpha_o = {alpha_o}, "
        f"gap between the contact points {gap:.1e} m"
    )

    if args.html:
        draw(sphere, args.wu, args.wv, args.html)
        print(f"path drawn in {args.html}")


def draw(sphere: Sphere, wu: float, wv: float, path: str) -> None:
    """The sphere, the path of eq. (32) for t in [0, 2] and the Gauss frame every 0.25 s, in meshcat."""
    import meshcat
    import meshcat.geometry as mg

    from pingrasp.viz.viewer import LocalMeshcatServer, draw_frame, draw_path

    times = np.linspace(0.0, 2.0, 200)
    points = np.array([sphere.chart(wu * t, wv * t) for t in times]).T
    with LocalMeshcatServer() as server, contextlib.redirect_stdout(io.StringIO()):
        vis = meshcat.Visualizer(zmq_url=server.zmq_url)
        vis["sphere"].set_object(
            mg.Sphere(sphere.radius),
            mg.MeshLambertMaterial(color=0x88AACC, opacity=0.5, transparent=True),
        )
        vis["/Grid"].set_property("visible", False)
        vis["/Axes"].set_property("visible", False)
        draw_path(vis["path"], points, 0.01 * sphere.radius)
        for i, t in enumerate(np.arange(0.0, 2.01, 0.25)):
            frame = sphere.geometry(wu * t, wv * t).frame
            draw_frame(vis[f"frames/{i}"], frame.homogeneous, 0.3 * sphere.radius)
        with open(path, "w") as out:
            out.write(vis.static_html())


if __name__ == "__main__":
    main()
