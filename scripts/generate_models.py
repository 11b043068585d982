"""Write the URDF and mesh models of ``urdf/`` (run from the repository root; output is committed).

    python scripts/generate_models.py

Masses and inertias are computed here from each primitive's dimensions and a density; the tests
check them against Pinocchio's own ``pin.Inertia.FromBox`` / ``FromCylinder`` / ``FromSphere``.
Frames are documented in ``urdf/README.md``.
"""

from __future__ import annotations

from pathlib import Path

import coal
import numpy as np
from scipy.spatial import ConvexHull

ROOT = Path(__file__).resolve().parents[1] / "urdf"
ALUMINIUM = 2700.0  # [kg/m^3]
PLASTIC = 1200.0  # [kg/m^3]

# Hand dimensions [m].
PALM = (0.12, 0.15, 0.03)  # x, y, z; the palm frame is at the centre of its top face
FINGER_BASE_Y = 0.06
KNUCKLE = (0.012, 0.015)  # radius, height
PROXIMAL = (0.010, 0.060)  # radius, length
DISTAL = (0.009, 0.045)
TIP_RADIUS = 0.011

FINGERS = {
    # name: (base xyz in the palm frame, base yaw, spreads?)
    "f1": ((0.03, FINGER_BASE_Y, 0.0), 0.0, True),
    "f2": ((-0.03, FINGER_BASE_Y, 0.0), 0.0, True),
    "thumb": ((0.0, -FINGER_BASE_Y, 0.0), np.pi, False),
}


def box_inertia(m, x, y, z):
    return m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12


def cylinder_inertia(m, r, h):  # axis z
    side = m * (3 * r * r + h * h) / 12
    return side, side, m * r * r / 2


def sphere_inertia(m, r):
    i = 2 * m * r * r / 5
    return i, i, i


def inertial(mass, diag, xyz=(0.0, 0.0, 0.0)):
    ixx, iyy, izz = diag
    return (
        f'    <inertial>\n      <origin xyz="{xyz[0]:.6g} {xyz[1]:.6g} {xyz[2]:.6g}" rpy="0 0 0"/>\n'
        f'      <mass value="{mass:.6g}"/>\n'
        f'      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>\n'
        "    </inertial>\n"
    )


def shape(kind, geometry, xyz=(0.0, 0.0, 0.0), rgba=None):
    origin = f'      <origin xyz="{xyz[0]:.6g} {xyz[1]:.6g} {xyz[2]:.6g}" rpy="0 0 0"/>\n'
    out = f"    <{kind}>\n{origin}      <geometry>{geometry}</geometry>\n"
    if rgba is not None:
        name = "rgba_" + rgba.replace(" ", "_")
        out += f'      <material name="{name}"><color rgba="{rgba}"/></material>\n'
    return out + f"    </{kind}>\n"


def primitive_link(name, geometry, mass, diag, xyz, rgba):
    return (
        f'  <link name="{name}">\n'
        + inertial(mass, diag, xyz)
        + shape("visual", geometry, xyz, rgba)
        + shape("collision", geometry, xyz)
        + "  </link>\n"
    )


def joint(name, kind, parent, child, xyz, rpy=(0.0, 0.0, 0.0), axis=None, limits=None):
    out = f'  <joint name="{name}" type="{kind}">\n'
    out += f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
    out += f'    <origin xyz="{xyz[0]:.6g} {xyz[1]:.6g} {xyz[2]:.6g}" '
    out += f'rpy="{rpy[0]:.6g} {rpy[1]:.6g} {rpy[2]:.9g}"/>\n'
    if axis is not None:
        out += f'    <axis xyz="{axis[0]} {axis[1]} {axis[2]}"/>\n'
    if limits is not None:
        lower, upper, effort, velocity = limits
        out += f'    <limit lower="{lower}" upper="{upper}" '
        out += f'effort="{effort}" velocity="{velocity}"/>\n'
    return out + "  </joint>\n"


def cylinder_link(name, r, h, density, rgba):
    mass = density * np.pi * r * r * h
    return primitive_link(
        name,
        f'<cylinder radius="{r}" length="{h}"/>',
        mass,
        cylinder_inertia(mass, r, h),
        (0.0, 0.0, h / 2),
        rgba,
    )


def hand() -> str:
    grey, dark, tip = "0.7 0.7 0.75 1", "0.3 0.3 0.35 1", "0.9 0.5 0.2 1"
    x, y, z = PALM
    palm_mass = ALUMINIUM * x * y * z * 0.4  # a hollow palm: 40 % of a solid block
    out = '<?xml version="1.0"?>\n<robot name="three_finger_hand">\n'
    out += primitive_link(
        "palm",
        f'<box size="{x} {y} {z}"/>',
        palm_mass,
        box_inertia(palm_mass, x, y, z),
        (0.0, 0.0, -z / 2),
        grey,
    )
    for finger, (base, yaw, spreads) in FINGERS.items():
        out += cylinder_link(f"{finger}_knuckle", *KNUCKLE, ALUMINIUM, dark)
        if spreads:
            out += joint(
                f"{finger}_spread_joint",
                "revolute",
                "palm",
                f"{finger}_knuckle",
                base,
                (0, 0, yaw),
                (0, 0, 1),
                (-0.6, 0.6, 2.0, 2.0),
            )
        else:
            out += joint(
                f"{finger}_base_joint", "fixed", "palm", f"{finger}_knuckle", base, (0, 0, yaw)
            )
        out += cylinder_link(f"{finger}_proximal", *PROXIMAL, ALUMINIUM, grey)
        out += joint(
            f"{finger}_proximal_joint",
            "revolute",
            f"{finger}_knuckle",
            f"{finger}_proximal",
            (0, 0, KNUCKLE[1]),
            axis=(1, 0, 0),
            limits=(-0.2, 1.8, 3.0, 2.0),
        )
        out += cylinder_link(f"{finger}_distal", *DISTAL, ALUMINIUM, grey)
        out += joint(
            f"{finger}_distal_joint",
            "revolute",
            f"{finger}_proximal",
            f"{finger}_distal",
            (0, 0, PROXIMAL[1]),
            axis=(1, 0, 0),
            limits=(0.0, 1.6, 2.0, 2.0),
        )
        tip_mass = PLASTIC * 4 / 3 * np.pi * TIP_RADIUS**3
        out += primitive_link(
            f"{finger}_tip",
            f'<sphere radius="{TIP_RADIUS}"/>',
            tip_mass,
            sphere_inertia(tip_mass, TIP_RADIUS),
            (0, 0, 0),
            tip,
        )
        out += joint(
            f"{finger}_tip_joint", "fixed", f"{finger}_distal", f"{finger}_tip", (0, 0, DISTAL[1])
        )
    return out + "</robot>\n"


# Parallel-jaw gripper dimensions [m].
GRIPPER_PALM = (0.06, 0.16, 0.03)  # below z = 0, like the hand's palm
JAW_OPENING = 0.05  # each pad's inner face at y = +-0.05 when open
JAW_TRAVEL = 0.045  # each jaw closes by up to this much
PAD = (0.03, 0.012, 0.07)  # x, y (thickness), z (height, from z = 0.01)


def gripper() -> str:
    """A parallel-jaw gripper: a palm and two prismatic jaws that close towards y = 0."""
    grey, pad_colour = "0.7 0.7 0.75 1", "0.9 0.5 0.2 1"
    x, y, z = GRIPPER_PALM
    palm_mass = ALUMINIUM * x * y * z * 0.4
    out = '<?xml version="1.0"?>\n<robot name="parallel_jaw_gripper">\n'
    out += primitive_link(
        "palm",
        f'<box size="{x} {y} {z}"/>',
        palm_mass,
        box_inertia(palm_mass, x, y, z),
        (0.0, 0.0, -z / 2),
        grey,
    )
    px, py, pz = PAD
    pad_mass = ALUMINIUM * px * py * pz
    for name, side in (("left", 1.0), ("right", -1.0)):
        # The jaw frame sits on the pad's inner face, at mid-height; the pad extends outwards.
        centre = (0.0, side * py / 2, 0.0)
        out += primitive_link(
            f"{name}_jaw",
            f'<box size="{px} {py} {pz}"/>',
            pad_mass,
            box_inertia(pad_mass, px, py, pz),
            centre,
            pad_colour,
        )
        out += joint(
            f"{name}_jaw_joint",
            "prismatic",
            "palm",
            f"{name}_jaw",
            (0.0, side * JAW_OPENING, 0.01 + pz / 2),
            axis=(0, -side, 0),
            limits=(0.0, JAW_TRAVEL, 50.0, 0.1),
        )
    return out + "</robot>\n"


def object_urdf(name, geometry, mass, diag, rgba="0.2 0.5 0.8 1") -> str:
    return (
        f'<?xml version="1.0"?>\n<robot name="{name}">\n'
        + primitive_link("object", geometry, mass, diag, (0.0, 0.0, 0.0), rgba)
        + "</robot>\n"
    )


def bottle_points() -> np.ndarray:
    """A convex bottle lying along x: body radius 3 cm, shoulder, neck radius 1.2 cm."""
    rings = [(-0.06, 0.03), (0.02, 0.03), (0.045, 0.017), (0.07, 0.012)]
    angles = np.linspace(0.0, 2 * np.pi, 32, endpoint=False)
    return np.array(
        [(x, r * np.cos(a), r * np.sin(a)) for x, r in rings for a in angles], dtype=np.float64
    )


def write_stl(path: Path, points: np.ndarray) -> ConvexHull:
    hull = ConvexHull(points)
    centre = points.mean(axis=0)
    lines = ["solid bottle"]
    for simplex, equation in zip(hull.simplices, hull.equations, strict=True):
        a, b, c = points[simplex]
        if np.cross(b - a, c - a) @ (a - centre) < 0:  # outward winding
            b, c = c, b
        normal = equation[:3]
        lines.append(f"  facet normal {normal[0]:.9e} {normal[1]:.9e} {normal[2]:.9e}")
        lines.append("    outer loop")
        for v in (a, b, c):
            lines.append(f"      vertex {v[0]:.9e} {v[1]:.9e} {v[2]:.9e}")
        lines.append("    endloop")
        lines.append("  endfacet")
    lines.append("endsolid bottle")
    path.write_text("\n".join(lines) + "\n")
    return hull


def main() -> None:
    (ROOT / "objects").mkdir(parents=True, exist_ok=True)
    (ROOT / "meshes").mkdir(parents=True, exist_ok=True)
    (ROOT / "three_finger_hand.urdf").write_text(hand())
    (ROOT / "parallel_jaw_gripper.urdf").write_text(gripper())
    # The seed's rectangle: sides 2l (x) and l (y), extruded along z.
    l, depth = 0.05, 0.04  # noqa: E741
    mass = PLASTIC * 2 * l * l * depth
    (ROOT / "objects" / "box.urdf").write_text(
        object_urdf(
            "box", f'<box size="{2 * l} {l} {depth}"/>', mass, box_inertia(mass, 2 * l, l, depth)
        )
    )
    r, length = 0.035, 0.12  # the seed's circle (y-z plane) extruded along x
    mass = PLASTIC * np.pi * r * r * length
    ixx, iyy, _ = cylinder_inertia(mass, r, length)  # axis along x: swap
    cylinder = (
        '<?xml version="1.0"?>\n<robot name="cylinder">\n  <link name="object">\n'
        + inertial(mass, (mass * r * r / 2, ixx, iyy))
        + '    <visual>\n      <origin xyz="0 0 0" rpy="0 1.57079632679 0"/>\n'
        f'      <geometry><cylinder radius="{r}" length="{length}"/></geometry>\n'
        '      <material name="blue"><color rgba="0.2 0.5 0.8 1"/></material>\n    </visual>\n'
        '    <collision>\n      <origin xyz="0 0 0" rpy="0 1.57079632679 0"/>\n'
        f'      <geometry><cylinder radius="{r}" length="{length}"/></geometry>\n    </collision>\n'
        "  </link>\n</robot>\n"
    )
    (ROOT / "objects" / "cylinder.urdf").write_text(cylinder)
    r = 0.04
    mass = PLASTIC * 4 / 3 * np.pi * r**3
    (ROOT / "objects" / "sphere.urdf").write_text(
        object_urdf("sphere", f'<sphere radius="{r}"/>', mass, sphere_inertia(mass, r))
    )
    hull = write_stl(ROOT / "meshes" / "bottle.stl", bottle_points())
    # Mass, centre and inertia of the closed mesh from coal's exact moments (the divergence
    # theorem over its triangles), as pingrasp.scene.scene does for a bare mesh.
    mesh = coal.MeshLoader().load(str(ROOT / "meshes" / "bottle.stl"))
    mass = PLASTIC * float(mesh.computeVolume())
    com = np.array(mesh.computeCOM())
    inertia = PLASTIC * np.array(mesh.computeMomentofInertiaRelatedToCOM())
    if abs(mass - PLASTIC * hull.volume) > 1e-6 * mass:  # the STL keeps 10 digits
        raise RuntimeError(f"coal's bottle volume differs from qhull's: {mass} vs {hull.volume}")
    bottle = (
        '<?xml version="1.0"?>\n<robot name="bottle">\n  <link name="object">\n'
        + inertial(mass, np.diag(inertia), com)
        + '    <visual>\n      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        '      <geometry><mesh filename="package://meshes/bottle.stl"/></geometry>\n'
        '      <material name="green"><color rgba="0.3 0.7 0.4 1"/></material>\n    </visual>\n'
        '    <collision>\n      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        '      <geometry><mesh filename="package://meshes/bottle.stl"/></geometry>\n'
        "    </collision>\n  </link>\n</robot>\n"
    )
    (ROOT / "objects" / "bottle.urdf").write_text(bottle)


if __name__ == "__main__":
    main()
