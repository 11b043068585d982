"""meshcat views of a grasp: hand, object, contact frames, friction cones, forces, wrench hull.

Optional: ``import pingrasp.viewer`` (``pingrasp`` itself does not import it). The meshcat server is
started by :class:`LocalMeshcatServer` and listens on 127.0.0.1 only (meshcat's stock server binds
every interface). The robot is drawn with Pinocchio's ``MeshcatVisualizer``.

Drawing conventions: each contact frame as a triad (x red, y green, z blue, z into the object); each
friction cone, of the coefficient in use, with its apex at the contact and opening outwards (the
directions from which the finger may push); each contact force as an arrow ending at the contact,
its length proportional to the force (``force_scale`` [m/N]); and the force part of the grasp
wrench space (the hull of the primitive wrenches' forces, for unit total normal force) drawn at the
object's origin (``hull_scale`` [m/N]).
"""

from __future__ import annotations

import collections
import contextlib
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

from ._validation import check_positive
from .closure import primitive_wrenches
from .contact import Contact, ContactModel
from .errors import ViewerError

__all__ = [
    "SERVER_START_TIMEOUT",
    "GraspViewer",
    "LocalMeshcatServer",
    "ViewerError",
    "grid_html",
]

SERVER_START_TIMEOUT = 20.0  # [s]


class LocalMeshcatServer:
    """A meshcat server on 127.0.0.1, in a subprocess; a context manager that stops it.

    Attributes:
        zmq_url: the ZeroMQ address the visualizer talks to.
        web_url: the page to open in a browser.
        process: the server's ``subprocess.Popen``.
    """

    #: The server's command line (a test may point it at a server that fails).
    command: tuple[str, ...] = (sys.executable, "-u", "-m", "pingrasp._meshcat_server")

    def __init__(self, timeout: float = SERVER_START_TIMEOUT) -> None:
        timeout = check_positive(timeout, "timeout", "[s]")
        # stdin is a pipe whose write end only this process holds: when it ends, however it ends,
        # the server reads end-of-file and exits (see pingrasp._meshcat_server).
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
        (mg.Cylinder(head, radiusTop=0.0, radiusBottom=2.5 * radius),
         mt.translation_matrix([0.0, shaft + head / 2, 0.0])),
    ]  # fmt: skip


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
        scene: a :class:`~pingrasp.scene.Scene`.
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

    def look_at(self, target: np.ndarray, distance: float) -> None:
        """Aim the default camera at ``target`` (world) from ``distance`` [m], from the front-right."""
        _aim_camera(self.viewer, target, distance, (0.55, 0.45, 0.7))

    @property
    def url(self) -> str:
        """The page of the live viewer (on 127.0.0.1)."""
        return self.server.web_url

    def show(
        self,
        q: np.ndarray,
        contacts: Sequence[Contact] = (),
        forces: np.ndarray | None = None,
        *,
        triad_scale: float = 0.02,
        cone_height: float = 0.025,
        force_scale: float = 0.01,
        hull_scale: float = 0.05,
    ) -> None:
        """Draw the configuration q, its contacts (frames in the object frame) and their forces."""
        self.robot.display(q)
        overlay = self.viewer["grasp"]
        overlay.delete()
        wMo = self.scene.object_placement(q)
        start = 0
        for i, contact in enumerate(contacts):
            wMc = wMo * contact.oMc
            node = overlay[f"contact_{i}"]
            node["triad"].set_object(mg.triad(triad_scale))
            node["triad"].set_transform(wMc.homogeneous)
            if contact.model is not ContactModel.FRICTIONLESS:
                cone = mg.Cylinder(
                    cone_height, radiusTop=contact.mu * cone_height, radiusBottom=0.0
                )
                outward = -wMc.rotation[:, 2]
                pose = mt.translation_matrix(wMc.translation + outward * cone_height / 2) @ _y_to(
                    outward
                )
                node["cone"].set_object(
                    cone, mg.MeshLambertMaterial(color=0xFFAA00, opacity=0.35, transparent=True)
                )
                node["cone"].set_transform(pose)
            if forces is not None:
                f_c = np.asarray(forces)[start : start + contact.m]
                force = wMc.rotation @ (f_c[:3] if contact.m > 1 else np.array([0.0, 0.0, f_c[0]]))
                magnitude = float(np.linalg.norm(force))
                if magnitude > 0:
                    direction = force / magnitude
                    tail = wMc.translation - direction * magnitude * force_scale
                    for k, (geometry, local) in enumerate(_arrow(magnitude * force_scale, 0.0015)):
                        node[f"force_{k}"].set_object(
                            geometry, mg.MeshLambertMaterial(color=0xCC2222)
                        )
                        node[f"force_{k}"].set_transform(
                            mt.translation_matrix(tail) @ _y_to(direction) @ local
                        )
            start += contact.m
        if len(contacts) >= 2:
            W = primitive_wrenches(list(contacts))
            points = W[:3].T * hull_scale
            try:
                hull = ConvexHull(points)
            except QhullError:
                return  # the forces span less than 3-D: nothing to draw as a solid
            material = mg.MeshLambertMaterial(color=0x3388FF, opacity=0.4, transparent=True)
            overlay["wrench_hull"].set_object(
                mg.TriangularMeshGeometry(points, hull.simplices), material
            )
            overlay["wrench_hull"].set_transform(mt.translation_matrix(wMo.translation))

    def static_html(self) -> str:
        """The current scene as a self-contained HTML page."""
        return self.viewer.static_html()

    def close(self) -> None:
        """Stop the server if this viewer started it."""
        if self._owns_server:
            self.server.close()

    def __enter__(self) -> GraspViewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def grid_html(scene, configurations: Sequence[np.ndarray], *, spacing: float | None = None,
              columns: int | None = None) -> str:  # fmt: skip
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
