"""Loads the shared hypothesis profile (see strategies.py) before any test runs."""

from . import strategies  # noqa: F401
