"""meshcat views of a grasp: hand, object, contact frames, friction cones, forces, wrench hull.

Optional: ``import pingrasp.viz.viewer`` (``pingrasp`` itself does not import it). The meshcat server is
started by :class:`LocalMeshcatServer` and listens on 127.0.0.1 only (meshcat's stock server binds
every interface). The robot is drawn with Pinocchio's ``MeshcatVisualizer``.

Drawing conventions (see :meth:`GraspViewer.show`): each contact frame as solid axes (x red, y
green, z blue, z into the object); each friction cone, of the coefficient in use, teal, with its apex
at the contact and opening outwards (the directions from which the finger may push); each contact
force as a magenta arrow from the contact along the force (into the semi-transparent object); the
force slice of the grasp wrench space with its epsilon ball beside the object; a text overlay.
"""

from __future__ import annotations

import collections
import contextlib
import html as _html
import io
import os
import queue
import subprocess
import sys
import threading
import time
from collections.abc import Sequence

import meshcat
import meshcat.geometry as mg
import meshcat.transformations as mt
import numpy as np
import pinocchio as pin
from pinocchio.visualize import MeshcatVisualizer
from scipy.spatial import ConvexHull, QhullError

from .._validation import check_positive
from ..core.contact import Contact, ContactModel
from ..errors import PingraspError, ViewerError
from ..planning.planner import PlannedGrasp
from ..scene.scene import HandGrasp

__all__ = [
    "SERVER_START_TIMEOUT",
    "GraspViewer",
    "LocalMeshcatServer",
    "ViewerError",
    "draw_frame",
    "draw_path",
    "grid_html",
    "notebook_html",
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

    def _drain(self, stream, lines: queue.Queue[str | None] | None) -> None:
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

    def __exit__(self, *exc) -> None:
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


def draw_frame(node, homogeneous: np.ndarray, length: float, width: float | None = None) -> None:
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


def draw_path(node, points: np.ndarray, radius: float, colour: int = 0xCC2222) -> None:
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


class GraspViewer:
    """A scene and its grasp in meshcat.

    Args:
        scene: a :class:`~pingrasp.scene.scene.Scene`.
        server: a running :class:`LocalMeshcatServer`; one is started (and owned) if None.
    """

    def __init__(self, scene, server: LocalMeshcatServer | None = None) -> None:
        self.scene = scene
        self._owns_server = server is None
        self.server = LocalMeshcatServer() if server is None else server
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL on connecting
                self.viewer = meshcat.Visualizer(zmq_url=self.server.zmq_url)
            self.robot = MeshcatVisualizer(scene.model, scene.collision_model, scene.visual_model)
            self.robot.initViewer(viewer=self.viewer)
            self.robot.loadViewerModel(rootNodeName="pingrasp")
            self.viewer["/Axes"].set_property("visible", False)
            self.look_at(np.array([0.0, 0.0, 0.08]), distance=0.45)
        except Exception as exc:
            self.close()
            raise ViewerError(f"could not load the scene into meshcat: {exc}") from exc

    def look_at(self, target: np.ndarray, distance: float, direction=(0.55, 0.45, 0.7)) -> None:
        """Aim the default camera at ``target`` (world) from ``distance`` [m] along ``direction``
        (the camera node's y-up axes: right, up, towards the viewer)."""
        _aim_camera(self.viewer, target, distance, direction)

    @property
    def url(self) -> str:
        """The page of the live viewer (on 127.0.0.1)."""
        return self.server.web_url

    def _object_nodes(self) -> list[str]:
        """The meshcat paths of the object's visual geometries."""
        frame = self.scene.object_frame_id
        return [
            f"{self.robot.viewerVisualGroupName}/{g.name}"
            for g in self.scene.visual_model.geometryObjects
            if g.parentFrame == frame
        ]

    def show(
        self,
        q: np.ndarray | HandGrasp | PlannedGrasp,
        contacts: Sequence[Contact] | None = None,
        forces: np.ndarray | None = None,
        *,
        triad_scale: float | None = None,
        cone_height: float | None = None,
        force_scale: float | None = None,
        hull_scale: float | None = None,
        info: dict | None = None,
    ) -> None:
        """Draw the configuration q, its contacts (frames in the object frame) and their forces.

        Defaults are chosen from the object's size r (:attr:`~pingrasp.Scene.object_radius`): the
        camera frames the object and the contacts from the side the contacts face, the grid is
        hidden, the object is semi-transparent so that contacts behind it show; triads of length
        r/3 drawn as solid axes, teal cones of height r/3, magenta force arrows from each contact
        along its force with the longest r long, and the force slice of the wrench space (the
        polytope of net forces at zero torque, for total normal force 1 N) beside the object with
        its epsilon ball in red, turned with the object. ``info`` (e.g. the verdict, epsilon, the
        holding forces and mu) becomes a text overlay, with a legend, in :meth:`static_html`.
        ``q`` may be a :class:`~pingrasp.HandGrasp` or a :class:`~pingrasp.PlannedGrasp`: its
        configuration, and its contacts unless ``contacts`` are given.
        """
        if isinstance(q, HandGrasp | PlannedGrasp):
            grasp = q
            q = grasp.q if isinstance(grasp, HandGrasp) else grasp.scene_q
            contacts = grasp.contacts if contacts is None else contacts
        contacts = () if contacts is None else contacts
        self.robot.display(q)
        self.viewer["/Grid"].set_property("visible", False)
        overlay = self.viewer["grasp"]
        overlay.delete()
        wMo = self.scene.object_placement(q)
        radius = self.scene.object_radius
        triad_scale = radius / 3 if triad_scale is None else triad_scale
        cone_height = radius / 3 if cone_height is None else cone_height
        for node in self._object_nodes():
            self.viewer[node].set_property("color", [0.35, 0.55, 0.95, 0.45])
        vectors = []
        start = 0
        for contact in contacts:
            if forces is not None:
                f_c = np.asarray(forces)[start : start + contact.m]
                local = f_c[:3] if contact.m > 1 else np.array([0.0, 0.0, f_c[0]])
                vectors.append((wMo * contact.oMc).rotation @ local)
            start += contact.m
        longest = max((float(np.linalg.norm(f)) for f in vectors), default=0.0)
        if force_scale is None:
            force_scale = radius / longest if longest > 0 else 0.0
        width = max(radius / 60, 5e-4)
        for i, contact in enumerate(contacts):
            wMc = wMo * contact.oMc
            node = overlay[f"contact_{i}"]
            draw_frame(node, wMc.homogeneous, triad_scale, width)
            if contact.model is not ContactModel.FRICTIONLESS:
                cone = mg.Cylinder(
                    cone_height, radiusTop=contact.mu * cone_height, radiusBottom=0.0
                )
                outward = -wMc.rotation[:, 2]
                pose = mt.translation_matrix(wMc.translation + outward * cone_height / 2) @ _y_to(
                    outward
                )
                node["cone"].set_object(
                    cone, mg.MeshLambertMaterial(color=0x00B3B3, opacity=0.45, transparent=True)
                )
                node["cone"].set_transform(pose)
            if i < len(vectors):
                magnitude = float(np.linalg.norm(vectors[i]))
                if magnitude > 0 and force_scale > 0:
                    direction = vectors[i] / magnitude
                    for k, (geometry, local) in enumerate(_arrow(magnitude * force_scale, width)):
                        node[f"force_{k}"].set_object(
                            geometry, mg.MeshLambertMaterial(color=0xE0119D)
                        )
                        node[f"force_{k}"].set_transform(
                            mt.translation_matrix(wMc.translation) @ _y_to(direction) @ local
                        )
        self._draw_wrench_slice(overlay, contacts, wMo, radius, hull_scale)
        points = [wMo.translation] + [(wMo * c.oMc).translation for c in contacts]
        centre = np.mean(points, axis=0)
        normals = [(wMo * c.oMc).rotation[:, 2] for c in contacts]
        # Look from the side the contacts face (against their mean inward normal), a little above.
        view = -np.mean(normals, axis=0) if normals else np.array([1.0, -1.0, 0.6])
        if np.linalg.norm(view) < 0.3:  # contacts all round: a three-quarter view
            view = np.array([1.0, -1.0, 0.6])
        view = view / np.linalg.norm(view) + np.array([0.0, 0.0, 0.5])
        # meshcat's camera node is y-up: (x, y, z)_world -> (x, z, -y)_camera.
        direction = (float(view[0]), float(view[2]), float(-view[1]))
        self.look_at(centre + np.array([radius * 0.9, 0.0, 0.35 * radius]), 2.7 * radius, direction)
        self._info = info

    def _draw_wrench_slice(self, overlay, contacts, wMo, radius, hull_scale) -> None:
        """The force slice of the L1 wrench space beside the object, with its epsilon ball."""
        if len(contacts) < 2:
            return
        from .plots import wrench_space_slices

        try:
            space = wrench_space_slices(list(contacts))
        except PingraspError:  # e.g. a wrench set too large for qhull: draw the scene without it
            return
        forces, epsilon = space.forces, space.epsilon
        if not space.sliced or len(forces) < 4:
            return
        scale = (radius / float(np.abs(forces).max())) if hull_scale is None else hull_scale
        points = forces * scale
        try:
            hull = ConvexHull(points)
        except QhullError:
            return
        beside = wMo.homogeneous @ mt.translation_matrix([0.0, 0.0, 0.0])
        place = mt.translation_matrix(wMo.translation + np.array([2.2 * radius, 0.0, 0.0]))
        place[:3, :3] = beside[:3, :3]
        overlay["wrench_hull"].set_object(
            mg.TriangularMeshGeometry(points, hull.simplices),
            mg.MeshLambertMaterial(color=0x3366CC, opacity=0.3, transparent=True),
        )
        overlay["wrench_hull"].set_transform(place)
        overlay["epsilon_ball"].set_object(
            mg.Sphere(epsilon * scale), mg.MeshLambertMaterial(color=0xFF2020)
        )
        overlay["epsilon_ball"].set_transform(place)

    def static_html(self) -> str:
        """The current scene as a self-contained HTML page, with the text overlay and legend."""
        html = self.viewer.static_html()
        info = getattr(self, "_info", None)
        if not info:
            return html
        lines = "".join(
            f"<div>{_escape(str(k))}: <b>{_escape(str(v))}</b></div>" for k, v in info.items()
        )
        legend = (
            '<div style="margin-top:6px"><span style="color:#E0119D">&#9632;</span> contact force '
            '<span style="color:#00B3B3">&#9632;</span> friction cone '
            '<span style="color:#3366CC">&#9632;</span> force slice of the wrench space '
            '<span style="color:#FF2020">&#9632;</span> its epsilon ball</div>'
        )
        box = (
            '<div id="pingrasp-overlay" style="position:fixed;left:12px;top:12px;z-index:10;'
            "background:rgba(255,255,255,0.88);color:#111;font:14px sans-serif;padding:8px 10px;"
            f'border-radius:6px;max-width:420px">{lines}{legend}</div>'
        )
        return html.replace("</body>", box + "</body>", 1) if "</body>" in html else html + box

    def close(self) -> None:
        """Stop the server if this viewer started it."""
        if self._owns_server:
            self.server.close()

    def __enter__(self) -> GraspViewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def grid_html(
    scene,
    configurations: Sequence[np.ndarray],
    *,
    spacing: float | None = None,
    columns: int | None = None,
) -> str:
    """Several configurations of one scene side by side, as one self-contained HTML page.

    Each configuration (e.g. a planner's top grasps: the hand fixed, the object where the grasp
    puts it) gets its own copy of the hand and object, on a grid in the x-y plane, ``spacing`` [m]
    apart (default: three times the scene's extent), in rows of ``columns`` (default about the
    square root of their number).
    """
    configurations = [np.asarray(q, dtype=np.float64) for q in configurations]
    if not configurations:
        raise ViewerError("no configurations to draw")
    columns = columns or max(1, int(np.ceil(np.sqrt(len(configurations)))))
    spacing = spacing or 0.25
    with LocalMeshcatServer() as server:
        with contextlib.redirect_stdout(io.StringIO()):
            viewer = meshcat.Visualizer(zmq_url=server.zmq_url)
        for k, q in enumerate(configurations):
            robot = MeshcatVisualizer(scene.model, scene.collision_model, scene.visual_model)
            robot.initViewer(viewer=viewer)
            robot.loadViewerModel(rootNodeName=f"grasp_{k}")
            robot.display(q)
            row, column = divmod(k, columns)
            viewer[f"grasp_{k}"].set_transform(
                mt.translation_matrix([column * spacing, -row * spacing, 0.0])
            )
        viewer["/Axes"].set_property("visible", False)
        viewer["/Grid"].set_property("visible", False)
        rows = (len(configurations) - 1) // columns + 1
        target = np.array([(columns - 1) * spacing / 2, -(rows - 1) * spacing / 2, 0.05])
        _aim_camera(viewer, target, 0.25 + 0.6 * spacing * max(columns, rows), (0.15, 0.9, 0.6))
        return viewer.static_html()


def notebook_html(scene, q, contacts: Sequence[Contact] = (), *, hold: bool = False) -> str:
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
        viewer.show(q, contacts, forces, info=info)
        page = viewer.static_html()
    return (
        f'<iframe srcdoc="{_escape(page)}" style="width:100%;height:480px;border:none" '
        'sandbox="allow-scripts"></iframe>'
    )
