"""Surface geometry (seed problem 5): charts, curvature, Theorem 1 and rolling contact."""

from __future__ import annotations

from .surfaces import SINGULAR_TOL as SINGULAR_TOL
from .surfaces import SURFACE_TOL as SURFACE_TOL
from .surfaces import ChartSurface as ChartSurface
from .surfaces import ContactRates as ContactRates
from .surfaces import Cylinder as Cylinder
from .surfaces import Ellipsoid as Ellipsoid
from .surfaces import NotOnSurfaceError as NotOnSurfaceError
from .surfaces import Plane as Plane
from .surfaces import SingularChartError as SingularChartError
from .surfaces import Sphere as Sphere
from .surfaces import Surface as Surface
from .surfaces import SurfaceGeometry as SurfaceGeometry
from .surfaces import Torus as Torus
from .surfaces import contact_rotation as contact_rotation
from .surfaces import montana_rates as montana_rates

__all__ = [
    "SINGULAR_TOL",
    "SURFACE_TOL",
    "ChartSurface",
    "ContactRates",
    "Cylinder",
    "Ellipsoid",
    "NotOnSurfaceError",
    "Plane",
    "SingularChartError",
    "Sphere",
    "Surface",
    "SurfaceGeometry",
    "Torus",
    "contact_rotation",
    "montana_rates",
]
