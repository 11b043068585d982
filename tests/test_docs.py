"""The API reference (docs/api, built by .ci/run with warnings as errors) covers the public modules,
so a new public name cannot be left out of it."""

from __future__ import annotations

import re
from pathlib import Path

import pingrasp as pg
import pingrasp.dynamics

API = Path(__file__).resolve().parents[1] / "docs" / "api"


def test_the_api_reference_documents_every_public_module():
    pages = {page.name: page.read_text() for page in API.glob("*.rst")}
    index = pages["index.rst"]
    for page in pages:
        if page != "index.rst":
            assert page.removesuffix(".rst") in index, page
    assert ".. automodule:: pingrasp\n   :members:" in pages["pingrasp.rst"]
    for module in ("pingrasp.viz.plots", "pingrasp.viz.viewer"):
        assert f".. automodule:: {module}\n   :members:" in pages["viz.rst"]
    assert ".. automodule:: pingrasp.tolerances\n   :members:" in pages["tolerances.rst"]
    for module in pg.textbook.__all__:
        assert f".. automodule:: pingrasp.textbook.{module}\n   :members:" in pages["textbook.rst"]
    # The dynamics page lists, by name, what pingrasp.dynamics exports beyond pingrasp itself.
    listed = re.search(r":members: (.*)", pages["dynamics.rst"]).group(1).split(", ")
    assert set(listed) == {n for n in pingrasp.dynamics.__all__ if n not in pg.__all__}


#: Modules the changelog names as they were, where it records what became of them.
RENAMED = {
    "pingrasp._kernels",
    "pingrasp.cases",
    "pingrasp.quality",
    "pingrasp.seed_grasps",
    "pingrasp.geometry.surfaces",
    "pingrasp.surfaces",
    "pingrasp.scene.scene.backed_off",
}


def test_the_changelog_names_modules_by_their_paths_today():
    import importlib.util

    import tomllib

    root = API.parents[1]
    text = (root / "CHANGELOG.md").read_text()
    named = set(re.findall(r"`(pingrasp(?:\.[a-z_]+)+)", text)) - RENAMED
    # Packages that pyproject maps from another folder (pingrasp.models is urdf/) exist in an
    # install, not in the checkout the tests import: their folder must exist.
    mapped = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]
    for name, folder in mapped.get("package-dir", {}).items():
        if name in named:
            assert (root / folder).is_dir(), (name, folder)
            named.discard(name)
    gone = []
    for name in sorted(named):
        module, _, attribute = name.rpartition(".")
        try:
            found = importlib.util.find_spec(name) is not None
        except ModuleNotFoundError:
            found = False
        if not found and module:  # pingrasp.module.attribute is fine too
            try:
                found = hasattr(importlib.import_module(module), attribute)
            except ModuleNotFoundError:
                found = False
        if not found:
            gone.append(name)
    assert not gone, gone
    assert named  # the pattern finds the names
