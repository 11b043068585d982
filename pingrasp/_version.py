"""The package version, read by ``pyproject.toml`` (single source)."""

__version__ = "0.1.0"
