"""The meshcat viewer: loopback-only server, static export, and a real browser's rendering."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import psutil
import pytest
from PIL import Image

import pingrasp as pg
from pingrasp.viewer import GraspViewer, LocalMeshcatServer

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMIUM_FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--window-size=900,650", "--virtual-time-budget=8000",
]  # fmt: skip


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
        viewer.show(grasp.q, grasp.contacts, hold.forces)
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
        subprocess.run([CHROMIUM, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", f"--screenshot={png}",
                        html.as_uri()], capture_output=True, timeout=120, check=True)  # fmt: skip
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
