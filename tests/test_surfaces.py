"""Surface geometry (seed problem 5): closed forms derived here, finite differences, pin.log6."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pingrasp as pg
from pingrasp.textbook.surfaces import (
    ChartSurface,
    Cylinder,
    Ellipsoid,
    NotOnSurfaceError,
    Plane,
    SingularChartError,
    Sphere,
    Torus,
    montana_rates,
    roll,
)

POINTS = [(0.3, 0.7), (-1.1, 2.5), (0.05, -0.4), (1.2, 4.0)]
SURFACES = [Sphere(0.3), Cylinder(0.05), Torus(0.2, 0.05), Ellipsoid(0.1, 0.2, 0.3), Plane()]


@pytest.mark.parametrize(("u", "v"), POINTS)
@pytest.mark.parametrize("rho", [0.02, 1.0])
def test_sphere_is_the_seed_exactly(u, v, rho):
    g = Sphere(rho).geometry(u, v)
    cu, su, cv, sv = np.cos(u), np.sin(u), np.cos(v), np.sin(v)
    # Problem 5.1: c_u, c_v by hand, and orthogonal.
    np.testing.assert_allclose(g.c_u, rho * np.array([-su * cv, -su * sv, cu]), atol=1e-15)
    np.testing.assert_allclose(g.c_v, rho * np.array([-cu * sv, cu * cv, 0.0]), atol=1e-15)
    assert abs(g.orthogonality) < 1e-15
    # Eq. (29)-(31): I_p = diag(rho^2, rho^2 cos^2 u) = M_p M_p, M_p = diag(rho, rho cos u).
    np.testing.assert_allclose(
        g.first_fundamental_form, np.diag([rho**2, (rho * cu) ** 2]), atol=1e-15
    )
    np.testing.assert_allclose(g.metric, np.diag([rho, rho * cu]), atol=1e-15)
    np.testing.assert_allclose(g.metric @ g.metric, g.first_fundamental_form, atol=1e-15)
    # Eq. (33): K_p = I / rho, T_p = [0, -tan(u) / rho].
    np.testing.assert_allclose(g.curvature, np.eye(2) / rho, rtol=1e-13, atol=1e-13 / rho)
    np.testing.assert_allclose(g.torsion, [[0.0, -np.tan(u) / rho]], rtol=1e-13, atol=1e-13 / rho)
    # Normals: outward n = c / rho; the Gauss frame is proper and its z points inward (c_u x c_v).
    np.testing.assert_allclose(g.normal, g.point / rho, atol=1e-15)
    R = g.frame.rotation
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(R[:, 2], -g.normal, atol=1e-15)
    np.testing.assert_allclose(np.cross(g.c_u, g.c_v), -rho * cu * g.point, atol=1e-15)
    np.testing.assert_allclose(g.frame_curvature, -g.curvature, atol=1e-15)


@pytest.mark.parametrize(("u", "v"), POINTS)
def test_other_surfaces_against_closed_forms(u, v):
    r = 0.05
    g = Cylinder(r).geometry(u, v)  # c = (u, r cos v, r sin v)
    np.testing.assert_allclose(g.metric, np.diag([1.0, r]), atol=1e-15)
    np.testing.assert_allclose(g.curvature, np.diag([0.0, 1 / r]), atol=1e-12)
    np.testing.assert_allclose(g.torsion, 0.0, atol=1e-15)
    np.testing.assert_allclose(g.normal, [0, np.cos(v), np.sin(v)], atol=1e-15)
    R_, r_ = 0.2, 0.05
    g = Torus(R_, r_).geometry(u, v)
    ring = R_ + r_ * np.cos(u)
    np.testing.assert_allclose(g.metric, np.diag([r_, ring]), atol=1e-15)
    np.testing.assert_allclose(g.curvature, np.diag([1 / r_, np.cos(u) / ring]), atol=1e-12)
    np.testing.assert_allclose(g.torsion, [[0.0, -np.sin(u) / ring]], atol=1e-12)
    g = Plane().geometry(u, v)
    np.testing.assert_allclose(g.metric, np.eye(2))
    np.testing.assert_allclose(g.curvature, 0.0)
    np.testing.assert_allclose(g.normal, [0, 0, -1.0])


@pytest.mark.parametrize(("u", "v"), POINTS)
def test_ellipsoid_general_formulas(u, v):
    """The ellipsoid's chart is not orthogonal: M_p is the triangular factor of I_p, K_p is still the
    (symmetric) shape operator, and det K_p is the closed-form Gaussian curvature."""
    a, b, c = 0.1, 0.2, 0.3
    g = Ellipsoid(a, b, c).geometry(u, v)
    assert abs(g.orthogonality) > 1e-6
    np.testing.assert_allclose(g.metric.T @ g.metric, g.first_fundamental_form, atol=1e-15)
    assert g.metric[1, 0] == 0.0
    np.testing.assert_allclose(g.curvature, g.curvature.T, atol=1e-12)
    x, y, z = g.point
    gauss = 1.0 / (a * b * c * (x**2 / a**4 + y**2 / b**4 + z**2 / c**4)) ** 2
    assert np.linalg.det(g.curvature) == pytest.approx(gauss, rel=1e-10)
    gradient = np.array([x / a**2, y / b**2, z / c**2])  # outward normal of x^2/a^2 + ... = 1
    np.testing.assert_allclose(g.normal, gradient / np.linalg.norm(gradient), atol=1e-14)


@pytest.mark.parametrize("surface", SURFACES, ids=lambda s: s.name)
def test_analytic_derivatives_against_finite_differences(surface):
    numeric = ChartSurface(surface.chart)
    for u, v in POINTS:
        for analytic, approx in zip(
            surface.derivatives(u, v), numeric.derivatives(u, v), strict=True
        ):
            np.testing.assert_allclose(analytic, approx, atol=1e-6)


def test_chart_surface_accuracy_on_the_sphere():
    """The documented accuracy: first derivatives ~1e-10, second ~1e-7, of the chart's scale."""
    sphere = Sphere(1.0)
    numeric = ChartSurface(sphere.chart)
    for u, v in POINTS:
        exact, approx = sphere.derivatives(u, v), numeric.derivatives(u, v)
        assert max(np.abs(exact[i] - approx[i]).max() for i in (0, 1)) < 1e-9
        assert max(np.abs(exact[i] - approx[i]).max() for i in (2, 3, 4)) < 1e-6
        g, h = sphere.geometry(u, v), numeric.geometry(u, v)
        np.testing.assert_allclose(h.curvature, g.curvature, atol=1e-6)
        np.testing.assert_allclose(h.torsion, g.torsion, atol=1e-6)


def test_singular_points_raise():
    with pytest.raises(SingularChartError, match="pole"):
        Sphere(1.0).geometry(np.pi / 2, 0.3)
    with pytest.raises(SingularChartError):
        Ellipsoid(1.0, 2.0, 3.0).geometry(-np.pi / 2, 1.0)
    with pytest.raises(pg.InvalidInputError):
        Torus(0.1, 0.2)
    with pytest.raises(pg.InvalidInputError):
        Sphere(-1.0)


@pytest.mark.parametrize("surface", SURFACES, ids=lambda s: s.name)
def test_inverse_charts(surface):
    for u, v in POINTS:
        alpha = surface.inverse_chart(surface.chart(u, v))
        np.testing.assert_allclose(surface.chart(*alpha), surface.chart(u, v), atol=1e-12)
    with pytest.raises(NotOnSurfaceError):
        surface.inverse_chart(surface.chart(0.3, 0.7) + 0.01 * surface.geometry(0.3, 0.7).normal)
    custom = ChartSurface(Sphere(0.3).chart)
    np.testing.assert_allclose(
        custom.inverse_chart(Sphere(0.3).chart(0.3, 0.7), guess=[0.2, 0.6]), [0.3, 0.7]
    )


def seed_path(rho, wu, wv, t):
    """Eq. (32) and its time derivative."""
    p = rho * np.array(
        [np.cos(wu * t) * np.cos(wv * t), np.cos(wu * t) * np.sin(wv * t), np.sin(wu * t)]
    )
    p_dot = rho * np.array(
        [
            -wu * np.sin(wu * t) * np.cos(wv * t) - wv * np.cos(wu * t) * np.sin(wv * t),
            -wu * np.sin(wu * t) * np.sin(wv * t) + wv * np.cos(wu * t) * np.cos(wv * t),
            wu * np.cos(wu * t),
        ]
    )
    return p, p_dot


def test_problem_5_4_path_coordinates_and_theorem_1():
    """alpha(t) = (w_u t, w_v t), alpha_dot = (w_u, w_v); Theorem 1 gives v = (rho w_u,
    rho cos(u) w_v, 0) and, with K_z = -I / rho for the inward frame, omega = (cos(u) w_v, -w_u,
    -sin(u) w_v)."""
    rho, wu, wv = 0.3, 0.4, 1.3
    sphere = Sphere(rho)
    for t in (0.1, 0.7, 1.5):
        p, p_dot = seed_path(rho, wu, wv, t)
        alpha = sphere.inverse_chart(p)
        np.testing.assert_allclose(alpha, [wu * t, wv * t], atol=1e-12)
        alpha_dot = sphere.coordinate_rates(alpha, p_dot)
        np.testing.assert_allclose(alpha_dot, [wu, wv], atol=1e-12)
        u = alpha[0]
        V = sphere.contact_frame_velocity(alpha, alpha_dot)
        np.testing.assert_allclose(V.linear, [rho * wu, rho * np.cos(u) * wv, 0.0], atol=1e-14)
        np.testing.assert_allclose(V.angular, [np.cos(u) * wv, -wu, -np.sin(u) * wv], atol=1e-13)


@pytest.mark.parametrize("surface", SURFACES[:4], ids=lambda s: s.name)
def test_theorem_1_against_pinocchio_log6(surface):
    """The body velocity of the Gauss frame, from differentiating g_oc(t) with pin.log6."""
    alpha0, alpha_dot = np.array([0.3, 0.7]), np.array([0.8, -1.3])
    h = 1e-6
    g = surface.geometry(*alpha0).frame
    ahead = surface.geometry(*(alpha0 + h * alpha_dot)).frame
    behind = surface.geometry(*(alpha0 - h * alpha_dot)).frame
    finite = (pin.log6(g.inverse() * ahead).vector - pin.log6(g.inverse() * behind).vector) / (
        2 * h
    )
    np.testing.assert_allclose(
        surface.contact_frame_velocity(alpha0, alpha_dot).vector, finite, atol=1e-8
    )


def test_gauss_frame_is_a_contact_frame():
    g = Cylinder(0.035).geometry(0.01, 1.2)
    contact = pg.Contact(g.frame, "point_friction", 0.5)
    np.testing.assert_allclose(contact.normal, -g.normal)  # z inward
    # The same frame as the seed's circle of problem 3 (x out of the page, angle from y_o).
    seed = pg.textbook.grasps.circle_contacts(0.035, [1.2])[0]
    np.testing.assert_allclose(contact.normal, seed.normal, atol=1e-15)


@pytest.mark.parametrize(
    "object_surface", [Sphere(0.05), Cylinder(0.035)], ids=["sphere", "cylinder"]
)
def test_rolling_keeps_the_contact(object_surface):
    finger = Sphere(0.011)
    omega = lambda t: np.array([3 * np.cos(2 * t), 2 * np.sin(3 * t), 0.0])  # noqa: E731
    rolled = roll(object_surface, finger, [0.2, 0.3], [-0.1, 1.0], 0.4, omega)
    alpha_o, alpha_f, oMf = rolled.alpha_o, rolled.alpha_f, rolled.oMf
    # The contact points coincide and the normals are opposite along the way (end of the run).
    on_object = object_surface.chart(*alpha_o)
    on_finger = oMf.act(finger.chart(*alpha_f))
    assert np.linalg.norm(on_object - on_finger) < 1e-7
    n_object = object_surface.geometry(*alpha_o).normal
    n_finger = oMf.rotation @ finger.geometry(*alpha_f).normal
    np.testing.assert_allclose(n_object, -n_finger, atol=1e-6)
    # Independent of the charts: the fingertip's centre stays at r_f from the object's surface.
    centre = oMf.translation
    if isinstance(object_surface, Sphere):
        assert np.linalg.norm(centre) == pytest.approx(0.05 + 0.011, abs=1e-7)
    else:
        assert np.hypot(centre[1], centre[2]) == pytest.approx(0.035 + 0.011, abs=1e-7)
    # It rolled somewhere: the contact moved on both surfaces.
    assert np.linalg.norm(alpha_o - [0.2, 0.3]) > 0.05


def test_montana_rejects_a_singular_relative_curvature():
    with pytest.raises(pg.InvalidInputError, match="singular"):
        montana_rates(Plane(), Plane(), [0, 0], [0, 0], 0.0, np.zeros(6))
