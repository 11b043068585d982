"""The meshcat viewer: loopback-only server, static export, and a real browser's rendering."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import psutil
import pytest
from PIL import Image

import pingrasp as pg
from pingrasp.viz.viewer import GraspViewer, LocalMeshcatServer

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--window-size=900,650",
    "--virtual-time-budget=8000",
]


def test_server_listens_on_loopback_only_and_is_shut_down():
    with LocalMeshcatServer() as server:
        process = psutil.Process(server.process.pid)
        sockets = [
            c for c in process.net_connections(kind="inet") if c.status == psutil.CONN_LISTEN
        ]
        assert len(sockets) == 2
        assert all(s.laddr.ip == "127.0.0.1" for s in sockets), sockets
        assert server.web_url.startswith("http://127.0.0.1:")
    assert not process.is_running() or process.status() == psutil.STATUS_ZOMBIE


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    scene = pg.load_scene("cylinder")
    grasp = scene.close_hand()
    hold = pg.optimal_contact_forces(grasp.contacts, scene.gravity_wrench(grasp.q))
    with GraspViewer(scene) as viewer:
        viewer.show(
            grasp,  # a HandGrasp: its q and its contacts
            None,
            hold.forces,
            info={"force closure": "yes", "epsilon": "0.0669 N", "mu": 0.5},
        )
        html = viewer.static_html()
        pid = viewer.server.process.pid
    assert not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
    path = tmp_path_factory.mktemp("view") / "grasp.html"
    path.write_text(html)
    return path


def test_static_html_is_self_contained(exported):
    html = exported.read_text()
    assert "MeshCat" in html and "<script" in html
    assert "http://" not in html.split("<script", 1)[0]  # nothing fetched from a server


def screenshot(html: Path, png: Path) -> None:
    profile = tempfile.mkdtemp()
    try:
        subprocess.run(
            [
                CHROMIUM,
                *CHROMIUM_FLAGS,
                f"--user-data-dir={profile}",
                f"--screenshot={png}",
                html.as_uri(),
            ],
            capture_output=True,
            timeout=120,
            check=True,
        )
    finally:
        shutil.rmtree(profile, ignore_errors=True)


def test_headless_chromium_renders_the_scene(exported, tmp_path):
    if CHROMIUM is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is missing: .ci/run installs Debian's chromium")
        pytest.skip("chromium is not installed (apt-get install chromium)")
    png = tmp_path / "grasp.png"
    screenshot(exported, png)
    image = Image.open(png).convert("RGB")
    assert image.size == (900, 650)
    colours = image.getcolors(maxcolors=1 << 20)
    assert colours is not None and len(colours) > 200  # not blank, not a single colour
    # The hand and object fill the middle: there the picture is not the background's gradient.
    middle = image.crop((300, 200, 600, 450)).convert("L")
    assert len(set(middle.getcolors(maxcolors=1 << 16))) > 50
    pixels = np.asarray(image).astype(float)
    # The scene covers a good share of the frame: pixels far from meshcat's background gradient
    # (from (135, 206, 250) at the top to (25, 25, 112) at the bottom), outside the text overlay.
    rows = np.linspace(0.0, 1.0, pixels.shape[0])[:, None, None]
    background = (1 - rows) * np.array([135, 206, 250]) + rows * np.array([25, 25, 112])
    scene_pixels = np.abs(pixels - background).sum(axis=2) > 25
    scene_pixels[:120, :460] = False  # the text overlay
    scene_pixels[:22, 650:] = False  # meshcat's "Open Controls" bar
    assert scene_pixels.mean() > 0.10, scene_pixels.mean()  # about 14 % with the defaults
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    assert ((r > 150) & (g < 90) & (b > 100) & (b < 210)).sum() > 30  # magenta force arrows
    assert ((r < 80) & (g > 120) & (b > 120) & (np.abs(g - b) < 50)).sum() > 200  # teal cones
    assert ((r > 170) & (g < 90) & (b < 90)).sum() > 30  # the red epsilon ball (and x axes)
    # The overlay: a light box at the top left with dark text in it.
    box = pixels[15:105, 15:440]
    assert (box.mean(axis=2) > 230).mean() > 0.5 and (box.mean(axis=2) < 80).sum() > 300


def test_wrench_slice_turns_with_the_object():
    # The force slice is drawn beside the object with the object's rotation (it used to be placed
    # with the translation only, so a rotated pose drew it wrongly oriented).
    class Node:
        def __init__(self):
            self.children, self.transform = {}, None

        def __getitem__(self, key):
            return self.children.setdefault(key, Node())

        def set_object(self, *args):
            pass

        def set_transform(self, matrix):
            self.transform = np.asarray(matrix)

    from .grasps import tilted_tripod

    wMo = pin.SE3(pin.rpy.rpyToMatrix(0.4, -0.7, 1.1), np.array([0.1, 0.2, 0.3]))
    overlay = Node()
    GraspViewer._draw_wrench_slice(None, overlay, tilted_tripod(0.3, 0.6), wMo, 0.05, None)
    for name in ("wrench_hull", "epsilon_ball"):
        transform = overlay.children[name].transform
        np.testing.assert_allclose(transform[:3, :3], wMo.rotation, atol=1e-12)


def test_scenes_and_grasps_display_themselves_in_jupyter():
    import html

    scene = pg.load_scene("cylinder")
    grasp = scene.close_hand(mu=0.5)
    page = grasp._repr_html_()
    assert page.startswith("<iframe srcdoc=") and "sandbox" in page
    inner = html.unescape(page.split('srcdoc="', 1)[1].split('" style=', 1)[0])
    assert "MeshCat" in inner and "pingrasp-overlay" in inner and "epsilon" in inner
    assert "MeshCat" in html.unescape(scene._repr_html_())
