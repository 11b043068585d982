"""The meshcat viewer: loopback-only server, static export, and a real browser's rendering."""

from __future__ import annotations

import html as _html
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
from pingrasp.viz.viewer import TILE_LABEL_PX, GraspViewer, LocalMeshcatServer, grid_html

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
            info={"force closure": "yes", "epsilon": "0.0700 N", "mu": 0.5},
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


def needs_chromium():
    if CHROMIUM is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is missing: .ci/run installs Debian's chromium")
        pytest.skip("chromium is not installed (apt-get install chromium)")


def chromium(html: Path, *args: str, size: str = "900,650") -> str:
    """Run headless Chromium on a page (``--screenshot=...`` or ``--dump-dom``); its output."""
    profile = tempfile.mkdtemp()
    flags = [f for f in CHROMIUM_FLAGS if not f.startswith("--window-size")]
    page = html.as_uri()
    try:
        return subprocess.run(
            [CHROMIUM, *flags, f"--window-size={size}", f"--user-data-dir={profile}", *args, page],
            capture_output=True,
            timeout=120,
            check=True,
            text=True,
        ).stdout
    finally:
        shutil.rmtree(profile, ignore_errors=True)


def colour_masks(pixels: np.ndarray) -> dict[str, np.ndarray]:
    """The drawing colours as masks: magenta forces, teal cones, the object's translucent blue,
    and red (the epsilon ball, the frames' x axes)."""
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    return {
        "magenta": (r > 150) & (g < 90) & (b > 100) & (b < 210),
        "teal": (r < 80) & (g > 120) & (b > 120) & (np.abs(g - b) < 50),
        "object": (b - r > 50) & (b > 120) & (b - g > 25),
        "red": (r > 170) & (g < 90) & (b < 90),
    }


@pytest.mark.subprocess
def test_headless_chromium_renders_the_scene_beside_its_panel_and_inset(exported, tmp_path):
    needs_chromium()
    png = tmp_path / "grasp.png"
    screenshot(exported, png)
    image = Image.open(png).convert("RGB")
    assert image.size == (900, 650)
    pixels = np.asarray(image).astype(float)
    split = int(GraspViewer.MAIN_VIEW[2] * 900)  # the scene left of it, panel and inset right
    scene = pixels[:, :split]
    # The scene covers a good share of its view: pixels far from meshcat's background gradient
    # (from (135, 206, 250) at the top to (25, 25, 112) at the bottom); nothing covers it.
    rows = np.linspace(0.0, 1.0, scene.shape[0])[:, None, None]
    background = (1 - rows) * np.array([135, 206, 250]) + rows * np.array([25, 25, 112])
    drawn = np.abs(scene - background).sum(axis=2) > 25
    assert drawn.mean() > 0.15, drawn.mean()
    masks = colour_masks(scene)
    assert masks["magenta"].sum() > 30  # the force arrows
    assert masks["teal"].sum() > 50  # the cones
    assert masks["red"].sum() > 30  # the x axes of the contact frames
    # The panel at the top right: light, with dark text.
    top = int(GraspViewer.INSET_VIEW[1] * 650)
    panel = pixels[10 : top - 10, split + 10 : 890]
    assert (panel.mean(axis=2) > 230).mean() > 0.5 and (panel.mean(axis=2) < 80).sum() > 300
    # The inset below it: the force slice (blue) and its epsilon ball (red) on a light ground
    # that reaches the bottom of the window.
    inset = pixels[top + 5 : 600, split + 5 : 895]
    assert (inset.mean(axis=2) > 200).mean() > 0.5
    assert ((inset[..., 2] - inset[..., 0]) > 40).sum() > 400  # the blue hull
    assert colour_masks(inset)["red"].sum() > 10  # the epsilon ball
    ground = np.abs(pixels[585:595, split + 5 : 895] - [247, 248, 250]).sum(axis=2) < 12
    assert ground.mean() > 0.5
    dom = chromium(exported, "--dump-dom")
    for name in ("f_x [N]", "f_y [N]", "f_z [N]"):
        assert name in dom  # the axes' labels, placed by the page
    # The inset's epsilon is ferrari_canny's (the exact cones, at the object's torque scale).
    scene = pg.load_scene("cylinder")
    epsilon = pg.ferrari_canny(scene.close_hand().contacts, object_radius=scene.object_radius)
    assert "each axis runs 0 to 1 N" in dom and f"epsilon = {epsilon.epsilon:.4g} N" in dom


class Node:
    """Stands for a meshcat node: keeps what is drawn at it."""

    def __init__(self):
        self.children, self.transform, self.object = {}, None, None

    def __getitem__(self, key):
        return self.children.setdefault(key, Node())

    def set_object(self, geometry, material=None):
        self.object = geometry

    def set_transform(self, matrix):
        self.transform = np.asarray(matrix)


def test_wrench_slice_turns_with_the_object_at_the_scene_scale_and_its_ball_shows():
    # The force slice is drawn with the object's rotation (it used to be placed with the
    # translation only, so a rotated pose drew it wrongly oriented).
    from pingrasp.viz.plots import wrench_space_slices
    from pingrasp.viz.viewer import MIN_BALL_SHARE, _draw_wrench_inset

    from .grasps import tilted_tripod

    wMo = pin.SE3(pin.rpy.rpyToMatrix(0.4, -0.7, 1.1), np.array([0.1, 0.2, 0.3]))
    contacts = tilted_tripod(0.3, 0.6)
    overlay = Node()
    inset = _draw_wrench_inset(overlay, contacts, wMo, 0.05, 0.05)
    for name in ("hull", "epsilon_ball"):
        transform = overlay.children[name].transform
        np.testing.assert_allclose(transform[:3, :3], wMo.rotation, atol=1e-12)
    # The epsilon written is the scene's (torque scale 1 / object radius), as the CLI reports.
    epsilon = pg.ferrari_canny(contacts, object_radius=0.05).epsilon
    assert f"epsilon = {epsilon:.4g} N" in inset.caption
    axis = float(inset.caption.split("runs 0 to ")[1].split(" N")[0])
    assert np.abs(wrench_space_slices(contacts, object_radius=0.05).forces).max() <= axis
    assert axis / 10 ** np.floor(np.log10(axis)) in (1.0, 2.0, 5.0)
    drawn = overlay.children["epsilon_ball"].object.radius
    assert drawn == pytest.approx(max(epsilon, MIN_BALL_SHARE * axis) * 0.05 / axis)
    # The three axes are one radius long, along the object's axes, and labelled at their tips.
    assert [text for text, _ in inset.labels] == ["f_x [N]", "f_y [N]", "f_z [N]"]
    for k, (_, point) in enumerate(inset.labels):
        np.testing.assert_allclose(point - inset.target, 1.3 * 0.05 * wMo.rotation[:, k])
    # A small epsilon is drawn at the smallest size, and the caption says so.
    small = _draw_wrench_inset(Node(), tilted_tripod(0.5, 0.6), wMo, 0.05, 0.05)
    assert small is not None and "drawn larger" in small.caption


def test_an_empty_or_wrongly_scaled_scene_explains_itself(tmp_path):
    from pingrasp.viz.viewer import scene_notes

    from .hostile.test_models import cube, stl

    (tmp_path / "cube_mm.stl").write_text(stl(cube(40.0)))  # a 8 cm cube in millimetres
    with pytest.warns(UserWarning, match="across"):
        huge = pg.load_scene(tmp_path / "cube_mm.stl")
    assert huge.object_radius > 2.0
    with GraspViewer(huge) as viewer:
        viewer.show(huge.neutral())  # nothing touches: the hand is inside a 70 m cube
        html = viewer.static_html()
    notes = scene_notes(huge, [])
    assert any("--scale 0.001" in n for n in notes) and any("nothing touches" in n for n in notes)
    for note in notes:
        assert _html.escape(note, quote=True) in html
    (tmp_path / "cube_small.stl").write_text(stl(cube(0.001)))
    with pytest.warns(UserWarning, match="across"):
        tiny = scene_notes(pg.load_scene(tmp_path / "cube_small.stl"), [])
    assert any("--scale" in n for n in tiny) and len(tiny) == 2
    sensible = pg.load_scene("cylinder")
    assert scene_notes(sensible, sensible.close_hand().contacts) == []


@pytest.fixture(scope="module")
def grid_page(tmp_path_factory):
    scene = pg.load_scene("box", free_object=True)
    plan = pg.plan_grasps(scene, n_samples=24, refine=0, seed=2)
    grasps = plan.grasps[:6]
    assert len(grasps) >= 4
    path = tmp_path_factory.mktemp("grid") / "grid.html"
    path.write_text(grid_html(scene, grasps, columns=3))
    return path, grasps


@pytest.mark.subprocess
def test_a_grid_labels_every_tile_and_frames_its_grasp_inside_it(grid_page):
    needs_chromium()
    path, grasps = grid_page
    rows = (len(grasps) + 2) // 3
    size = f"1200,{rows * 320}"  # rows of 80vw / 3 columns
    dom = _html.unescape(chromium(path, "--dump-dom", size=size))
    for rank, grasp in enumerate(grasps):
        assert f"#{rank + 1}  epsilon {grasp.epsilon:.4f} N  force closure ({grasp.status})" in dom
    png = path.with_suffix(".png")
    chromium(path, f"--screenshot={png}", size=size)
    pixels = np.asarray(Image.open(png).convert("RGB")).astype(float)
    width, height = 400, 320
    for k in range(len(grasps)):
        row, column = divmod(k, 3)
        left, top = round(column * width) + 2, round(row * height) + 2 + TILE_LABEL_PX
        right, bottom = round((column + 1) * width) - 2, round((row + 1) * height) - 2
        tile = pixels[top:bottom, left:right]
        masks = colour_masks(tile)
        assert masks["object"].sum() > 500, k  # the object, in its colour
        assert masks["magenta"].sum() > 20, k  # the holding forces
        grasp = masks["object"] | masks["teal"] | masks["magenta"]
        ring = np.zeros(grasp.shape, bool)
        ring[:4], ring[-4:], ring[:, :4], ring[:, -4:] = True, True, True, True
        assert not (grasp & ring).any(), k  # nothing of the grasp reaches the tile's edge
        # The tile's own ground (not the page's white) fills the rest of it.
        assert (np.abs(tile - [238, 241, 245]).sum(axis=2) < 10).mean() > 0.4, k


def test_a_grid_draws_each_mesh_once(tmp_path):
    from benchmarks.bench_plan import mug_urdf

    scene = pg.load_scene(mug_urdf(tmp_path), hand="allegro", inertia="geometry")
    grasp = scene.close_hand()
    assert grasp.contacts
    one = len(grid_html(scene, [grasp]))
    many = len(grid_html(scene, [grasp] * 28))
    # The Allegro's three like fingers share their link meshes, and 28 tiles one copy of each.
    assert many <= 3_000_000 and many - one <= 27 * 25_000, (one, many)
    with pytest.raises(pg.ViewerError, match="one per grasp"):
        grid_html(scene, [grasp], labels=["a", "b"])
    with pytest.raises(pg.ViewerError, match="no grasps"):
        grid_html(scene, [])


def test_scenes_and_grasps_display_themselves_in_jupyter():
    import html

    scene = pg.load_scene("cylinder")
    grasp = scene.close_hand(mu=0.5)
    page = grasp._repr_html_()
    assert page.startswith("<iframe srcdoc=") and "sandbox" in page
    inner = html.unescape(page.split('srcdoc="', 1)[1].split('" style=', 1)[0])
    assert "MeshCat" in inner and "pingrasp-overlay" in inner and "epsilon" in inner
    assert "MeshCat" in html.unescape(scene._repr_html_())


def test_force_arrows_are_scaled_by_the_largest_force_or_by_newtons():
    from pingrasp.viz.viewer import _draw_grasp

    from .grasps import tilted_tripod

    contacts = tilted_tripod(0.3, 0.6)
    forces = pg.optimal_contact_forces(contacts, [0, 0, -3.0, 0, 0, 0]).forces
    magnitudes = [float(np.linalg.norm(forces[3 * i : 3 * i + 3])) for i in range(3)]

    def lengths(**scale):
        node = Node()
        _draw_grasp(
            node,
            contacts,
            forces,
            pin.SE3.Identity(),
            triad_scale=0.01,
            cone_height=0.01,
            width=1e-4,
            **scale,
        )
        return [
            sum(node.children[f"contact_{i}"].children[f"force_{k}"].object.height for k in (0, 1))
            for i in range(3)
        ]

    np.testing.assert_allclose(
        lengths(force_length=0.05), 0.05 * np.array(magnitudes) / max(magnitudes)
    )
    np.testing.assert_allclose(
        lengths(force_length=0.05, force_scale=0.002), 0.002 * np.array(magnitudes)
    )
