"""Surface geometry of objects and the velocity of a contact frame along a path (seed problem 5;
MLS §5.6).

A surface is a chart :math:`c(u, v) \\to \\mathbb{R}^3` in the object frame. At a point of the chart:

- :math:`c_u, c_v` span the tangent plane; the first fundamental form is
  :math:`I_p = [c_u\\ c_v]^T [c_u\\ c_v]` (seed eq. 29).
- **The Gauss frame** is the right-handed orthonormal frame :math:`\\{x, y, z\\}` with
  :math:`x = c_u / \\|c_u\\|`, y the unit part of :math:`c_v` orthogonal to x, and
  :math:`z = x \\times y = (c_u \\times c_v) / \\|c_u \\times c_v\\|`. It is a proper rotation by
  construction.
- **Orientation.** Each surface says whether :math:`c_u \\times c_v` points out of the object
  (``orientation = +1``) or into it (``-1``). The built-in charts are all chosen with
  :math:`c_u \\times c_v` *inward*: for the seed's sphere chart (eq. 27),
  :math:`c_u \\times c_v = -\\rho \\cos u\\, c`, so a right-handed frame :math:`\\{c_u, c_v, n\\}` with
  n outward, as problem 5.2 asks to sketch, does not exist. The Gauss frame's z is then the inward
  normal, and the Gauss frame is directly a pingrasp contact frame (z into the object).
  ``normal`` is the **outward** unit normal :math:`n = \\sigma z` (:math:`\\sigma` the orientation).
- **The metric tensor** :math:`M_p` is the upper-triangular factor with :math:`M_p^T M_p = I_p`,
  :math:`M_p = [x\\ y]^T [c_u\\ c_v]`. For an orthogonal chart it is
  :math:`\\mathrm{diag}(\\|c_u\\|, \\|c_v\\|)`, the seed's eq. (30)-(31) with :math:`I_p = M_p M_p`.
- **Curvature and torsion** (seed eq. 33, MLS):

  .. math::

      K_p = [x\\ y]^T [n_u\\ n_v] M_p^{-1}, \\qquad T_p = y^T [x_u\\ x_v] M_p^{-1},

  with the *outward* normal n, so that a convex surface has positive curvature (the sphere:
  :math:`K_p = I / \\rho`, :math:`T_p = [0, -\\tan(u) / \\rho]`, eq. 33 exactly). For an orthogonal
  chart :math:`M_p^{-1}` only divides by :math:`\\|c_u\\|, \\|c_v\\|`, as in the seed.
- **Theorem 1** (eq. 34-35) for the Gauss frame :math:`\\{x, y, z\\}`: its body velocity along a
  path :math:`\\alpha(t)` is :math:`v = [M_p \\dot\\alpha; 0]`, :math:`\\omega_z = T_p M_p \\dot\\alpha`
  and :math:`(\\omega_y, -\\omega_x) = K_z M_p \\dot\\alpha` with the curvature of the frame's own z,
  :math:`K_z = \\sigma K_p`. Since T involves x and y only, its sign does not depend on the
  orientation; K's does: for the built-in (inward) charts :math:`K_z = -K_p`. The general formulas
  above make Theorem 1 hold exactly for non-orthogonal charts too (the ellipsoid's), where
  :math:`M_p` is triangular rather than diagonal.

Singular points (:math:`c_u \\times c_v = 0`, e.g. the sphere's poles :math:`\\cos u = 0`) raise
:class:`SingularChartError`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .._validation import as_array, check_positive
from ..errors import InvalidInputError, InvalidTypeError, NotOnSurfaceError, SingularChartError
from ..tolerances import ROUNDING, SINGULAR_TOL, SURFACE_NEWTON_STEP, SURFACE_TOL

__all__ = [
    "SINGULAR_TOL",
    "SURFACE_TOL",
    "ChartSurface",
    "ContactRates",
    "Cylinder",
    "Ellipsoid",
    "NotOnSurfaceError",
    "Plane",
    "Rolling",
    "SingularChartError",
    "Sphere",
    "Surface",
    "SurfaceGeometry",
    "Torus",
    "contact_rotation",
    "montana_rates",
    "roll",
]


@dataclass(frozen=True, eq=False)
class SurfaceGeometry:
    """Geometry of a surface at one chart point (see the module docstring for every definition).

    Attributes:
        point: :math:`c(u, v)` in the object frame [m].
        c_u, c_v: tangent vectors :math:`\\partial c / \\partial u, \\partial c / \\partial v`.
        orthogonality: :math:`c_u \\cdot c_v` (0 for an orthogonal chart, seed problem 5.1).
        normal: the outward unit normal n.
        first_fundamental_form: :math:`I_p` (2, 2).
        metric: :math:`M_p` (2, 2), upper triangular, :math:`M_p^T M_p = I_p`.
        curvature: :math:`K_p` (2, 2) with respect to the outward normal.
        torsion: :math:`T_p` (1, 2).
        frame: the Gauss frame :math:`g_{oc}` as a ``pin.SE3`` (z = inward normal for the built-in
            charts: a contact frame).
        frame_curvature: :math:`K_z = \\sigma K_p`, the curvature for the frame's z, which enters
            Theorem 1.
    """

    point: np.ndarray
    c_u: np.ndarray
    c_v: np.ndarray
    orthogonality: float
    normal: np.ndarray
    first_fundamental_form: np.ndarray
    metric: np.ndarray
    curvature: np.ndarray
    torsion: np.ndarray
    frame: pin.SE3
    frame_curvature: np.ndarray


class Surface:
    """A surface given by a chart with first and second derivatives; subclasses give them."""

    #: +1 when :math:`c_u \\times c_v` points out of the object, -1 when it points in.
    orientation: int = -1
    name: str = "surface"

    def chart(self, u: float, v: float) -> np.ndarray:
        """:math:`c(u, v)`, shape (3,) [m]."""
        raise NotImplementedError

    def derivatives(self, u: float, v: float) -> tuple[np.ndarray, ...]:
        """:math:`(c_u, c_v, c_{uu}, c_{uv}, c_{vv})`, each of shape (3,)."""
        raise NotImplementedError

    def inverse_chart(self, p: np.ndarray) -> np.ndarray:
        """:math:`\\alpha = c^{-1}(p)` for a point p on the surface, shape (2,).

        Raises:
            NotOnSurfaceError: p is farther than :data:`SURFACE_TOL` from the surface.
        """
        raise NotImplementedError

    # --- geometry ----------------------------------------------------------------------------

    def _coordinates(self, u: float, v: float) -> tuple[float, float]:
        alpha = as_array([u, v], (2,), "(u, v)")
        return float(alpha[0]), float(alpha[1])

    def geometry(self, u: float, v: float) -> SurfaceGeometry:
        """The geometry at (u, v): tangents, normal, :math:`I_p, M_p, K_p, T_p` and the Gauss frame.

        Raises:
            SingularChartError: :math:`c_u \\times c_v = 0` at (u, v).
        """
        u, v = self._coordinates(u, v)
        c_u, c_v, c_uu, c_uv, c_vv = self.derivatives(u, v)
        w = np.cross(c_u, c_v)
        scale = max(float(np.linalg.norm(c_u)), float(np.linalg.norm(c_v))) ** 2
        if np.linalg.norm(w) <= SINGULAR_TOL * max(scale, 1e-300):
            raise SingularChartError(u, v, self.name)
        norm_u, norm_w = np.linalg.norm(c_u), np.linalg.norm(w)
        x = c_u / norm_u
        z = w / norm_w
        y = np.cross(z, x)
        tangents = np.column_stack([x, y])
        metric = tangents.T @ np.column_stack([c_u, c_v])
        metric[1, 0] = 0.0  # exactly: y is orthogonal to c_u
        # Derivatives of the unit vectors x = c_u / |c_u| and z = w / |w|.
        x_u = (c_uu - x * (x @ c_uu)) / norm_u
        x_v = (c_uv - x * (x @ c_uv)) / norm_u
        w_u = np.cross(c_uu, c_v) + np.cross(c_u, c_uv)
        w_v = np.cross(c_uv, c_v) + np.cross(c_u, c_vv)
        z_u = (w_u - z * (z @ w_u)) / norm_w
        z_v = (w_v - z * (z @ w_v)) / norm_w
        inverse = np.linalg.inv(metric)
        frame_curvature = tangents.T @ np.column_stack([z_u, z_v]) @ inverse
        torsion = (y @ np.column_stack([x_u, x_v]) @ inverse)[None, :]
        return SurfaceGeometry(
            point=self.chart(u, v),
            c_u=c_u,
            c_v=c_v,
            orthogonality=float(c_u @ c_v),
            normal=self.orientation * z,
            first_fundamental_form=np.array([[c_u @ c_u, c_u @ c_v], [c_v @ c_u, c_v @ c_v]]),
            metric=metric,
            curvature=self.orientation * frame_curvature,
            torsion=torsion,
            frame=pin.SE3(np.column_stack([x, y, z]), self.chart(u, v)),
            frame_curvature=frame_curvature,
        )

    def contact_frame_velocity(self, alpha: np.ndarray, alpha_dot: np.ndarray) -> pin.Motion:
        """Theorem 1 (eq. 34-35): the body velocity :math:`V^b_{oc}` of the Gauss frame along a path.

        .. math::

            v_{oc} = \\begin{bmatrix} M_p \\dot\\alpha \\\\ 0 \\end{bmatrix}, \\qquad
            \\hat\\omega_{oc} = \\begin{bmatrix} 0 & -T M \\dot\\alpha & (K_z M \\dot\\alpha)_1 \\\\
            T M \\dot\\alpha & 0 & (K_z M \\dot\\alpha)_2 \\\\ -(K_z M \\dot\\alpha)^T & & 0
            \\end{bmatrix}

        Args:
            alpha: chart coordinates (u, v) of the contact point.
            alpha_dot: their rates, shape (2,).

        Returns:
            ``pin.Motion`` (linear, angular) in the Gauss frame [m/s, rad/s].
        """
        alpha = as_array(alpha, (2,), "alpha")
        alpha_dot = as_array(alpha_dot, (2,), "alpha_dot")
        g = self.geometry(*alpha)
        rate = g.metric @ alpha_dot
        bend = g.frame_curvature @ rate
        twist = float((g.torsion @ rate)[0])
        return pin.Motion(np.array([rate[0], rate[1], 0.0]), np.array([-bend[1], bend[0], twist]))

    def coordinate_rates(self, alpha: np.ndarray, p_dot: np.ndarray) -> np.ndarray:
        """:math:`\\dot\\alpha` of a path through :math:`c(\\alpha)` with velocity :math:`\\dot p`:
        the solution of :math:`[c_u\\ c_v] \\dot\\alpha = \\dot p` (exact when :math:`\\dot p` is
        tangent, least squares otherwise)."""
        alpha = as_array(alpha, (2,), "alpha")
        p_dot = as_array(p_dot, (3,), "p_dot")
        c_u, c_v, *_ = self.derivatives(*alpha)
        return np.linalg.lstsq(np.column_stack([c_u, c_v]), p_dot, rcond=None)[0]

    def _check_on(self, p: np.ndarray, alpha: np.ndarray) -> np.ndarray:
        distance = float(np.linalg.norm(self.chart(*alpha) - p))
        if distance > SURFACE_TOL * max(1.0, float(np.linalg.norm(p))):
            raise NotOnSurfaceError(p, distance, self.name)
        return alpha


class Sphere(Surface):
    """The seed's sphere (eq. 27): :math:`c = \\rho(\\cos u \\cos v, \\cos u \\sin v, \\sin u)`.

    u is the latitude, v the longitude [rad]; :math:`c_u \\times c_v` points inward (orientation -1);
    singular at the poles, :math:`\\cos u = 0`.
    """

    name = "sphere"

    def __init__(self, radius: float) -> None:
        self.radius = check_positive(radius, "radius", "[m]")

    def chart(self, u: float, v: float) -> np.ndarray:
        r = self.radius
        return r * np.array([np.cos(u) * np.cos(v), np.cos(u) * np.sin(v), np.sin(u)])

    def derivatives(self, u: float, v: float) -> tuple[np.ndarray, ...]:
        r, cu, su, cv, sv = self.radius, np.cos(u), np.sin(u), np.cos(v), np.sin(v)
        return (
            r * np.array([-su * cv, -su * sv, cu]),
            r * np.array([-cu * sv, cu * cv, 0.0]),
            r * np.array([-cu * cv, -cu * sv, -su]),
            r * np.array([su * sv, -su * cv, 0.0]),
            r * np.array([-cu * cv, -cu * sv, 0.0]),
        )

    def inverse_chart(self, p: np.ndarray) -> np.ndarray:
        p = as_array(p, (3,), "p")
        norm = float(np.linalg.norm(p))
        u = np.arcsin(np.clip(p[2] / norm, -1.0, 1.0)) if norm > 0 else 0.0
        return self._check_on(p, np.array([u, np.arctan2(p[1], p[0])]))


class Cylinder(Surface):
    """A circular cylinder of radius r about the object's x axis (the shipped cylinder; the seed's
    circle of problem 3 extruded): :math:`c = (u, r\\cos v, r\\sin v)`, v measured from :math:`y_o`
    towards :math:`z_o` as the seed's :math:`\\theta`. Orientation -1 (inward)."""

    name = "cylinder"

    def __init__(self, radius: float) -> None:
        self.radius = check_positive(radius, "radius", "[m]")

    def chart(self, u: float, v: float) -> np.ndarray:
        return np.array([u, self.radius * np.cos(v), self.radius * np.sin(v)])

    def derivatives(self, u: float, v: float) -> tuple[np.ndarray, ...]:
        r, cv, sv = self.radius, np.cos(v), np.sin(v)
        zero = np.zeros(3)
        return (
            np.array([1.0, 0.0, 0.0]),
            np.array([0.0, -r * sv, r * cv]),
            zero,
            zero,
            np.array([0.0, -r * cv, -r * sv]),
        )

    def inverse_chart(self, p: np.ndarray) -> np.ndarray:
        p = as_array(p, (3,), "p")
        return self._check_on(p, np.array([p[0], np.arctan2(p[2], p[1])]))


class Torus(Surface):
    """A torus about the object's z axis, tube radius r, centre-line radius R > r:
    :math:`c = ((R + r\\cos u)\\cos v, (R + r\\cos u)\\sin v, r \\sin u)`. Orientation -1."""

    name = "torus"

    def __init__(self, R: float, r: float) -> None:
        self.R = check_positive(R, "R", "[m]")
        self.r = check_positive(r, "r", "[m]")
        if self.r >= self.R:
            raise InvalidInputError(f"a torus needs r < R, got r = {self.r}, R = {self.R}")

    def chart(self, u: float, v: float) -> np.ndarray:
        ring = self.R + self.r * np.cos(u)
        return np.array([ring * np.cos(v), ring * np.sin(v), self.r * np.sin(u)])

    def derivatives(self, u: float, v: float) -> tuple[np.ndarray, ...]:
        R, r, cu, su, cv, sv = self.R, self.r, np.cos(u), np.sin(u), np.cos(v), np.sin(v)
        ring = R + r * cu
        return (
            np.array([-r * su * cv, -r * su * sv, r * cu]),
            np.array([-ring * sv, ring * cv, 0.0]),
            np.array([-r * cu * cv, -r * cu * sv, -r * su]),
            np.array([r * su * sv, -r * su * cv, 0.0]),
            np.array([-ring * cv, -ring * sv, 0.0]),
        )

    def inverse_chart(self, p: np.ndarray) -> np.ndarray:
        p = as_array(p, (3,), "p")
        v = np.arctan2(p[1], p[0])
        u = np.arctan2(p[2], np.hypot(p[0], p[1]) - self.R)
        return self._check_on(p, np.array([u, v]))


class Ellipsoid(Surface):
    """An ellipsoid with semi-axes a, b, c along x, y, z:
    :math:`c = (a\\cos u\\cos v, b\\cos u\\sin v, c\\sin u)`, the sphere's chart stretched. Not an
    orthogonal chart unless a = b: the general formulas of the module docstring apply.
    Orientation -1; singular at :math:`\\cos u = 0`."""

    name = "ellipsoid"

    def __init__(self, a: float, b: float, c: float) -> None:
        self.axes = np.array(
            [
                check_positive(a, "a", "[m]"),
                check_positive(b, "b", "[m]"),
                check_positive(c, "c", "[m]"),
            ]
        )

    def chart(self, u: float, v: float) -> np.ndarray:
        return self.axes * np.array([np.cos(u) * np.cos(v), np.cos(u) * np.sin(v), np.sin(u)])

    def derivatives(self, u: float, v: float) -> tuple[np.ndarray, ...]:
        s = self.axes
        cu, su, cv, sv = np.cos(u), np.sin(u), np.cos(v), np.sin(v)
        return (
            s * np.array([-su * cv, -su * sv, cu]),
            s * np.array([-cu * sv, cu * cv, 0.0]),
            s * np.array([-cu * cv, -cu * sv, -su]),
            s * np.array([su * sv, -su * cv, 0.0]),
            s * np.array([-cu * cv, -cu * sv, 0.0]),
        )

    def inverse_chart(self, p: np.ndarray) -> np.ndarray:
        p = as_array(p, (3,), "p")
        q = p / self.axes
        u = np.arcsin(np.clip(q[2] / max(np.linalg.norm(q), 1e-300), -1.0, 1.0))
        return self._check_on(p, np.array([u, np.arctan2(q[1], q[0])]))


class Plane(Surface):
    """The object frame's x-y plane, the object on its z > 0 side (outward normal :math:`-z_o`):
    :math:`c = (u, v, 0)`, so :math:`c_u \\times c_v = z_o` points into the object (orientation -1)."""

    name = "plane"

    def chart(self, u: float, v: float) -> np.ndarray:
        return np.array([u, v, 0.0])

    def derivatives(self, u: float, v: float) -> tuple[np.ndarray, ...]:
        zero = np.zeros(3)
        return np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]), zero, zero, zero

    def inverse_chart(self, p: np.ndarray) -> np.ndarray:
        p = as_array(p, (3,), "p")
        return self._check_on(p, p[:2].copy())


class ChartSurface(Surface):
    """A surface from its chart alone; derivatives by central finite differences.

    .. math::

        c_u \\approx \\frac{c(u + h_1, v) - c(u - h_1, v)}{2 h_1}, \\quad
        c_{uu} \\approx \\frac{c(u + h_2, v) - 2 c(u, v) + c(u - h_2, v)}{h_2^2}, \\quad
        c_{uv} \\approx \\frac{c(u + h_2, v + h_2) - c(u + h_2, v - h_2) - c(u - h_2, v + h_2)
        + c(u - h_2, v - h_2)}{4 h_2^2},

    with truncation errors :math:`O(h^2)` and rounding errors :math:`O(\\epsilon / h)` and
    :math:`O(\\epsilon / h^2)`: the defaults :math:`h_1 = 10^{-5}`, :math:`h_2 = 10^{-4}` give first
    derivatives to about :math:`10^{-10}` and second derivatives to about :math:`10^{-7}` of the
    chart's scale (tested on the sphere).

    Args:
        chart: (u, v) -> point (3,) in the object frame [m].
        orientation: +1 if :math:`c_u \\times c_v` points out of the object, -1 if in.
        step: :math:`h_1` for first derivatives; step2: :math:`h_2` for second derivatives.
        name: for messages.
    """

    def __init__(
        self,
        chart: Callable[[float, float], np.ndarray],
        orientation: int = -1,
        step: float = 1e-5,
        step2: float = 1e-4,
        name: str = "chart surface",
    ) -> None:
        if not callable(chart):
            raise InvalidTypeError("chart", "a callable (u, v) -> (3,) point", chart)
        if orientation not in (-1, 1):
            raise InvalidInputError(f"orientation must be +1 or -1, got {orientation!r}")
        self._chart = chart
        self.orientation = orientation
        self.step = check_positive(step, "step")
        self.step2 = check_positive(step2, "step2")
        self.name = name

    def chart(self, u: float, v: float) -> np.ndarray:
        return as_array(self._chart(u, v), (3,), "chart(u, v)")

    def derivatives(self, u: float, v: float) -> tuple[np.ndarray, ...]:
        c, h, k = self.chart, self.step, self.step2
        c_u = (c(u + h, v) - c(u - h, v)) / (2 * h)
        c_v = (c(u, v + h) - c(u, v - h)) / (2 * h)
        centre = c(u, v)
        c_uu = (c(u + k, v) - 2 * centre + c(u - k, v)) / k**2
        c_vv = (c(u, v + k) - 2 * centre + c(u, v - k)) / k**2
        c_uv = (c(u + k, v + k) - c(u + k, v - k) - c(u - k, v + k) + c(u - k, v - k)) / (4 * k**2)
        return c_u, c_v, c_uu, c_uv, c_vv

    def inverse_chart(
        self, p: npt.ArrayLike, guess: npt.ArrayLike | None = None, iterations: int = 50
    ) -> np.ndarray:
        """Gauss-Newton from ``guess`` (required: a user chart has no closed-form inverse)."""
        p = as_array(p, (3,), "p")
        if guess is None:
            raise InvalidInputError("a chart surface needs a guess (u, v) to invert its chart")
        alpha = as_array(guess, (2,), "guess").copy()
        for _ in range(iterations):
            c_u, c_v, *_ = self.derivatives(*alpha)
            step = np.linalg.lstsq(np.column_stack([c_u, c_v]), p - self.chart(*alpha), rcond=None)[
                0
            ]
            alpha += step
            if np.linalg.norm(step) < SURFACE_NEWTON_STEP:
                break
        return self._check_on(p, alpha)


# --- Rolling contact (Montana's equations, MLS §5.6) --------------------------------------------


def contact_rotation(psi: float) -> np.ndarray:
    """:math:`R_\\psi`: the finger's contact frame in the object's, for the contact angle
    :math:`\\psi` (x axes at :math:`-\\psi`, z axes opposite):
    :math:`R_\\psi = \\begin{bmatrix} \\cos\\psi & -\\sin\\psi & 0 \\\\ -\\sin\\psi & -\\cos\\psi & 0
    \\\\ 0 & 0 & -1 \\end{bmatrix}`."""
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [-s, -c, 0.0], [0.0, 0.0, -1.0]])


@dataclass(frozen=True, eq=False)
class ContactRates:
    """Rates of the contact coordinates :math:`\\eta = (\\alpha_f, \\alpha_o, \\psi)`."""

    alpha_f_dot: np.ndarray
    alpha_o_dot: np.ndarray
    psi_dot: float


def montana_rates(
    object_surface: Surface,
    finger_surface: Surface,
    alpha_o: npt.ArrayLike,
    alpha_f: npt.ArrayLike,
    psi: float,
    twist: pin.Motion | np.ndarray,
) -> ContactRates:
    """Montana's contact equations: how the contact moves on both surfaces.

    The contact frames are the two Gauss frames, :math:`C_o` at :math:`\\alpha_o` on the object and
    :math:`C_f` at :math:`\\alpha_f` on the finger, related by :math:`R_{C_o C_f} = R_\\psi`
    (:func:`contact_rotation`; their z axes, the surfaces' inward normals for the built-in charts, are
    opposite). With :math:`(v, \\omega)` the twist of the finger relative to the object expressed in
    :math:`C_f` (``twist``; :math:`v_z = 0` while the surfaces touch), and
    :math:`\\tilde K_o = R_2 K_o R_2`, :math:`R_2` the upper-left 2 x 2 block of :math:`R_\\psi`,
    K the frame curvatures (``frame_curvature``):

    .. math::

        \\dot\\alpha_f = M_f^{-1} (K_f + \\tilde K_o)^{-1}
            \\left(\\begin{bmatrix} -\\omega_y \\\\ \\omega_x \\end{bmatrix} - \\tilde K_o
            \\begin{bmatrix} v_x \\\\ v_y \\end{bmatrix}\\right), \\quad
        \\dot\\alpha_o = M_o^{-1} R_2 (K_f + \\tilde K_o)^{-1}
            \\left(\\begin{bmatrix} -\\omega_y \\\\ \\omega_x \\end{bmatrix} + K_f
            \\begin{bmatrix} v_x \\\\ v_y \\end{bmatrix}\\right),

    .. math::

        \\dot\\psi = \\omega_z + T_f M_f \\dot\\alpha_f + T_o M_o \\dot\\alpha_o.

    Rolling without slipping or twisting is :math:`v_x = v_y = \\omega_z = 0`.

    Raises:
        InvalidInputError: :math:`K_f + \\tilde K_o` is singular (e.g. two planes: the contact point is
            not determined by the motion).
    """
    twist = twist.vector if isinstance(twist, pin.Motion) else as_array(twist, (6,), "twist")
    g_o = object_surface.geometry(*as_array(alpha_o, (2,), "alpha_o"))
    g_f = finger_surface.geometry(*as_array(alpha_f, (2,), "alpha_f"))
    R2 = contact_rotation(float(as_array(psi, (), "psi")))[:2, :2]
    K_o = R2 @ g_o.frame_curvature @ R2
    K_f = g_f.frame_curvature
    total = K_f + K_o
    if abs(np.linalg.det(total)) < ROUNDING * max(1.0, np.abs(total).max() ** 2):
        raise InvalidInputError(
            "the relative curvature K_f + K_o is singular here: the motion does not determine how "
            "the contact point moves"
        )
    v, omega = twist[:2], twist[3:]
    turn = np.array([-omega[1], omega[0]])
    a_f = np.linalg.solve(total, turn - K_o @ v)
    a_o = R2 @ np.linalg.solve(total, turn + K_f @ v)
    alpha_f_dot = np.linalg.solve(g_f.metric, a_f)
    alpha_o_dot = np.linalg.solve(g_o.metric, a_o)
    psi_dot = float(omega[2] + (g_f.torsion @ a_f)[0] + (g_o.torsion @ a_o)[0])
    return ContactRates(alpha_f_dot, alpha_o_dot, psi_dot)


@dataclass(frozen=True, eq=False)
class Rolling:
    """The end of :func:`roll`: the contact coordinates and the finger's placement.

    Attributes:
        alpha_o, alpha_f: chart coordinates of the contact on the object and on the finger.
        psi: the angle between the two contact frames [rad].
        oMf: the finger's frame in the object frame, integrated from its body twist.
    """

    alpha_o: np.ndarray
    alpha_f: np.ndarray
    psi: float
    oMf: pin.SE3


def roll(
    object_surface: Surface,
    finger_surface: Surface,
    alpha_o: npt.ArrayLike,
    alpha_f: npt.ArrayLike,
    psi: float,
    omega: np.ndarray | Callable[[float], np.ndarray],
    *,
    duration: float = 1.0,
    dt: float = 1e-3,
) -> Rolling:
    """Pure rolling (:math:`v = 0`, :math:`\\omega_z = 0`) of a finger surface on an object surface.

    Integrates Montana's equations (:func:`montana_rates`) for the contact coordinates and,
    separately, the finger's placement from its body twist
    (:math:`{}^oM_f \\leftarrow {}^oM_f \\exp(h\\, {}^fM_c (0, \\omega))`), both with midpoint
    steps. That the two stay consistent (the contact points coincide, the normals are opposite) is
    a check of the equations.

    Args:
        object_surface, finger_surface: the two surfaces.
        alpha_o, alpha_f, psi: the contact coordinates at the start.
        omega: the rolling rate :math:`(\\omega_x, \\omega_y, 0)` in the finger's contact frame
            [rad/s], constant or a function of time.
        duration: [s]; dt: the step [s].
    """
    duration = check_positive(duration, "duration", "[s]")
    dt = check_positive(dt, "dt", "[s]")
    if callable(omega):
        rate = omega
    else:
        constant = as_array(omega, (3,), "omega")

        def rate(_t: float) -> np.ndarray:
            return constant

    ao = as_array(alpha_o, (2,), "alpha_o").copy()
    af = as_array(alpha_f, (2,), "alpha_f").copy()
    ps = float(as_array(psi, (), "psi"))
    oMf = (
        object_surface.geometry(*ao).frame
        * pin.SE3(contact_rotation(ps), np.zeros(3))
        * finger_surface.geometry(*af).frame.inverse()
    )
    for i in range(round(duration / dt)):
        t = i * dt
        twist = np.concatenate([np.zeros(3), rate(t)])
        r1 = montana_rates(object_surface, finger_surface, ao, af, ps, twist)
        mid_o, mid_f = ao + 0.5 * dt * r1.alpha_o_dot, af + 0.5 * dt * r1.alpha_f_dot
        mid_psi = ps + 0.5 * dt * r1.psi_dot
        w_mid = rate(t + 0.5 * dt)
        r2 = montana_rates(
            object_surface,
            finger_surface,
            mid_o,
            mid_f,
            mid_psi,
            np.concatenate([np.zeros(3), w_mid]),
        )
        fMc = finger_surface.geometry(*mid_f).frame
        oMf = oMf * pin.exp6(fMc.act(pin.Motion(np.zeros(3), w_mid)) * dt)
        ao, af, ps = ao + dt * r2.alpha_o_dot, af + dt * r2.alpha_f_dot, ps + dt * r2.psi_dot
    return Rolling(ao, af, ps, oMf)
