"""Pictures: the meshcat viewer (served on 127.0.0.1 only) and matplotlib plots. Both optional:
import ``pingrasp.viz.viewer`` or ``pingrasp.viz.plots`` explicitly.
"""

from __future__ import annotations

__all__: list[str] = []
