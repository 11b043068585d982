"""meshcat views of a grasp: hand, object, contact frames, friction cones, forces, wrench hull.

Optional: ``import pingrasp.viz.viewer`` (``pingrasp`` itself does not import it). The meshcat server is
started by :class:`LocalMeshcatServer` and listens on 127.0.0.1 only (meshcat's stock server binds
every interface). The robot is drawn with Pinocchio's ``MeshcatVisualizer``.

Drawing conventions (see :meth:`GraspViewer.show`), the same in every picture: each contact frame as
solid axes (x red, y green, z blue, z into the object); each friction cone, of the coefficient in use,
teal, with its apex at the contact and opening into the object (the set the contact force lies in);
each contact force as a magenta arrow from the contact along the force (into the semi-transparent
object); the force slice of the grasp wrench space with its epsilon ball and force axes in an inset of
its own; a text panel. One camera rule (:func:`_framing`) frames the demo's scene and every tile of a
:func:`grid_html` page. Pages with several views (the inset, the tiles) draw one copy of each mesh in
one WebGL canvas, a viewport per view.
"""

from __future__ import annotations

import base64
import collections
import contextlib
import hashlib
import html as _html
import io
import json
import os
import queue
import re
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import IO, Any

import meshcat
import meshcat.geometry as mg
import meshcat.transformations as mt
import numpy as np
import numpy.typing as npt
import pinocchio as pin
from pinocchio.visualize import MeshcatVisualizer
from scipy.spatial import ConvexHull, QhullError

from .._validation import check_positive
from ..core.contact import Contact, ContactModel
from ..errors import PingraspError, ViewerError
from ..planning.planner import PlannedGrasp
from ..scene.scene import MESH_EXTENT_WARNING, HandGrasp, Scene
from ..tolerances import ROUNDING

__all__ = [
    "MIN_BALL_SHARE",
    "OBJECT_COLOUR",
    "SERVER_START_TIMEOUT",
    "TILE_LABEL_PX",
    "GraspViewer",
    "LocalMeshcatServer",
    "ViewerError",
    "draw_frame",
    "draw_path",
    "grid_html",
    "notebook_html",
    "scene_notes",
]

SERVER_START_TIMEOUT = 20.0  # [s]


def _escape(text: str) -> str:
    return _html.escape(text, quote=True)


class LocalMeshcatServer:
    """A meshcat server on 127.0.0.1, in a subprocess; a context manager that stops it.

    Attributes:
        zmq_url: the ZeroMQ address the visualizer talks to.
        web_url: the page to open in a browser.
        process: the server's ``subprocess.Popen``.
    """

    #: The server's command line (a test may point it at a server that fails).
    command: tuple[str, ...] = (sys.executable, "-u", "-m", "pingrasp.viz._meshcat_server")

    def __init__(self, timeout: float = SERVER_START_TIMEOUT) -> None:
        timeout = check_positive(timeout, "timeout", "[s]")
        # stdin is a pipe whose write end only this process holds: when it ends, however it ends,
        # the server reads end-of-file and exits (see pingrasp.viz._meshcat_server).
        self.process = subprocess.Popen(
            list(self.command),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            stdin=subprocess.PIPE,
            env={**os.environ, "PINGRASP_PARENT_PID": str(os.getpid())},
        )
        self._lines: queue.Queue[str | None] = queue.Queue()
        self._errors: collections.deque[str] = collections.deque(maxlen=20)
        # Both pipes are drained for the server's whole life, so that it never blocks on a full pipe.
        self._drains = [
            threading.Thread(target=self._drain, args=(stream, lines), daemon=True)
            for stream, lines in ((self.process.stdout, self._lines), (self.process.stderr, None))
        ]
        for thread in self._drains:
            thread.start()
        urls: dict[str, str] = {}
        deadline = time.monotonic() + timeout
        while len(urls) < 2:
            remaining = deadline - time.monotonic()
            why = f"no address within {timeout:g} s"
            try:
                line = self._lines.get(timeout=remaining) if remaining > 0 else None
            except queue.Empty:
                line = None
            else:
                why = "its output ended" if line is None else why
            if line is None:  # end of output, or the deadline
                self.close()
                detail = " | ".join(self._errors) or "no error output"
                raise ViewerError(f"the meshcat server did not start ({why}): {detail}")
            key, _, value = line.strip().partition("=")
            if key in ("zmq_url", "web_url"):
                urls[key] = value
        self.zmq_url, self.web_url = urls["zmq_url"], urls["web_url"]

    def _drain(self, stream: IO[bytes], lines: queue.Queue[str | None] | None) -> None:
        try:
            for raw in iter(stream.readline, b""):
                text = raw.decode("utf-8", "replace").rstrip()
                if lines is not None:
                    lines.put(text)
                elif text:
                    self._errors.append(text)
        except (OSError, ValueError):  # the stream was closed
            pass
        if lines is not None:
            lines.put(None)

    def close(self) -> None:
        """Stop the server and wait for it."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:  # pragma: no cover - a stuck server
                self.process.kill()
                self.process.wait()
        for thread in self._drains:
            thread.join(timeout=2.0)
        for stream in (self.process.stdin, self.process.stdout, self.process.stderr):
            if stream is not None:
                with contextlib.suppress(OSError):
                    stream.close()

    def __enter__(self) -> LocalMeshcatServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _arrow(length: float, radius: float) -> list[tuple[mg.Geometry, np.ndarray]]:
    """A shaft and a head along +y (meshcat cylinders' axis), from y = 0 to y = length."""
    head = min(0.3 * length, 6 * radius)
    shaft = max(length - head, 1e-9)
    return [
        (mg.Cylinder(shaft, radius), mt.translation_matrix([0.0, shaft / 2, 0.0])),
        (
            mg.Cylinder(head, radiusTop=0.0, radiusBottom=2.5 * radius),
            mt.translation_matrix([0.0, shaft + head / 2, 0.0]),
        ),
    ]


def draw_frame(
    node: meshcat.Visualizer, homogeneous: np.ndarray, length: float, width: float | None = None
) -> None:
    """Draw a frame (4 x 4 pose) at a meshcat node as three solid arrows, x red, y green, z blue
    (WebGL draws lines 1 px wide whatever their width: solid axes stay visible)."""
    width = length / 20 if width is None else width
    for axis, colour in enumerate((0xE02020, 0x20B020, 0x2040E0)):
        direction = homogeneous[:3, axis]
        for k, (geometry, local) in enumerate(_arrow(length, width / 2)):
            node[f"axis_{axis}_{k}"].set_object(geometry, mg.MeshLambertMaterial(color=colour))
            node[f"axis_{axis}_{k}"].set_transform(
                mt.translation_matrix(homogeneous[:3, 3]) @ _y_to(direction) @ local
            )


def draw_path(
    node: meshcat.Visualizer, points: np.ndarray, radius: float, colour: int = 0xCC2222
) -> None:
    """Draw a polyline (points (3, N)) at a meshcat node as a tube of cylinders ``radius`` thick."""
    for k in range(points.shape[1] - 1):
        a, b = points[:, k], points[:, k + 1]
        length = float(np.linalg.norm(b - a))
        if length == 0.0:
            continue
        pose = mt.translation_matrix((a + b) / 2) @ _y_to((b - a) / length)
        node[f"segment_{k}"].set_object(
            mg.Cylinder(length, radius), mg.MeshLambertMaterial(color=colour)
        )
        node[f"segment_{k}"].set_transform(pose)


def _y_to(direction: np.ndarray) -> np.ndarray:
    """A rotation matrix (4 x 4) taking +y to the unit vector ``direction``."""
    rotation = pin.Quaternion.FromTwoVectors(np.array([0.0, 1.0, 0.0]), direction).matrix()
    out = np.eye(4)
    out[:3, :3] = rotation
    return out


def _aim_camera(
    viewer: meshcat.Visualizer,
    target: np.ndarray,
    distance: float,
    direction: tuple[float, float, float],
) -> None:
    """Aim meshcat's default camera at ``target`` (world) from ``distance`` [m] along ``direction``,
    given in the camera node's y-up axes: (x, y_up, z) = (right, up, towards the viewer)."""
    viewer["/Cameras/default"].set_transform(mt.translation_matrix(target))
    offset = distance * np.asarray(direction) / np.linalg.norm(direction)
    viewer["/Cameras/default/rotated/<object>"].set_property("position", offset.tolist())


#: The object's colour in every picture: the shipped objects' blue, semi-transparent so that the
#: contacts behind it and the forces inside it show (RGBA, 0-1).
OBJECT_COLOUR = (0.2, 0.5, 0.8, 0.45)
_FOV = 75.0  # meshcat's default camera, the one the demo page opens with [deg]
_TEAL, _MAGENTA, _HULL, _BALL = 0x00B3B3, 0xE0119D, 0x3366CC, 0xFF2020


def scene_notes(scene: Scene, contacts: Sequence[Contact]) -> list[str]:
    """What a picture of ``scene`` with these contacts must say when it would otherwise look empty:
    no contact, or an object whose size (twice its bounding-sphere radius) is outside
    :data:`~pingrasp.scene.scene.MESH_EXTENT_WARNING`, which suggests the wrong units."""
    notes = []
    size = 2.0 * scene.object_radius
    low, high = MESH_EXTENT_WARNING
    if size < low or size > high:
        hint = (
            "a mesh in millimetres? pass --scale 0.001 (load_scene(..., scale=0.001))"
            if size > high
            else "a mesh in metres drawn too small? check --scale (load_scene(..., scale=))"
        )
        notes.append(f"the object is {size:.4g} m across, outside {low:g}-{high:g} m: {hint}")
    if not contacts:
        notes.append(
            "nothing touches the object: no contact, no force (move the hand with --pose, or "
            "check the object's size and --scale)"
        )
    return notes


def _framing(
    wMo: pin.SE3, contacts: Sequence[Contact], radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """The camera rule of every picture: the target (world) and the eye (world) [m].

    The camera looks at the mean of the object origin and the contacts from the side the contacts
    face (against their mean inward normal; a three-quarter view when they face all round), raised
    by half a unit, from 2.7 object radii: with meshcat's 75 degree field of view the object spans
    about half the frame's height.
    """
    points = [wMo.translation] + [(wMo * c.oMc).translation for c in contacts]
    centre = np.mean(points, axis=0)
    normals = [(wMo * c.oMc).rotation[:, 2] for c in contacts]
    view = -np.mean(normals, axis=0) if normals else np.array([1.0, -1.0, 0.6])
    if np.linalg.norm(view) < 0.3:  # contacts all round
        view = np.array([1.0, -1.0, 0.6])
    view = view / np.linalg.norm(view) + np.array([0.0, 0.0, 0.5])
    return centre, centre + 2.7 * radius * view / np.linalg.norm(view)


def _draw_grasp(
    node: Any,
    contacts: Sequence[Contact],
    forces: np.ndarray | None,
    wMo: pin.SE3,
    *,
    triad_scale: float,
    cone_height: float,
    force_length: float | None,
    width: float,
    triads: bool = True,
    force_scale: float | None = None,
) -> None:
    """Each contact's frame (``triads``; else a dot where no cone marks it), its friction cone
    (teal, apex at the contact, opening into the object: the set the contact force lies in) and
    its force (magenta, from the contact along the force: ``force_scale`` [m/N] long per newton
    when given, else the longest ``force_length`` long, default ``cone_height * 1.5``)."""
    vectors = []
    start = 0
    for contact in contacts:
        if forces is not None:
            f_c = np.asarray(forces)[start : start + contact.m]
            local = f_c[:3] if contact.m > 1 else np.array([0.0, 0.0, f_c[0]])
            vectors.append((wMo * contact.oMc).rotation @ local)
        start += contact.m
    longest = max((float(np.linalg.norm(f)) for f in vectors), default=0.0)
    force_length = 1.5 * cone_height if force_length is None else force_length
    for i, contact in enumerate(contacts):
        wMc = wMo * contact.oMc
        child = node[f"contact_{i}"]
        if triads:
            draw_frame(child, wMc.homogeneous, triad_scale, width)
        elif contact.contact_model is ContactModel.FRICTIONLESS:  # no cone marks the contact
            child["dot"].set_object(mg.Sphere(2 * width), mg.MeshLambertMaterial(color=0x202020))
            child["dot"].set_transform(mt.translation_matrix(wMc.translation))
        if contact.contact_model is not ContactModel.FRICTIONLESS:
            # meshcat's cylinder runs along +y with radiusTop at +y: the apex (radius 0) at -y.
            inward = wMc.rotation[:, 2]
            cone = mg.Cylinder(cone_height, radiusTop=contact.mu * cone_height, radiusBottom=0.0)
            pose = mt.translation_matrix(wMc.translation + inward * cone_height / 2) @ _y_to(inward)
            child["cone"].set_object(
                cone, mg.MeshLambertMaterial(color=_TEAL, opacity=0.45, transparent=True)
            )
            child["cone"].set_transform(pose)
        if i < len(vectors) and longest > 0:
            magnitude = float(np.linalg.norm(vectors[i]))
            if magnitude > 0:
                direction = vectors[i] / magnitude
                length = (
                    magnitude * force_scale
                    if force_scale is not None
                    else magnitude / longest * force_length
                )
                for k, (geometry, local) in enumerate(_arrow(length, width)):
                    child[f"force_{k}"].set_object(geometry, mg.MeshLambertMaterial(color=_MAGENTA))
                    child[f"force_{k}"].set_transform(
                        mt.translation_matrix(wMc.translation) @ _y_to(direction) @ local
                    )


def _round_up(value: float) -> float:
    """The smallest 1, 2 or 5 times a power of ten that is at least ``value`` (> 0)."""
    power = 10.0 ** np.floor(np.log10(value))
    return float(
        next(m * power for m in (1.0, 2.0, 5.0, 10.0) if m * power >= value * (1 - ROUNDING))
    )


@dataclass(frozen=True)
class _Inset:
    """The wrench-space inset of a page: where its nodes are (world), what its caption says, and
    where its axis labels sit (world points)."""

    target: np.ndarray
    distance: float
    caption: str
    labels: tuple[tuple[str, np.ndarray], ...]


#: The smallest drawn radius of the epsilon ball, as a share of the inset's axis length.
MIN_BALL_SHARE = 0.04


def _draw_wrench_inset(
    node: Any, contacts: Sequence[Contact], wMo: pin.SE3, radius: float, object_radius: float
) -> _Inset | None:
    """The force slice of the L1 wrench space (net forces at zero torque, for total normal force
    1 N, torque scale ``1 / object_radius``) with its epsilon ball, force axes of a round length,
    turned with the object and placed beside it (the static page draws it in its own inset)."""
    if len(contacts) < 2:
        return None
    from .plots import wrench_space_slices

    try:
        space = wrench_space_slices(list(contacts), object_radius=object_radius)
    except PingraspError:  # e.g. a wrench set too large for qhull: draw the scene without it
        return None
    forces, epsilon = space.forces, space.epsilon
    if not space.sliced or len(forces) < 4:
        return None
    axis = _round_up(float(np.abs(forces).max()))  # [N]
    scale = radius / axis  # [m/N]: the axes are one object radius long
    try:
        hull = ConvexHull(forces * scale)
    except QhullError:
        return None
    place = wMo.homogeneous @ mt.translation_matrix([0.0, 0.0, 0.0])
    place[:3, 3] = wMo.translation + wMo.rotation @ np.array([2.2 * radius, 0.0, 0.0])
    node["hull"].set_object(
        mg.TriangularMeshGeometry(forces * scale, hull.simplices),
        mg.MeshLambertMaterial(color=_HULL, opacity=0.35, transparent=True),
    )
    node["hull"].set_transform(place)
    drawn = max(epsilon, MIN_BALL_SHARE * axis)
    node["epsilon_ball"].set_object(mg.Sphere(drawn * scale), mg.MeshLambertMaterial(color=_BALL))
    node["epsilon_ball"].set_transform(place)
    labels = []
    width = max(radius / 80, 2e-4)
    for k, name in enumerate(("f_x", "f_y", "f_z")):
        direction = place[:3, k]
        for j, (geometry, local) in enumerate(_arrow(radius, width)):
            node[f"axis_{k}_{j}"].set_object(geometry, mg.MeshLambertMaterial(color=0x333333))
            node[f"axis_{k}_{j}"].set_transform(
                mt.translation_matrix(place[:3, 3]) @ _y_to(direction) @ local
            )
        labels.append((f"{name} [N]", place[:3, 3] + 1.3 * radius * direction))
    enlarged = " (drawn larger, to be seen)" if drawn > epsilon else ""
    caption = (
        f"Force slice of the L1 wrench space (torque = 0, total normal force 1 N, object axes); "
        f"each axis runs 0 to {axis:g} N. Red: the epsilon ball, epsilon = {epsilon:.4g} N at "
        f"torque scale {space.torque_scale:.3g} 1/m{enlarged}."
    )
    return _Inset(place[:3, 3].copy(), 2.9 * radius, caption, tuple(labels))


class _Recorder:
    """Stands for a meshcat visualizer while Pinocchio's ``MeshcatVisualizer.display`` runs, and
    keeps the transforms it sets (so one copy of the meshes can be drawn in many poses)."""

    def __init__(self) -> None:
        self.transforms: dict[str, list[float]] = {}

    def __getitem__(self, path: str) -> _Recorder._Node:
        return _Recorder._Node(self, path)

    class _Node:
        def __init__(self, recorder: _Recorder, path: str) -> None:
            self.recorder, self.path = recorder, path

        def set_transform(self, matrix: np.ndarray) -> None:
            # meshcat's wire format (column-major 4 x 4), to 6 digits: a page holds many
            self.recorder.transforms[self.path] = [
                float(f"{x:.6g}") for x in np.asarray(matrix).T.flatten()
            ]


def _path(node: str) -> list[str]:
    """A node of ``meshcat.Visualizer()[node]`` as the page's scene tree names it."""
    return ["meshcat", *_parts(node.lower())]


def _parts(path: str) -> list[str]:
    """A path of a meshcat command (``/meshcat/...``) as the page's scene tree names it."""
    return [part for part in path.split("/") if part]


_VIEWS_SCRIPT = """
(function () {
  // pingrasp: several views of one meshcat scene in one WebGL canvas (one copy of every mesh).
  // Each view renders into its rectangle with its own camera, visibility and poses; labels are
  // HTML placed at the projection of world points.
  const THREE = MeshCat.THREE;
  const spec = __SPEC__;
  // Meshes drawn once: every later node with the same mesh and material gets a copy that shares
  // them, made as the first one is set (the commands arrive after this script, asynchronously).
  const clones = new Map();
  for (const [source, target] of spec.clones || []) {
    const key = source.join("/");
    if (!clones.has(key)) clones.set(key, []);
    clones.get(key).push(target);
  }
  const setObject = viewer.set_object.bind(viewer);
  viewer.set_object = function (path, object) {
    setObject(path, object);
    for (const target of clones.get(path.join("/")) || []) setObject(target, object.clone());
  };
  const renderer = viewer.renderer;
  const node = (path) => viewer.scene_tree.find(path);
  const pane = document.getElementById("meshcat-pane");
  const layer = document.createElement("div");
  layer.id = "pingrasp-labels";
  layer.style.cssText = "position:absolute;left:0;top:0;width:100%;height:100%;pointer-events:none";
  pane.style.position = "relative";
  pane.appendChild(layer);
  const elements = spec.views.map((view) => (view.labels || []).map((label) => {
    const div = document.createElement("div");
    div.className = "pingrasp-label";
    div.textContent = label.text;
    div.style.cssText = "position:absolute;font:12px sans-serif;color:#222;white-space:nowrap;" +
      "transform:translate(-50%,-50%)";  // centred on its point
    layer.appendChild(div);
    return div;
  }));
  if (spec.pane_height) {  // a page taller than the window: the canvas is the pane's size
    const resize = viewer.set_3d_pane_size.bind(viewer);
    viewer.set_3d_pane_size = () => resize(pane.offsetWidth, pane.offsetHeight);
    viewer.set_3d_pane_size();
  }
  const cameras = spec.views.map(() => new THREE.PerspectiveCamera(spec.fov, 1, 0.01, 100));
  const size = new THREE.Vector2();
  const direction = new THREE.Vector3();
  const point = new THREE.Vector3();
  const defaultBackground = viewer.scene.background;
  viewer.render = function () {
    viewer.controls.update();
    renderer.getSize(size);
    renderer.setScissorTest(true);
    spec.views.forEach((view, k) => {
      const [x, y, w, h] = view.rect;  // fractions of the pane, from its top left
      const m = view.margin || 0;  // [px] on every side, and the label strip above
      const px = Math.round(x * size.x) + m, pw = Math.round(w * size.x) - 2 * m;
      const ph = Math.round(h * size.y) - 2 * m - (view.label_px || 0);
      const py = Math.round(size.y * (1 - y - h)) + m;
      if (pw < 2 || ph < 2) return;  // before the page's layout
      renderer.setViewport(px, py, pw, ph);
      renderer.setScissor(px, py, pw, ph);
      const saved = [];
      for (const [path, visible] of view.visible || []) {
        const object = node(path).object;
        saved.push([object, object.visible]);
        object.visible = visible;
      }
      for (const [path, matrix] of view.transforms || []) node(path).set_transform(matrix);
      let camera = cameras[k];
      // meshcat's world is z-up inside a three.js scene turned to y-up: points given in the
      // world go through the scene's matrix.
      viewer.scene.updateMatrixWorld();
      const world = (p) => new THREE.Vector3(...p).applyMatrix4(viewer.scene.matrixWorld);
      if (view.eye) {
        camera.position.copy(world(view.eye));
        camera.up.set(0, 0, 1).applyQuaternion(viewer.scene.quaternion);
        camera.lookAt(world(view.target));
      } else if (view.follow) {  // the main camera's orientation, about another target
        viewer.camera.updateMatrixWorld();
        viewer.camera.getWorldDirection(direction);
        viewer.camera.getWorldQuaternion(camera.quaternion);
        camera.position.copy(world(view.follow)).addScaledVector(direction, -view.distance);
      } else {
        camera = viewer.camera;
      }
      camera.near = view.near;
      camera.far = view.far;
      camera.fov = spec.fov;
      camera.aspect = pw / Math.max(ph, 1);
      camera.updateProjectionMatrix();
      camera.updateMatrixWorld();
      viewer.scene.background = view.background ? new THREE.Color(view.background) : defaultBackground;
      renderer.render(viewer.scene, camera);
      (view.labels || []).forEach((label, j) => {
        point.copy(world(label.point)).project(camera);
        const div = elements[k][j];
        div.style.left = (px + (point.x + 1) / 2 * pw) + "px";
        div.style.top = (size.y - py - ph + (1 - point.y) / 2 * ph) + "px";
      });
      for (const [object, visible] of saved) object.visible = visible;
    });
    viewer.scene.background = defaultBackground;
    renderer.setScissorTest(false);
    viewer.animator.after_render();
    viewer.needs_render = false;
  };
  // Draw again at once when the window changes (a screenshot resizes it just before capture).
  window.addEventListener("resize", () => { viewer.set_3d_pane_size(); viewer.render(); });
  viewer.set_dirty();
})();
"""


_COMMAND = re.compile(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)[^;]*;')
_VIEWER_LINE = 'var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));'


def _uuids(value: object, names: dict[str, str]) -> None:
    """Name every ``uuid`` in a three.js JSON object by its order of appearance."""
    if isinstance(value, dict):
        for key, item in value.items():
            if key == "uuid" and isinstance(item, str):
                names.setdefault(item, f"u{len(names)}")
            else:
                _uuids(item, names)
    elif isinstance(value, list):
        for item in value:
            _uuids(item, names)


def _renamed(value: object, names: dict[str, str]) -> object:
    """``value`` with its uuids replaced by their names (two copies of a mesh compare equal)."""
    if isinstance(value, dict):
        return {key: _renamed(item, names) for key, item in value.items()}
    if isinstance(value, list):
        return [_renamed(item, names) for item in value]
    return names.get(value, value) if isinstance(value, str) else value


def _share_meshes(html: str) -> tuple[str, list[list[list[str]]]]:
    """Drop every meshcat ``set_object`` command that repeats an earlier one's mesh, material and
    pose but for its node (the fingers of a hand share link meshes; the tiles of a grid share
    cones), and return the pairs (first node, repeating node) that the page copies instead."""
    import umsgpack  # meshcat's own encoding (a meshcat dependency)

    commands = [
        (m, umsgpack.unpackb(base64.b64decode(m.group(1)))) for m in _COMMAND.finditer(html)
    ]
    styled = [c["path"] for _, c in commands if c.get("type") == "set_property"]
    first: dict[bytes, str] = {}
    clones: list[list[list[str]]] = []
    drop = set()
    for match, command in commands:
        if command.get("type") != "set_object":
            continue
        path = command["path"]
        if any(p == path or p.startswith(path + "/") for p in styled):
            continue  # its material is changed later: keep its own
        shape = command["object"]
        if shape.get("images") or shape.get("textures"):
            continue
        names: dict[str, str] = {}
        _uuids(shape, names)
        key = hashlib.sha256(umsgpack.packb(_renamed(shape, names))).digest()
        if key in first:
            clones.append([_parts(first[key]), _parts(path)])
            drop.add(match.start())
        else:
            first[key] = path
    html = _COMMAND.sub(lambda m: "" if m.start() in drop else m.group(0), html)
    return html, clones


def _views_page(html: str, spec: dict, body: str = "", css: str = "") -> str:
    """meshcat's static page with repeated meshes shared, the views script of ``spec`` run before
    any drawing command, and extra HTML at the end."""
    if _VIEWER_LINE not in html:
        raise ViewerError(
            "meshcat's static page has changed: the views of this page cannot be drawn"
        )
    html, clones = _share_meshes(html)
    data = json.dumps({**spec, "clones": clones}, separators=(",", ":")).replace("</", "<\\/")
    html = html.replace(_VIEWER_LINE, _VIEWER_LINE + _VIEWS_SCRIPT.replace("__SPEC__", data), 1)
    extra = f"{body}<style>{css}</style>"
    return html.replace("</body>", extra + "</body>", 1) if "</body>" in html else html + extra


def _clip(distance: float) -> tuple[float, float]:
    """Near and far planes for a camera ``distance`` [m] from what it frames."""
    return distance / 200.0, distance * 50.0


class GraspViewer:
    """A scene and its grasp in meshcat.

    Args:
        scene: a :class:`~pingrasp.scene.scene.Scene`.
        server: a running :class:`LocalMeshcatServer`; one is started (and owned) if None.
    """

    #: The static page's layout, as fractions of the window (left, top, width, height): the scene,
    #: the text panel and the wrench-space inset beside it, so that neither covers the other.
    MAIN_VIEW = (0.0, 0.0, 0.68, 1.0)
    INSET_VIEW = (0.68, 0.45, 0.32, 0.55)

    def __init__(self, scene: Scene, server: LocalMeshcatServer | None = None) -> None:
        self.scene = scene
        self._owns_server = server is None
        self.server = LocalMeshcatServer() if server is None else server
        self._info: dict | None = None
        self._notes: list[str] = []
        self._inset: _Inset | None = None
        self._distance = 0.45
        try:
            self.viewer, self.robot = _load(scene, self.server)
            self.look_at(np.array([0.0, 0.0, 0.08]), distance=0.45)
        except Exception as exc:
            self.close()
            raise ViewerError(f"could not load the scene into meshcat: {exc}") from exc

    def look_at(
        self,
        target: np.ndarray,
        distance: float,
        direction: tuple[float, float, float] = (0.55, 0.45, 0.7),
    ) -> None:
        """Aim the default camera at ``target`` (world) from ``distance`` [m] along ``direction``
        (the camera node's y-up axes: right, up, towards the viewer)."""
        _aim_camera(self.viewer, target, distance, direction)
        near, far = _clip(distance)
        camera = self.viewer["/Cameras/default/rotated/<object>"]
        camera.set_property("near", near)
        camera.set_property("far", far)
        self._distance = distance

    @property
    def url(self) -> str:
        """The page of the live viewer (on 127.0.0.1)."""
        return self.server.web_url

    def show(
        self,
        q: np.ndarray | HandGrasp | PlannedGrasp,
        contacts: Sequence[Contact] | None = None,
        forces: np.ndarray | None = None,
        *,
        triad_scale: float | None = None,
        cone_height: float | None = None,
        force_scale: float | None = None,
        info: dict | None = None,
    ) -> None:
        """Draw the configuration q, its contacts (frames in the object frame) and their forces.

        Defaults are chosen from the object's size r (:attr:`~pingrasp.Scene.object_radius`): the
        camera frames the object and the contacts from the side the contacts face (the rule of
        every picture, shared with :func:`grid_html`), the grid is hidden, the object is
        semi-transparent so that contacts behind it show; triads of length r/3 drawn as solid axes,
        teal friction cones of height r/3 with their apex at the contact, opening into the object
        (the set each contact force lies in), magenta force arrows from each contact along its
        force (the longest r long, or ``force_scale`` [m/N]), and the force slice of the wrench
        space (net forces at zero torque, for total normal force 1 N, at the scene's torque scale)
        with its epsilon ball in red and force axes, turned with the object: beside the object in
        the live viewer, in its own inset in :meth:`static_html`. ``info`` (e.g. the verdict,
        epsilon, the holding forces and mu) becomes a text panel, with a legend, in
        :meth:`static_html`, which also says when the picture would otherwise look empty
        (:func:`scene_notes`). ``q`` may be a :class:`~pingrasp.HandGrasp` or a
        :class:`~pingrasp.PlannedGrasp`: its configuration, and its contacts unless ``contacts``
        are given.
        """
        if isinstance(q, HandGrasp | PlannedGrasp):
            grasp = q
            q = grasp.q if isinstance(grasp, HandGrasp) else grasp.scene_q
            contacts = grasp.contacts if contacts is None else contacts
        contacts = () if contacts is None else contacts
        self.robot.display(q)
        overlay = self.viewer["grasp"]
        overlay.delete()
        self.viewer["wrench_inset"].delete()
        wMo = self.scene.object_placement(q)
        radius = self.scene.object_radius
        cone_height = radius / 3 if cone_height is None else cone_height
        _draw_grasp(
            overlay,
            contacts,
            forces,
            wMo,
            triad_scale=radius / 3 if triad_scale is None else triad_scale,
            cone_height=cone_height,
            force_length=radius,
            width=max(radius / 60, 5e-4),
            force_scale=force_scale,
        )
        self._inset = _draw_wrench_inset(
            self.viewer["wrench_inset"], contacts, wMo, radius, self.scene.object_radius
        )
        target, eye = _framing(wMo, contacts, radius)
        view = eye - target
        # meshcat's camera node is y-up: (x, y, z)_world -> (x, z, -y)_camera.
        direction = (float(view[0]), float(view[2]), float(-view[1]))
        self.look_at(target, float(np.linalg.norm(view)), direction)
        self._info = info
        self._notes = scene_notes(self.scene, contacts)

    def static_html(self) -> str:
        """The current scene as a self-contained HTML page: the scene on the left, and on the
        right the text panel (``info``, the notes of :func:`scene_notes`, a legend) above the
        wrench-space inset (its own view, following the main camera's orientation, with labelled
        axes and a caption giving their length in newtons and epsilon)."""
        html = self.viewer.static_html()
        near, far = _clip(self._distance)
        views: list[dict] = [
            {
                "rect": list(self.MAIN_VIEW),
                "near": near,
                "far": far,
                "visible": [[_path("wrench_inset"), False]],
            }
        ]
        inset = self._inset
        caption = ""
        if inset is not None:
            near, far = _clip(inset.distance)
            views.append(
                {
                    "rect": list(self.INSET_VIEW),
                    "follow": inset.target.tolist(),
                    "distance": inset.distance,
                    "near": near,
                    "far": far,
                    "background": "#f7f8fa",
                    "visible": [
                        [_path("pingrasp"), False],
                        [_path("grasp"), False],
                        [_path("wrench_inset"), True],
                    ],
                    "labels": [{"text": t, "point": p.tolist()} for t, p in inset.labels],
                }
            )
            left, _, width, _ = self.INSET_VIEW
            caption = (
                f'<div id="pingrasp-inset-caption" style="position:absolute;left:{left * 100}%;'
                f"bottom:0;width:{width * 100}%;box-sizing:border-box;padding:4px 8px;"
                f'font:11px sans-serif;color:#333;z-index:10">{_escape(inset.caption)}</div>'
            )
        lines = "".join(
            f"<div>{_escape(str(k))}: <b>{_escape(str(v))}</b></div>"
            for k, v in (self._info or {}).items()
        )
        notes = "".join(
            f'<div class="pingrasp-note" style="color:#B00020;margin-top:4px"><b>note:</b> '
            f"{_escape(note)}</div>"
            for note in self._notes
        )
        legend = (
            '<div style="margin-top:6px"><span style="color:#E0119D">&#9632;</span> contact force '
            '<span style="color:#00B3B3">&#9632;</span> friction cone (apex at the contact, '
            "holding the force) "
            '<span style="color:#3366CC">&#9632;</span> force slice of the wrench space '
            '<span style="color:#FF2020">&#9632;</span> its epsilon ball</div>'
        )
        left, _, width, _ = self.INSET_VIEW
        box = (
            f'<div id="pingrasp-overlay" style="position:absolute;left:{left * 100}%;top:0;'
            f"width:{width * 100}%;box-sizing:border-box;z-index:10;background:rgba(255,255,255,0.97);color:#111;"
            f'font:14px sans-serif;padding:10px 12px">{lines}{notes}{legend}</div>'
        )
        # The panel is not quite opaque: Chromium skips drawing a canvas under an opaque box.
        css = "body{background:#fff} .dg{display:none !important}"
        return _views_page(html, {"fov": _FOV, "views": views}, box + caption, css)

    def close(self) -> None:
        """Stop the server if this viewer started it."""
        if self._owns_server:
            self.server.close()

    def __enter__(self) -> GraspViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _visual_model(scene: Scene) -> pin.GeometryModel:
    """The scene's visual geometry; an object that has none (a URDF of collision pieces only) is
    drawn by its collision geometry, in :data:`OBJECT_COLOUR`."""
    frame = scene.object_frame_id
    if any(g.parentFrame == frame for g in scene.visual_model.geometryObjects):
        return scene.visual_model
    model = scene.visual_model.copy()
    for g in scene.collision_model.geometryObjects:
        if g.parentFrame == frame:
            drawn = pin.GeometryObject(
                g.name, g.parentJoint, frame, g.placement, g.geometry, g.meshPath, g.meshScale
            )
            drawn.meshColor = np.array(OBJECT_COLOUR)
            model.addGeometryObject(drawn)
    return model


def _load(scene: Scene, server: LocalMeshcatServer) -> tuple[meshcat.Visualizer, MeshcatVisualizer]:
    """The scene loaded into the server's meshcat by Pinocchio's ``MeshcatVisualizer`` (root node
    ``pingrasp``), the object in :data:`OBJECT_COLOUR`, axes and grid hidden."""
    with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL on connecting
        viewer = meshcat.Visualizer(zmq_url=server.zmq_url)
    robot = MeshcatVisualizer(scene.model, scene.collision_model, _visual_model(scene))
    robot.initViewer(viewer=viewer)
    robot.loadViewerModel(rootNodeName="pingrasp")
    for node in _object_nodes(scene, robot.viewerVisualGroupName):
        viewer[node].set_property("color", list(OBJECT_COLOUR))
    viewer["/Axes"].set_property("visible", False)
    viewer["/Grid"].set_property("visible", False)
    return viewer, robot


def _object_nodes(scene: Scene, group: str) -> list[str]:
    """The meshcat paths of the object's visual geometries under a robot's visual group."""
    frame = scene.object_frame_id
    return [
        f"{group}/{g.name}" for g in _visual_model(scene).geometryObjects if g.parentFrame == frame
    ]


#: Each tile of :func:`grid_html`: its label strip [px] above its view.
TILE_LABEL_PX = 38


def grid_html(
    scene: Scene,
    grasps: Sequence[PlannedGrasp | HandGrasp | np.ndarray],
    *,
    columns: int | None = None,
    labels: Sequence[str] | None = None,
) -> str:
    """Several grasps of one scene as one self-contained HTML page, a tile each.

    The page holds one copy of the hand and the object: each tile draws them in its grasp's
    configuration, with its own camera (the rule of :meth:`GraspViewer.show`), its contacts
    (teal friction cones with their apex at the contact, magenta holding forces where the grasp has them) and a label: by
    default its rank, epsilon, the closure status and, where the hold test ran, whether it held.

    Args:
        scene: the scene the grasps are of.
        grasps: :class:`~pingrasp.PlannedGrasp` (drawn at :attr:`~pingrasp.PlannedGrasp.scene_q`),
            :class:`~pingrasp.HandGrasp` or bare configurations (no contacts drawn).
        columns: tiles per row (default: up to 4).
        labels: one text per tile, instead of the default.

    Raises:
        ViewerError: no grasps, or labels that are not one per grasp.
    """
    grasps = list(grasps)
    if not grasps:
        raise ViewerError("no grasps to draw")
    if labels is not None and len(labels) != len(grasps):
        raise ViewerError(f"{len(labels)} labels for {len(grasps)} grasps: give one per grasp")
    columns = columns or min(4, len(grasps))
    if not isinstance(columns, int) or columns < 1:
        raise ViewerError(f"columns must be a positive integer, got {columns!r}")
    rows = (len(grasps) - 1) // columns + 1
    radius = scene.object_radius
    width = max(radius / 40, 5e-4)  # a little thicker than the demo's: tiles are small
    views = []
    texts = []
    with LocalMeshcatServer() as server:
        viewer, robot = _load(scene, server)
        live = robot.viewer
        for k, grasp in enumerate(grasps):
            contacts: Sequence[Contact] = ()
            forces = None
            if isinstance(grasp, PlannedGrasp):
                q = grasp.scene_q
                contacts = grasp.contacts
                if grasp.holding is not None and grasp.holding.feasible:
                    forces = grasp.holding.forces
            elif isinstance(grasp, HandGrasp):
                q, contacts = grasp.q, grasp.contacts
            else:
                q = np.asarray(grasp, dtype=np.float64)
            recorder = _Recorder()
            robot.viewer = recorder  # Pinocchio's own placement rule, recorded for this tile
            try:
                robot.display(q)
            finally:
                robot.viewer = live
            wMo = scene.object_placement(q)
            tile = viewer[f"tiles/tile_{k}"]
            tile.set_property("visible", False)  # but in its own view
            _draw_grasp(
                tile,
                contacts,
                forces,
                wMo,
                triad_scale=radius / 3,
                cone_height=radius / 3,
                force_length=radius,
                width=width,
                triads=False,
            )
            target, eye = _framing(wMo, contacts, radius)
            near, far = _clip(float(np.linalg.norm(eye - target)))
            row, column = divmod(k, columns)
            views.append(
                {
                    "rect": [
                        column / columns,
                        row / rows,
                        1 / columns,
                        1 / rows,
                    ],
                    "label_px": TILE_LABEL_PX,
                    "margin": 2,
                    "eye": eye.tolist(),
                    "target": target.tolist(),
                    "near": near,
                    "far": far,
                    "background": "#eef1f5",
                    "visible": [[_path(f"tiles/tile_{k}"), True]],
                    "transforms": [[_path(p), m] for p, m in recorder.transforms.items()],
                }
            )
            texts.append(_tile_label(k, grasp) if labels is None else str(labels[k]))
        html = viewer.static_html()
    cells = "".join(
        f'<div class="pingrasp-tile" style="position:absolute;left:{(k % columns) * 100 / columns}%;'
        f"top:{(k // columns) * 100 / rows}%;width:{100 / columns}%;height:{TILE_LABEL_PX}px;"
        "box-sizing:border-box;padding:3px 6px;font:12px sans-serif;color:#111;background:rgba(255,255,255,0.97);"
        f'border:1px solid #ccd">{_escape(text)}</div>'
        for k, text in enumerate(texts)
    )
    # Tiles 4:5 (less the label strip); the page scrolls when they do not fit the window.
    height = f"{rows * 80 / columns}vw"
    body = (
        '<div id="pingrasp-tiles" style="position:absolute;left:0;top:0;width:100vw;'
        f'height:{height}">{cells}</div>'
    )
    css = (
        f"body{{background:#fff;overflow:auto}} #meshcat-pane{{height:{height} !important}} "
        ".dg{display:none !important}"
    )
    spec = {"fov": _FOV, "views": views, "pane_height": True}
    return _views_page(html, spec, body, css)


def _tile_label(rank: int, grasp: PlannedGrasp | HandGrasp | np.ndarray) -> str:
    """A tile's default label: rank, epsilon, closure and (where it ran) the hold test."""
    if not isinstance(grasp, PlannedGrasp):
        return f"#{rank + 1}"
    closure = "force closure" if grasp.is_force_closure else "not force closure"
    text = f"#{rank + 1}  epsilon {grasp.epsilon:.4f} N  {closure} ({grasp.status})"
    if grasp.hold is not None:
        text += f"  held: {'yes' if grasp.held else 'no'}"
    return text


def notebook_html(
    scene: Scene, q: npt.ArrayLike, contacts: Sequence[Contact] = (), *, hold: bool = False
) -> str:
    """The scene at q (with its contacts and, with ``hold``, the forces that hold the object
    against gravity) as an iframe whose ``srcdoc`` is the viewer's static page, for Jupyter's
    ``_repr_html_``. A meshcat server runs for the export only (on 127.0.0.1) and is stopped."""
    forces = None
    info = None
    if contacts and hold:
        from ..analysis.forces import optimal_contact_forces
        from ..analysis.quality import ferrari_canny

        result = optimal_contact_forces(list(contacts), scene.gravity_wrench(q))
        forces = result.forces if result.feasible else None
        quality = ferrari_canny(list(contacts), object_radius=scene.object_radius)
        info = {
            "epsilon": f"{quality.epsilon:.4f} N (L1, torque scale {quality.torque_scale:.1f} 1/m)",
            "holding forces": f"|f| = {result.norm:.3f} N" if result.feasible else "none exist",
        }
    with GraspViewer(scene) as viewer:
        viewer.show(np.asarray(q, dtype=np.float64), contacts, forces, info=info)
        page = viewer.static_html()
    return (
        f'<iframe srcdoc="{_escape(page)}" style="width:100%;height:480px;border:none" '
        'sandbox="allow-scripts"></iframe>'
    )
