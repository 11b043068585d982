"""Loading URDF files into Pinocchio, with urdfdom's messages turned into one pingrasp error."""

from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile
import warnings
import xml.etree.ElementTree as ElementTree
from collections.abc import Iterator
from pathlib import Path
from typing import NamedTuple

import coal
import numpy as np
import pinocchio as pin

from ..errors import ModelError

__all__ = ["Mjcf", "captured_stderr", "hand_hulls", "load_mjcf", "load_urdf", "mjcf_root_pose"]


@contextlib.contextmanager
def captured_stderr() -> Iterator[io.StringIO]:
    """Capture what C++ libraries (urdfdom, coal) write to file descriptor 2, for an error message.

    urdfdom prints its parse errors on stderr and pinocchio then builds what it could: the messages
    belong in pingrasp's error, not on the user's terminal as loose lines.
    """
    captured = io.StringIO()
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield captured
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            captured.write(sink.read().decode("utf-8", "replace"))


def _check_tree(path: Path) -> None:
    """A URDF's links form a tree: a link that is the child of two joints is refused (urdfdom
    keeps one of them without a word, and the hand came out with a joint that moves nothing)."""
    root = _xml_root(path)
    if root is None:
        return  # urdfdom says what is wrong
    parents: dict[str, list[str]] = {}
    for joint in root.iter("joint"):
        child = joint.find("child")
        if child is not None and child.get("link"):
            parents.setdefault(child.get("link", ""), []).append(joint.get("name", "?"))
    for link, joints in parents.items():
        if len(joints) > 1:
            raise ModelError(
                f"{path}: link {link!r} is the child of {len(joints)} joints ({', '.join(joints)}); "
                "a URDF's links form a tree, each with one parent joint"
            )


def _first_error(text: str) -> str:
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    errors = [line.removeprefix("Error:").strip() for line in lines if line.startswith("Error")]
    return (errors or lines or [""])[0]


class Mjcf(NamedTuple):
    """An MJCF hand as :func:`load_mjcf` reads it."""

    model: pin.Model
    collision: pin.GeometryModel
    visual: pin.GeometryModel
    root_pose: pin.SE3  # the root body in the file's world (see mjcf_root_pose)
    name: str | None  # <mujoco model=...>


def load_mjcf(path: Path) -> Mjcf:
    """A MuJoCo MJCF hand by Pinocchio's MJCF parser, read as MuJoCo reads it where the parser
    differs (the XML is read once: mesh scales, the root body's pose, geom defaults).

    Raises:
        ModelError: Pinocchio could not parse it or load its meshes (with its message).
    """
    root = _xml_root(path)  # read once; None: Pinocchio's parser says what is wrong
    scales = {} if root is None else _mesh_scales(root, path)
    root_pose = pin.SE3.Identity() if root is None else _root_pose(root, path)
    resolved = None if root is None else _with_geom_defaults(root, path)  # edits the tree
    with contextlib.ExitStack() as stack:
        source = str(path)
        if resolved is not None:  # parse a copy with the defaults written out (never the file)
            folder = stack.enter_context(tempfile.TemporaryDirectory(prefix="pingrasp-mjcf-"))
            source = os.path.join(folder, path.name)
            Path(source).write_text(resolved)
        with captured_stderr():
            try:
                model = pin.buildModelFromMJCF(source)
                collision = pin.buildGeomFromMJCF(model, source, pin.COLLISION)
            except (RuntimeError, ValueError) as exc:
                raise ModelError(f"could not load the MJCF {path}: {_last_line(exc)}") from exc
            try:
                visual = pin.buildGeomFromMJCF(model, source, pin.VISUAL)
                missing = ""
            except (RuntimeError, ValueError) as exc:
                visual, missing = collision.copy(), _last_line(exc)
    if missing:  # only pictures need the visual meshes; the analysis reads the collision geometry
        warnings.warn(
            f"{path}: the visual geometry did not load ({missing}); the viewer shows the "
            "collision geometry instead",
            stacklevel=3,
        )
    for geometry in (collision, visual):
        _rescale(geometry, scales, path)
    hand_hulls(collision, path)
    return Mjcf(model, collision, visual, root_pose, None if root is None else root.get("model"))


def _xml_root(path: Path) -> ElementTree.Element | None:
    try:
        return ElementTree.parse(path).getroot()
    except (ElementTree.ParseError, OSError):
        return None


#: The orientation attributes of an MJCF element; ``fromto`` places a geom by itself.
_ORIENTATIONS = ("quat", "axisangle", "euler", "xyaxes", "zaxis", "fromto")


def _with_geom_defaults(root: ElementTree.Element, path: Path) -> str | None:
    """The MJCF's text with each geom's ``pos`` and ``quat`` from its default class written on
    the geom, its folders made absolute, or None when no geom takes either from a class.

    Pinocchio's parser (3.x) reads a geom's size and type from its class but not its position:
    Menagerie's Allegro, whose collision boxes all take ``pos`` from their classes, came out with
    every box centred on its joint, up to 4.75 cm from where MuJoCo has it."""
    classes: dict[str, dict[str, str]] = {}

    def walk_defaults(node: ElementTree.Element, inherited: dict[str, str]) -> None:
        own = node.find("geom")
        attributes = {**inherited, **(own.attrib if own is not None else {})}
        classes[node.get("class", "main")] = attributes
        for child in node.findall("default"):
            walk_defaults(child, attributes)

    for top in root.findall("default"):
        walk_defaults(top, {})
    changed = False

    def walk_bodies(node: ElementTree.Element, childclass: str) -> None:
        nonlocal changed
        for child in node:
            if child.tag in ("body", "frame"):
                walk_bodies(child, child.get("childclass", childclass))
            elif child.tag == "geom":
                default = classes.get(child.get("class", childclass), {})
                if "pos" not in child.attrib and "fromto" not in child.attrib and "pos" in default:
                    child.set("pos", default["pos"])
                    changed = True
                if not any(a in child.attrib for a in _ORIENTATIONS):
                    given = [a for a in _ORIENTATIONS if a in default]
                    if given:
                        child.set(given[0], default[given[0]])
                        changed = True

    for worldbody in root.findall("worldbody"):
        walk_bodies(worldbody, "main")
    if not changed:
        return None
    compiler = root.find("compiler")
    if compiler is None:
        compiler = ElementTree.SubElement(root, "compiler")
    for folder in ("meshdir", "assetdir", "texturedir"):
        compiler.set(folder, str((path.parent / compiler.get(folder, "")).resolve()))
    for include in root.iter("include"):
        include.set("file", str((path.parent / include.get("file", "")).resolve()))
    return ElementTree.tostring(root, encoding="unicode")


def mjcf_root_pose(path: Path) -> pin.SE3:
    """The pose of an MJCF's root body in its world (``pos`` and its orientation: ``quat``,
    ``axisangle``, ``euler``, ``xyaxes`` or ``zaxis``, read as MuJoCo reads them with the
    ``<compiler>``'s ``angle`` and ``eulerseq``). Pinocchio's parser (3.x) makes the root body's
    frame its universe and drops this pose, which a palm pose in the file's world (DexGraspBench's
    ``qpos``) needs: Menagerie's LEAP palm sits 10 cm up and turned over, DexGraspBench's Shadow
    palm 3.4 cm up."""
    root = _xml_root(path)
    return pin.SE3.Identity() if root is None else _root_pose(root, path)


def _root_pose(root: ElementTree.Element, path: Path) -> pin.SE3:
    worldbody = root.find("worldbody")
    body = None if worldbody is None else worldbody.find("body")
    if body is None:
        return pin.SE3.Identity()
    compiler = root.find("compiler")
    degrees = compiler is None or compiler.get("angle", "degree") == "degree"
    sequence = "xyz" if compiler is None else compiler.get("eulerseq", "xyz")
    unit = np.pi / 180.0 if degrees else 1.0

    def numbers(name: str, size: int) -> np.ndarray | None:
        text = body.get(name)
        if text is None:
            return None
        values = np.array([float(x) for x in text.split()])
        if values.size != size or not np.isfinite(values).all():
            raise ModelError(f"{path}: the root body's {name}={text!r} is not {size} numbers")
        return values

    position = numbers("pos", 3)
    rotation = np.eye(3)
    if (quat := numbers("quat", 4)) is not None:
        w, x, y, z = quat / np.linalg.norm(quat)
        rotation = pin.Quaternion(w, x, y, z).toRotationMatrix()
    elif (axisangle := numbers("axisangle", 4)) is not None:
        axis = axisangle[:3] / np.linalg.norm(axisangle[:3])
        rotation = pin.exp3(axis * axisangle[3] * unit)
    elif (euler := numbers("euler", 3)) is not None:
        for letter, angle in zip(sequence, euler * unit, strict=True):
            turn = pin.exp3(angle * np.eye(3)["xyz".index(letter.lower())])
            # lower case: about the rotated (moving) axes; upper case: about the fixed ones.
            rotation = rotation @ turn if letter.islower() else turn @ rotation
    elif (xyaxes := numbers("xyaxes", 6)) is not None:
        x_axis = xyaxes[:3] / np.linalg.norm(xyaxes[:3])
        y_axis = xyaxes[3:] - (xyaxes[3:] @ x_axis) * x_axis
        y_axis /= np.linalg.norm(y_axis)
        rotation = np.column_stack([x_axis, y_axis, np.cross(x_axis, y_axis)])
    elif (zaxis := numbers("zaxis", 3)) is not None:
        rotation = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), zaxis).matrix()
    return pin.SE3(rotation, np.zeros(3) if position is None else position)


def _last_line(exc: Exception) -> str:
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    message = [
        line.removeprefix("message:").strip() for line in lines if line.startswith("message:")
    ]
    return (message or lines[-1:] or ["no message"])[0]


def _mesh_scales(root: ElementTree.Element, path: Path) -> dict[str, np.ndarray]:
    """The scale of each mesh file an MJCF names (real path -> scale), with the scale a
    ``<mesh>`` takes from its default class: Pinocchio's parser (3.x) reads only a scale given on
    the ``<mesh>`` itself, so Menagerie's Shadow hand (``<default><mesh scale="0.001 ..."/>``)
    came out 1,000 times too large."""
    defaults: dict[str, str | None] = {}  # class -> its mesh scale (inherited), "main" the top

    def walk(node: ElementTree.Element, name: str, inherited: str | None) -> None:
        mesh = node.find("mesh")
        scale = mesh.get("scale", inherited) if mesh is not None else inherited
        defaults[name] = scale
        for child in node.findall("default"):
            walk(child, child.get("class", "main"), scale)

    for top in root.findall("default"):
        walk(top, top.get("class", "main"), None)
    compiler = root.find("compiler")
    folder = path.parent
    if compiler is not None:
        folder = folder / compiler.get("meshdir", compiler.get("assetdir", ""))
    scales: dict[str, np.ndarray] = {}
    for asset in root.findall("asset"):
        for mesh in asset.findall("mesh"):
            text = mesh.get("scale") or defaults.get(mesh.get("class", "main"))
            if text is None or mesh.get("file") is None:
                continue
            try:
                scale = np.array([float(x) for x in text.split()])
            except ValueError:
                continue  # MuJoCo would refuse it; so will the parser's own reading
            if scale.size == 1:
                scale = np.repeat(scale, 3)
            if scale.size == 3:
                scales[os.path.realpath(folder / str(mesh.get("file")))] = scale
    return scales


def _rescale(geometry: pin.GeometryModel, scales: dict[str, np.ndarray], path: Path) -> None:
    """Reload each mesh whose scale Pinocchio's parser missed (see :func:`_mesh_scales`)."""
    for g in geometry.geometryObjects:
        if not g.meshPath or not isinstance(g.geometry, coal.BVHModelBase):
            continue
        scale = scales.get(os.path.realpath(g.meshPath))
        if scale is None or np.allclose(scale, g.meshScale):
            continue
        try:
            with captured_stderr():
                g.geometry = coal.MeshLoader().load(g.meshPath, scale)
        except Exception as exc:  # coal raises plain RuntimeError/ValueError subclasses
            raise ModelError(f"{path}: could not load the mesh {g.meshPath}: {exc}") from exc
        g.meshScale = scale


def hand_hulls(collision: pin.GeometryModel, path: Path) -> None:
    """Each collision mesh of a hand (URDF or MJCF) becomes its convex hull, as MuJoCo collides
    meshes (its documentation, "mesh": "the convex hull of the mesh is used for collisions").
    Against a mesh object coal's distance between two meshes is 0 wherever they overlap (no
    depth, no normal): the Panda's palm mesh sat 1.5-2.6 cm inside the bottle at pregrasps that
    pingrasp found clear and MuJoCo refused. Objects keep their meshes as they are."""
    for g in collision.geometryObjects:
        if isinstance(g.geometry, coal.BVHModelBase):
            g.geometry = _convex_hull(g.geometry, f"{g.name} of {path}")


def _convex_hull(mesh: coal.BVHModelBase, name: str) -> coal.ConvexBase:
    if mesh.convex is not None:  # built already (by the loader, the scene or close_hand's bound)
        return mesh.convex
    if mesh.num_vertices < 4:
        raise ModelError(
            f"the mesh {name!r} has {mesh.num_vertices} vertices: a solid needs at least 4 (a "
            "single triangle encloses nothing)"
        )
    try:
        with captured_stderr():
            mesh.buildConvexHull(True, "Qt")
    except Exception as exc:  # e.g. "Too many neighbors" (a vertex with > 255), qhull's errors
        raise ModelError(
            f"coal cannot build the convex hull of {name!r}: {exc}; simplify or remesh it (a hull "
            "vertex may have at most 255 neighbours)"
        ) from exc
    return mesh.convex


def _without_massless_inertials(path: Path) -> str | None:
    """The URDF's text without its ``<inertial>`` elements that give no ``<mass>`` (urdfdom
    refuses them; DexGraspBench's CoACD URDFs have them), or None when it has none."""
    root = _xml_root(path)
    if root is None:
        return None  # urdfdom says what is wrong
    dropped = 0
    for link in root.iter("link"):
        for inertial in link.findall("inertial"):
            if inertial.find("mass") is None:
                link.remove(inertial)
                dropped += 1
    return ElementTree.tostring(root, encoding="unicode") if dropped else None


#: URDFs already parsed: key (path, free, package dirs, geometry_inertia) -> (stamps of the URDF
#: and every mesh it names, models). Parsing is the cost of loading a hand (the Panda's visual
#: meshes take a second; a data set loads the same hand for every object).
_PARSED: dict[tuple, tuple[tuple, tuple]] = {}
_PARSED_LIMIT = 32


def _stamps(paths: list[str]) -> tuple:
    """(path, mtime, size) of each file, (path, -1, -1) for one that is gone."""
    out: list[tuple[str, int, int]] = []
    for name in paths:
        try:
            stat = os.stat(name)
        except OSError:
            out.append((name, -1, -1))
        else:
            out.append((name, stat.st_mtime_ns, stat.st_size))
    return tuple(out)


def load_urdf(
    path: Path, free: bool, package_dirs: list[str], geometry_inertia: bool = False
) -> tuple[pin.Model, pin.GeometryModel, pin.GeometryModel]:
    """(model, collision model, visual model) of a URDF, on a free-flyer root joint if ``free``.
    With ``geometry_inertia`` (the inertia will be computed from the geometry), ``<inertial>``
    elements without a ``<mass>`` are dropped first instead of refused.

    A URDF parsed before is not parsed again while neither it nor any mesh it names has changed
    (modification time and size): the caller gets copies of the models parsed then.

    Raises:
        ModelError: urdfdom or Pinocchio could not parse it (with urdfdom's first message).
    """
    key = (str(Path(path).resolve()), free, tuple(package_dirs), geometry_inertia)
    if key in _PARSED:
        stamps, models = _PARSED[key]
        if _stamps([name for name, *_ in stamps]) == stamps:
            return tuple(m.copy() for m in models)
    models = _parse_urdf(Path(path), free, package_dirs, geometry_inertia)
    meshes = sorted({g.meshPath for m in models[1:] for g in m.geometryObjects if g.meshPath})
    if len(_PARSED) >= _PARSED_LIMIT:
        _PARSED.pop(next(iter(_PARSED)))
    _PARSED[key] = (_stamps([key[0], *meshes]), models)
    return tuple(m.copy() for m in models)


def _parse_urdf(
    path: Path, free: bool, package_dirs: list[str], geometry_inertia: bool
) -> tuple[pin.Model, pin.GeometryModel, pin.GeometryModel]:
    """:func:`load_urdf` without the memory."""
    _check_tree(path)
    text = _without_massless_inertials(path) if geometry_inertia else None
    with captured_stderr() as messages:
        try:
            root = [pin.JointModelFreeFlyer()] if free else []
            if text is None:
                model = pin.buildModelFromUrdf(str(path), *root)
                collision = pin.buildGeomFromUrdf(
                    model, str(path), pin.COLLISION, package_dirs=package_dirs
                )
                visual = pin.buildGeomFromUrdf(
                    model, str(path), pin.VISUAL, package_dirs=package_dirs
                )
            else:  # meshes are found through package_dirs (the URDF's folder first)
                model = pin.buildModelFromXML(text, *root)
                collision = pin.buildGeomFromUrdfString(
                    model, text, pin.COLLISION, package_dirs=package_dirs
                )
                visual = pin.buildGeomFromUrdfString(
                    model, text, pin.VISUAL, package_dirs=package_dirs
                )
        except (RuntimeError, ValueError) as exc:
            raise ModelError(f"could not load the URDF {path}: {exc}") from exc
    if "Error" in messages.getvalue():
        first = _first_error(messages.getvalue())
        hint = ""
        if "nertial" in first and not geometry_inertia:
            hint = (
                '; for an object, load_scene(..., inertia="geometry") (--inertia geometry) '
                "computes the inertia from its collision geometry instead"
            )
        raise ModelError(f"could not parse the URDF {path}: {first}{hint}")
    return model, collision, visual
