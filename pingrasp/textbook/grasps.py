"""The textbook grasps of the seed, as contact lists (problems 2 and 3; figures chosen and documented).

The seed's figures are missing, so the layouts are fixed here and used by the examples and tests.

**Rectangle (problem 2).** A rectangle of sides 2l (along the object's :math:`x_o`) and l (along
:math:`y_o`), object frame o at its centre, :math:`z_o` out of the page. A finger touches the centre of a
side; the sides are named

========  ====================  =============
side      point [m]             inward normal
========  ====================  =============
left      :math:`(-l, 0, 0)`    :math:`+x_o`
top       :math:`(0, l/2, 0)`   :math:`-y_o`
right     :math:`(l, 0, 0)`     :math:`-x_o`
bottom    :math:`(0, -l/2, 0)`  :math:`+y_o`
========  ====================  =============

The three fingers of problem 2.1 are ``("left", "top", "right")`` (c1, c2, c3); the fourth contact of
problem 2.3 is ``"bottom"``. Every contact frame has :math:`z_c` along the inward normal and
:math:`x_c = z_o` (out of the page, as in problem 3), so :math:`y_c = z_c \\times x_c`: each frame is
rotated from o by multiples of 90 degrees, as the problem allows.

**Circle (problem 3).** A circle of radius r in the :math:`y_o`-:math:`z_o` plane, :math:`x_o` out of the
page. Contact i is at the angle :math:`\\theta_i` traced counter-clockwise from :math:`y_o` (towards
:math:`z_o`): :math:`p_i = r(0, \\cos\\theta_i, \\sin\\theta_i)`, inward normal :math:`-p_i / r`, and
:math:`x_{c_i} = x_o`, so :math:`y_{c_i} = (0, -\\sin\\theta_i, \\cos\\theta_i)` is the counter-clockwise
tangent.

**Box with seven frictionless fingers (problem 4.4).** A box of half extents (a, b, c) centred at o.
:data:`BOX_SEVEN_CONTACTS` lists seven contacts (point in units of the half extents, inward normal):
two on the x faces, three on the y faces and two on the z faces, off-centre so that the normals'
moments point every way. Their wrenches positively span R^6 (force closure with frictionless
fingers), the fewest possible: six never do (seed problem 4.4).

**Tilted tripod (problem 4).** Three point contacts with friction at 120 degrees on the equator of a
sphere, their inward normals tilted up by beta: force closure exactly while the tilt keeps the
weight's direction inside the cones (:func:`tilted_tripod`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .._validation import as_array, check_friction, check_positive
from ..core.contact import Contact, ContactModel
from ..errors import InvalidInputError

__all__ = [
    "BOX_SEVEN_CONTACTS",
    "RECTANGLE_SIDES",
    "box_seven_contacts",
    "circle_contacts",
    "planar_gallery",
    "rectangle_contacts",
    "tilted_tripod",
]

#: Side name -> (point / l, inward normal) for the rectangle of sides 2l x l.
RECTANGLE_SIDES = {
    "left": ((-1.0, 0.0, 0.0), (1.0, 0.0, 0.0)),
    "top": ((0.0, 0.5, 0.0), (0.0, -1.0, 0.0)),
    "right": ((1.0, 0.0, 0.0), (-1.0, 0.0, 0.0)),
    "bottom": ((0.0, -0.5, 0.0), (0.0, 1.0, 0.0)),
}

#: (point / half extents, inward normal) of the seven-finger frictionless grasp of a box.
BOX_SEVEN_CONTACTS = (
    ((-1.0, -0.5, 0.5), (1.0, 0.0, 0.0)),
    ((1.0, 0.5, -0.5), (-1.0, 0.0, 0.0)),
    ((-0.5, -1.0, 0.5), (0.0, 1.0, 0.0)),
    ((0.0, -1.0, 0.0), (0.0, 1.0, 0.0)),
    ((0.5, 1.0, 0.5), (0.0, -1.0, 0.0)),
    ((0.5, -0.5, -1.0), (0.0, 0.0, 1.0)),
    ((-0.5, 0.0, 1.0), (0.0, 0.0, -1.0)),
)

_OUT_OF_PAGE_RECTANGLE = np.array([0.0, 0.0, 1.0])
_OUT_OF_PAGE_CIRCLE = np.array([1.0, 0.0, 0.0])


def rectangle_contacts(
    l: float,  # noqa: E741 (the seed's name)
    sides: Sequence[str] = ("left", "top", "right"),
    *,
    contact_model: ContactModel | str = ContactModel.POINT_FRICTION,
    mu: float = 0.5,
    torsion_mu: float = 0.0,
) -> list[Contact]:
    """Contacts at the centres of the rectangle's sides (problem 2; layout in the module docstring).

    Args:
        l: the short side [m]; the long side is 2l.
        sides: which sides are touched, in contact order (names of :data:`RECTANGLE_SIDES`).
        contact_model: the contact model of every finger.
        mu: Coulomb friction coefficient [-].
        torsion_mu: torsional friction coefficient [m].

    Returns:
        One :class:`~pingrasp.Contact` per side, frames in the object frame.
    """
    l = check_positive(l, "l", "[m]")  # noqa: E741
    check_friction(mu, "mu")
    contacts = []
    for side in sides:
        if side not in RECTANGLE_SIDES:
            raise InvalidInputError(
                f"unknown side {side!r}; the rectangle's sides are {', '.join(RECTANGLE_SIDES)}"
            )
        point, normal = RECTANGLE_SIDES[side]
        contacts.append(
            Contact.from_point_normal(
                l * np.array(point),
                normal,
                contact_model,
                mu,
                torsion_mu,
                x_axis=_OUT_OF_PAGE_RECTANGLE,
            )
        )
    return contacts


def circle_contacts(
    r: float,
    thetas: Sequence[float],
    *,
    contact_model: ContactModel | str = ContactModel.FRICTIONLESS,
    mu: float = 0.0,
    torsion_mu: float = 0.0,
) -> list[Contact]:
    """Contacts on the circle of radius r at angles :math:`\\theta_i` from :math:`y_o` (problem 3).

    Args:
        r: radius [m].
        thetas: contact angles [rad], counter-clockwise from :math:`y_o` towards :math:`z_o`.
        contact_model: the contact model of every finger.
        mu: Coulomb friction coefficient [-].
        torsion_mu: torsional friction coefficient [m].

    Returns:
        One :class:`~pingrasp.Contact` per angle, frames in the object frame.
    """
    r = check_positive(r, "r", "[m]")
    angles = as_array(np.atleast_1d(thetas), (None,), "thetas")
    contacts = []
    for theta in angles:
        radial = np.array([0.0, np.cos(theta), np.sin(theta)])
        contacts.append(
            Contact.from_point_normal(
                r * radial, -radial, contact_model, mu, torsion_mu, x_axis=_OUT_OF_PAGE_CIRCLE
            )
        )
    return contacts


def box_seven_contacts(half_extents: Sequence[float] = (0.1, 0.05, 0.03)) -> list[Contact]:
    """The seven frictionless contacts of :data:`BOX_SEVEN_CONTACTS` on a box (problem 4.4).

    Args:
        half_extents: (a, b, c), half the box's sides along x, y, z [m].
    """
    half = as_array(half_extents, (3,), "half_extents")
    if (half <= 0).any():
        raise InvalidInputError(f"half_extents must be > 0 [m], got {half.tolist()}")
    return [
        Contact.from_point_normal(half * np.array(point), normal, ContactModel.FRICTIONLESS, 0.0)
        for point, normal in BOX_SEVEN_CONTACTS
    ]


def _planar(
    points: Sequence[tuple[float, float]],
    normals: Sequence[tuple[float, float]],
    contact_model: ContactModel | str = ContactModel.FRICTIONLESS,
    mu: float = 0.0,
) -> list[Contact]:
    return [
        Contact.from_point_normal([x, y, 0.0], [nx, ny, 0.0], contact_model, mu)
        for (x, y), (nx, ny) in zip(points, normals, strict=True)
    ]


def planar_gallery(
    l: float = 0.1,  # noqa: E741 - the seed's name
    r: float = 0.05,
) -> list[tuple[str, list[Contact], str]]:
    """Planar grasps for seed problem 4.1 (its figure is missing): (name, contacts, why).

    Rectangle 2l x l as in problem 2, circle B of radius r; every finger frictionless except the
    last case, which shows what friction adds. Contacts lie in the object's x-y plane.
    """
    h = l / 2
    return [
        (
            "rectangle, a finger at each side centre",
            rectangle_contacts(
                l, ("left", "top", "right", "bottom"), contact_model="frictionless", mu=0.0
            ),
            "every normal passes through the centre: no finger resists a torque",
        ),
        (
            "rectangle, two opposite fingers",
            rectangle_contacts(l, ("left", "right"), contact_model="frictionless", mu=0.0),
            "both push along x: a pull along y (or a torque) is unresisted",
        ),
        (
            "rectangle, three fingers",
            rectangle_contacts(l, ("left", "top", "right"), contact_model="frictionless", mu=0.0),
            "planar wrenches live in R^3: frictionless closure needs at least 4 fingers",
        ),
        (
            "rectangle, four offset fingers",
            _planar(
                [(-l, h / 2), (l, -h / 2), (h, -h), (-h, h)],
                [(1, 0), (-1, 0), (0, 1), (0, -1)],
            ),
            "side fingers make moments -l/4, top and bottom +l/2: w1 + w2 + (w3 + w4)/2 = 0",
        ),
        (
            "circle B, three fingers at 120 degrees",
            _planar(
                [(r * np.cos(a), r * np.sin(a)) for a in (0.0, 2.0944, 4.1888)],
                [(-np.cos(a), -np.sin(a)) for a in (0.0, 2.0944, 4.1888)],
            ),
            "a circle's normals all pass through its centre: a torque is never resisted",
        ),
        (
            "circle B, two antipodal fingers with friction mu = 0.3",
            _planar([(r, 0.0), (-r, 0.0)], [(-1, 0), (1, 0)], ContactModel.POINT_FRICTION, 0.3),
            "friction lets the fingers push tangentially: they can now resist a torque",
        ),
    ]


def tilted_tripod(
    beta: float, mu: float, *, radius: float = 0.05, phase: float = 0.0
) -> list[Contact]:
    """Three fingers at 120 degrees on the equator of a sphere, normals tilted up by ``beta``.

    Contact i is at the angle ``phase + 2 pi i / 3`` about :math:`z_o`, at the distance ``radius``
    [m]; its inward normal is :math:`-\\cos\\beta\\, e_r + \\sin\\beta\\, e_z` [rad for beta and
    phase].
    """
    radius = check_positive(radius, "radius", "[m]")
    contacts = []
    for angle in (phase, phase + 2 * np.pi / 3, phase + 4 * np.pi / 3):
        radial = np.array([np.cos(angle), np.sin(angle), 0.0])
        normal = -np.cos(beta) * radial + np.sin(beta) * np.array([0.0, 0.0, 1.0])
        contacts.append(
            Contact.from_point_normal(radius * radial, normal, ContactModel.POINT_FRICTION, mu)
        )
    return contacts
