"""Regenerate the README's pictures from the code as it is, and record what drew them.

Writes ``docs/demo.png`` (the demo's page, ``pingrasp demo --html``: ``GraspReport.to_html``, in headless Chromium),
``docs/plan_bottle.png`` (``pingrasp plan --object bottle --html``'s grid of the top six grasps)
and ``docs/gws_tripod.png`` (``plot_wrench_space`` of the demo's grasp, at the scene's torque
scale), then ``docs/screenshots.json``: the SHA-256 of every source file that draws them and of
every picture. ``tests/test_readme.py`` fails when a drawing source changed since the pictures
were made (run this script again) or a picture was replaced by hand.

Usage::

    python scripts/screenshots.py            # needs Debian's chromium and matplotlib
    python scripts/screenshots.py --check    # only say whether the pictures are current
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
RECORD = DOCS / "screenshots.json"
#: The files whose content decides what the pictures look like.
SOURCES = (
    "pingrasp/viz/viewer.py",
    "pingrasp/viz/plots.py",
    "pingrasp/report.py",
    "scripts/screenshots.py",
)
PICTURES = ("demo.png", "plan_bottle.png", "gws_tripod.png")
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--virtual-time-budget=10000",
)


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def record() -> dict:
    """What the pictures were drawn by, and what they are, as ``docs/screenshots.json`` holds it."""
    return {
        "sources": {name: digest(ROOT / name) for name in SOURCES},
        "pictures": {name: digest(DOCS / name) for name in PICTURES},
    }


def screenshot(page: Path, png: Path, size: str) -> None:
    """Render an HTML page in headless Chromium into ``png`` (written through a temporary name)."""
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        sys.exit("screenshots: error: chromium is missing (apt-get install chromium)")
    profile = tempfile.mkdtemp()
    partial = png.with_name(png.name + ".partial.png")
    try:
        subprocess.run(
            [
                browser,
                *CHROMIUM_FLAGS,
                f"--window-size={size}",
                f"--user-data-dir={profile}",
                f"--screenshot={partial}",
                page.as_uri(),
            ],
            capture_output=True,
            timeout=180,
            check=True,
        )
        partial.replace(png)
    finally:
        shutil.rmtree(profile, ignore_errors=True)
        partial.unlink(missing_ok=True)


def draw(folder: Path) -> None:
    import pingrasp as pg
    from pingrasp.viz.plots import plot_wrench_space
    from pingrasp.viz.viewer import grid_html

    # The demo's page, as `pingrasp demo --html` writes it.
    scene = pg.load_scene("cylinder")
    report = pg.analyze_grasp(scene, scene.close_hand())
    demo = folder / "demo.html"
    demo.write_text(report.to_html())
    screenshot(demo, DOCS / "demo.png", "900,650")
    # The plan grid of the bottle, six tiles in three columns (1200 px wide: 2 rows of 320 px).
    bottle = pg.load_scene("bottle", free_object=True)
    plan = pg.plan_grasps(bottle, n_samples=60, seed=0)
    grid = folder / "plan.html"
    grid.write_text(grid_html(bottle, plan.grasps[:6], columns=3))
    screenshot(grid, DOCS / "plan_bottle.png", "1200,640")
    # The wrench space of the demo's grasp, at the scene's torque scale.
    figure = plot_wrench_space(report.grasp.contacts, object_radius=scene.object_radius)
    partial = DOCS / "gws_tripod.partial.png"
    figure.savefig(partial, dpi=90)
    partial.replace(DOCS / "gws_tripod.png")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only compare with the record")
    args = parser.parse_args(argv)
    if args.check:
        current = record()
        kept = json.loads(RECORD.read_text())
        stale = [n for n, h in current["sources"].items() if kept["sources"].get(n) != h]
        print("current" if not stale else f"stale: {', '.join(stale)} changed")
        return 0 if not stale else 1
    with tempfile.TemporaryDirectory() as folder:
        draw(Path(folder))
    partial = RECORD.with_suffix(".partial")
    partial.write_text(json.dumps(record(), indent=1) + "\n")
    partial.replace(RECORD)
    print(f"wrote {', '.join(PICTURES)} and {RECORD.name} in {DOCS}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
