"""Grasps in the field's format: DexGraspBench's ``.npy`` files, written and read.

DexGraspBench (and BODex, which writes for it) keeps one grasp per ``.npy`` file: a pickled dict
with the keys its ``src/task/eval_func/base.py`` reads (commit 1e7a5a6)::

    obj_path       the object's folder (MeshProcess layout: urdf/meshes/*.obj, info/simplified.json)
    obj_scale      the scale of its meshes [-]
    obj_pose       the object in the world, [x, y, z, qw, qx, qy, qz]
    pregrasp_qpos  the hand at the pregrasp: its palm in the world [x, y, z, qw, qx, qy, qz], then
    grasp_qpos     its joints in the order of the hand's MJCF
    squeeze_qpos

:func:`save_grasps` writes pingrasp's grasps so (the world is the object's frame, the palm is the
hand's root frame, the joints in Pinocchio's order, which is the order of the hand's MJCF that it
also writes, ``hand.xml``, built by :func:`~pingrasp.dynamics.mujoco_spec`), with the object's
folder beside them. :func:`load_grasps` reads such files back, as :class:`~pingrasp.PlannedGrasp`
(contacts and scores computed in the scene). Its pickles are read by a restricted unpickler that
builds only dicts, strings, numbers and NumPy arrays: a file cannot run code.
"""

from __future__ import annotations

import io
import json
import os
import pickle
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import ClassVar

import numpy as np
import pinocchio as pin

from ._files import write_all
from ._validation import as_array, check_choice
from .analysis.batch import score_grasps
from .core.scaling import object_torque_scale
from .dynamics.hold import grasp_configurations
from .errors import CommandError, InvalidInputError, InvalidTypeError
from .planning.planner import GraspPlan, PlannedGrasp
from .scene._shapes import shape_mesh
from .scene.scene import HandGrasp, Scene

__all__ = [
    "DEXGRASPBENCH_KEYS",
    "FORMATS",
    "MAX_NPY_BYTES",
    "grasp_from_qpos",
    "load_grasps",
    "save_grasps",
]

#: The formats of :func:`save_grasps` and :func:`load_grasps`.
FORMATS = ("dexgraspbench",)
#: The keys DexGraspBench's evaluation reads from a grasp file.
DEXGRASPBENCH_KEYS = (
    "obj_path",
    "obj_scale",
    "obj_pose",
    "pregrasp_qpos",
    "grasp_qpos",
    "squeeze_qpos",
)
#: Largest grasp file read [bytes] (a grasp is a few hundred bytes).
MAX_NPY_BYTES = 10_000_000


def _xyz_wxyz(pose: pin.SE3) -> np.ndarray:
    x, y, z, qx, qy, qz, qw = pin.SE3ToXYZQUAT(pose)
    return np.array([x, y, z, qw, qx, qy, qz])


def _se3(xyz_wxyz: object, name: str) -> pin.SE3:
    p = as_array(xyz_wxyz, (7,), name)
    norm = float(np.linalg.norm(p[3:7]))
    if abs(norm - 1.0) > 1e-3:
        raise InvalidInputError(f"{name}: a pose [x, y, z, qw, qx, qy, qz] with a unit quaternion")
    quat = pin.Quaternion(p[3] / norm, p[4] / norm, p[5] / norm, p[6] / norm)
    return pin.SE3(quat.matrix(), p[:3])


def _object_mesh(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """The object's collision geometry as vertices (n, 3) in the object frame [m] and outward
    triangles (m, 3): a mesh as it is, a primitive or convex by its hull."""
    vertices, faces = shape_mesh(scene.object_shape)
    oMg = scene.oMg
    return vertices @ oMg.rotation.T + oMg.translation, faces


def _obj_text(vertices: np.ndarray, faces: np.ndarray) -> bytes:
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    return ("\n".join(lines) + "\n").encode()


def _volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    return float(abs(np.einsum("ij,ij->i", a, np.cross(b, c)).sum()) / 6.0)


def _hand_files(scene: Scene) -> list[tuple[str, bytes]]:
    """``hand.xml`` (the hand as MJCF) and its meshes as OBJ files beside it (``hand_meshes/``):
    DexGraspBench resolves each mesh's ``file`` from the XML's folder."""
    import xml.etree.ElementTree as ET

    from .dynamics import mujoco_spec

    tree = ET.fromstring(mujoco_spec(scene, include_object=False).to_xml())
    fMr = scene.hand.root_in_file
    for body in tree.iter("body"):
        if body.get("name") == "hand_root":  # where the hand's own file has its root body
            x, y, z, qx, qy, qz, qw = pin.SE3ToXYZQUAT(fMr)
            body.set("pos", f"{x:.17g} {y:.17g} {z:.17g}")
            body.set("quat", f"{qw:.17g} {qx:.17g} {qy:.17g} {qz:.17g}")
    files = []
    for mesh in tree.iter("mesh"):
        if "vertex" not in mesh.attrib:
            continue
        vertices = np.array(mesh.attrib.pop("vertex").split(), dtype=float).reshape(-1, 3)
        faces = np.array(mesh.attrib.pop("face").split(), dtype=np.int64).reshape(-1, 3)
        name = f"hand_meshes/{mesh.attrib['name']}.obj"
        mesh.set("file", name)
        files.append((name, _obj_text(vertices, faces)))
    for actuator in tree.iter("general"):  # MuJoCo 4's default, unknown to DexGraspBench's 3.3
        if actuator.attrib.get("input") == "pos":
            del actuator.attrib["input"]
    return [("hand.xml", ET.tostring(tree, encoding="unicode").encode()), *files]


def save_grasps(
    path: str | os.PathLike,
    scene: Scene,
    grasps: GraspPlan | Sequence[PlannedGrasp | HandGrasp],
    *,
    format: str = "dexgraspbench",
) -> list[Path]:
    """Write grasps as DexGraspBench reads them: ``path/graspdata/<i>.npy``, the object's folder
    ``path/object`` (``urdf/meshes/convex_piece_000.obj``, the collision geometry in metres, and
    ``info/simplified.json`` with its mass and density) and ``path/hand.xml`` (the hand as MJCF,
    for DexGraspBench's ``hand.xml_path``). Each file is written to a temporary name and renamed
    only when all are complete.

    Args:
        path: a folder that does not exist yet, or is empty.
        scene: the scene of the grasps (free object).
        grasps: a :class:`~pingrasp.GraspPlan`, or PlannedGrasp / HandGrasp objects.
        format: ``"dexgraspbench"``.

    Returns:
        The grasp files written, in the order of ``grasps``.

    Raises:
        InvalidInputError: an unknown format, a folder that is not empty, no grasps.
        CommandError: a file could not be written (then none was).
    """
    if format not in FORMATS:
        raise InvalidInputError(f"format must be one of {FORMATS}, got {format!r}")
    if not isinstance(scene, Scene):
        raise InvalidTypeError("scene", "the grasps' Scene", scene)
    if not scene.free_object:
        raise InvalidInputError("save_grasps needs the grasps' Scene, with a free object")
    items = list(grasps.grasps if isinstance(grasps, GraspPlan) else grasps)
    if not items:
        raise InvalidInputError("no grasps to save")
    root = Path(path)
    if root.exists() and (not root.is_dir() or any(root.iterdir())):
        raise InvalidInputError(
            f"{root} exists and is not an empty folder: nothing is written over"
        )
    vertices, faces = _object_mesh(scene)
    obj = _obj_text(vertices, faces)
    mass = float(scene.object_inertia.mass)
    info = {"mass": mass, "density": mass / _volume(vertices, faces), "scale": 1.0}
    files = [
        (root / "object" / "urdf" / "meshes" / "convex_piece_000.obj", obj),
        (root / "object" / "info" / "simplified.json", json.dumps(info, indent=1).encode()),
        *((root / name, content) for name, content in _hand_files(scene)),
    ]
    written, nh = [], scene.model.nq - 7
    for i, grasp in enumerate(items):
        if not isinstance(grasp, PlannedGrasp | HandGrasp):
            raise InvalidTypeError("grasps", "PlannedGrasp or HandGrasp objects", grasp)
        stages = grasp_configurations(scene, grasp)
        # Each stage's palm in the world (the object's frame): the pose of the hand file's frame,
        # oMf = oMr fMr^-1 (hand.xml places the root body at fMr in it).
        fMr = scene.hand.root_in_file
        pre, q, squeeze = (
            np.concatenate([_xyz_wxyz(scene.object_placement(c).inverse() * fMr.inverse()), c[:nh]])
            for c in stages
        )
        record = {
            "obj_path": str((root / "object").resolve()),
            "obj_scale": 1.0,
            "obj_pose": np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
            "pregrasp_qpos": pre,
            "grasp_qpos": q,
            "squeeze_qpos": squeeze,
        }
        buffer = io.BytesIO()
        np.save(buffer, np.array(record, dtype=object), allow_pickle=True)
        target = root / "graspdata" / f"{i}.npy"
        files.append((target, buffer.getvalue()))
        written.append(target)
    try:
        for target, _ in files:
            target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CommandError(f"cannot create {root}: {exc.strerror}") from exc
    write_all(files)
    return written


class _RestrictedUnpickler(pickle.Unpickler):
    """Builds only what a DexGraspBench grasp holds: dicts, strings, numbers, NumPy arrays."""

    ALLOWED: ClassVar[frozenset[tuple[str, str]]] = frozenset(
        {
            ("numpy", "ndarray"),
            ("numpy", "dtype"),
            ("numpy.core.multiarray", "_reconstruct"),
            ("numpy._core.multiarray", "_reconstruct"),
            ("numpy.core.multiarray", "scalar"),
            ("numpy._core.multiarray", "scalar"),
            ("builtins", "dict"),
            ("collections", "OrderedDict"),
        }
    )

    def find_class(self, module: str, name: str) -> object:
        if (module, name) not in self.ALLOWED:
            raise pickle.UnpicklingError(f"a grasp file may not build {module}.{name}")
        return super().find_class(module, name)


def _read_npy(path: Path) -> dict:
    """A DexGraspBench grasp file's dict, unpickled without running code."""
    try:
        if not path.is_file():
            raise InvalidInputError(f"{path}: not a regular file")
        if path.stat().st_size > MAX_NPY_BYTES:
            raise InvalidInputError(f"{path}: larger than {MAX_NPY_BYTES:,} bytes")
        with path.open("rb") as stream:
            version = np.lib.format.read_magic(stream)
            if version == (1, 0):
                shape, _, dtype = np.lib.format.read_array_header_1_0(stream)
            else:
                shape, _, dtype = np.lib.format.read_array_header_2_0(stream)
            if dtype != np.dtype(object) or shape != ():
                raise InvalidInputError(f"{path}: not a DexGraspBench grasp (one pickled dict)")
            value = _RestrictedUnpickler(stream).load()
    except (OSError, ValueError, pickle.UnpicklingError, EOFError) as exc:
        if isinstance(exc, InvalidInputError):
            raise
        raise InvalidInputError(f"{path}: cannot read it as a DexGraspBench grasp ({exc})") from exc
    if isinstance(value, np.ndarray):
        value = value.item()
    if not isinstance(value, dict):
        raise InvalidInputError(f"{path}: holds a {type(value).__name__}, not a dict")
    missing = [k for k in ("obj_pose", "grasp_qpos") if k not in value]
    if missing:
        raise InvalidInputError(f"{path}: no {', '.join(missing)} (keys: {sorted(value)})")
    return value


def grasp_from_qpos(
    scene: Scene,
    obj_pose: object,
    pregrasp_qpos: object,
    grasp_qpos: object,
    squeeze_qpos: object,
    *,
    mu: float = 0.5,
) -> PlannedGrasp:
    """A grasp given as DexGraspBench gives it (the object and the palm in the world
    ``[x, y, z, qw, qx, qy, qz]``, then the hand's joints), as a :class:`~pingrasp.PlannedGrasp`
    of the scene: ``palm_pose`` is the hand's root frame in the object frame,
    ``oMr = wMo^{-1} wMf fMr`` (the file gives the pose ``wMf`` of its hand file's frame, in which
    the root frame sits at :attr:`~pingrasp.scene.hands.Hand.root_in_file`); the
    contacts, closure and epsilon are computed at the grasp. The three palm poses can differ (BODex
    moves the palm from the pregrasp): the others are kept as ``pregrasp_palm_pose`` and
    ``squeeze_palm_pose`` (None where equal to the grasp's), which
    :func:`~pingrasp.simulate_hold` moves the palm along, and how far they are in
    ``parameters["palm_offsets"]`` ([m] and [rad], pregrasp and squeeze). The squeeze is the
    fingers' position target: a target past a joint limit is clamped to the limit (as MuJoCo
    clamps a position actuator's control to its range), by at most
    ``parameters["squeeze_clamped"]`` [rad, m].

    Raises:
        InvalidInputError: a pose that is not one, joints that do not fit the hand.
    """
    nh = scene.model.nq - 7
    wMo = _se3(obj_pose, "obj_pose")
    stages = {}
    for key, value in (
        ("pregrasp_qpos", pregrasp_qpos),
        ("grasp_qpos", grasp_qpos),
        ("squeeze_qpos", squeeze_qpos),
    ):
        qpos = np.asarray(value, dtype=float).ravel()
        if qpos.shape != (7 + nh,):
            raise InvalidInputError(
                f"{key} has {qpos.size} numbers; this hand needs 7 (the palm) + {nh} (its joints)"
            )
        # The file gives its hand frame's pose; the root frame sits at fMr in it.
        stages[key] = (wMo.actInv(_se3(qpos[:7], key)) * scene.hand.root_in_file, qpos[7:])
    oMw = stages["grasp_qpos"][0]
    offsets = {
        k: (
            float(np.linalg.norm(p.translation - oMw.translation)),
            float(np.linalg.norm(pin.log3(oMw.rotation.T @ p.rotation))),
        )
        for k, (p, _) in stages.items()
        if k != "grasp_qpos"
    }
    q = scene.check_q(np.concatenate([stages["grasp_qpos"][1], pin.SE3ToXYZQUAT(oMw.inverse())]))
    # The squeeze is the controller's target, not a state: a target past a joint limit is
    # clamped to it, as MuJoCo clamps a position actuator's control to its ctrlrange (the joint
    # range in Menagerie's hands; 70 of DexGraspBench's 400 Shadow examples press past a limit).
    low, high = scene.model.lowerPositionLimit[:nh], scene.model.upperPositionLimit[:nh]
    squeeze, beyond = stages["squeeze_qpos"][1], 0.0
    if np.isfinite(squeeze).all():  # NaN is check_q's to refuse
        clamped = np.clip(squeeze, low, high)
        stages["squeeze_qpos"] = (stages["squeeze_qpos"][0], clamped)
        beyond = float(np.abs(clamped - squeeze).max())
    for key in ("pregrasp_qpos", "squeeze_qpos"):
        scene.check_q(np.concatenate([stages[key][1], q[-7:]]))
    state = scene.at(q)
    contacts = state.contacts(mu=mu, on_penetration="report")
    distances = [r.min_distance for r in state.geometry_data.distanceResults]
    radius = scene.object_radius
    epsilon, margin, status, closure = 0.0, 0.0, "too few contacts", False
    if len(contacts.contacts) >= 2:
        scores = score_grasps(
            np.array([[c.point for c in contacts.contacts]]),
            np.array([[c.normal for c in contacts.contacts]]),
            mu=mu,
            object_radius=radius,
        )
        epsilon, margin = float(scores.epsilon[0]), float(scores.margin[0])
        status, closure = str(scores.status[0]), bool(scores.is_force_closure[0])
    return PlannedGrasp(
        palm_pose=oMw,
        q=stages["grasp_qpos"][1].copy(),
        contacts=contacts.contacts,
        fingers=contacts.fingers,
        is_force_closure=closure,
        status=status,
        margin=margin,
        epsilon=epsilon,
        torque_scale=object_torque_scale(radius),
        holding=None,
        penetration=max(0.0, -min(distances)),
        finger_status={
            f: ("touched" if f in contacts.fingers else "missed") for f in scene.fingers
        },
        parameters={"palm_offsets": offsets, "squeeze_clamped": beyond},
        pregrasp_q=stages["pregrasp_qpos"][1].copy(),
        squeeze_q=stages["squeeze_qpos"][1].copy(),
        pregrasp_palm_pose=_unless_same(stages["pregrasp_qpos"][0], oMw),
        squeeze_palm_pose=_unless_same(stages["squeeze_qpos"][0], oMw),
    )


def _unless_same(pose: pin.SE3, grasp: pin.SE3) -> pin.SE3 | None:
    """``pose``, or None when it is the grasp's palm pose to the last bits."""
    return None if np.array_equal(pose.homogeneous, grasp.homogeneous) else pose


def load_grasps(
    path: str | os.PathLike,
    scene: Scene,
    *,
    format: str = "dexgraspbench",
    mu: float = 0.5,
    on_error: str = "raise",
) -> list[PlannedGrasp]:
    """Read DexGraspBench grasp files (one ``.npy``, or a folder searched for them) for a scene.

    Each file is read as :func:`grasp_from_qpos` reads its poses (the joints must be as many as
    the scene's hand has, in its order); ``parameters`` also keeps the file, its ``obj_path`` and
    ``obj_scale``.

    Args:
        path: a ``.npy`` file or a folder (its ``*.npy`` files, recursively, sorted).
        scene: a scene with a free object and the hand of the grasps.
        format: ``"dexgraspbench"``.
        mu: friction coefficient of the contacts' scores [-].
        on_error: ``"raise"`` (the first file that is not a grasp of this scene stops the read,
            its name in the error) or ``"skip"`` (such files are left out, and one warning
            counts them and gives the first reasons: one bad file in a data set of thousands
            does not sink the read; each grasp's ``parameters["source"]`` names its file).

    Raises:
        InvalidInputError: an unknown format or ``on_error``, a file that is not a grasp (or
            would build other objects than arrays), joints that do not fit the hand (with
            ``on_error="raise"``), a folder without grasps.
    """
    if format not in FORMATS:
        raise InvalidInputError(f"format must be one of {FORMATS}, got {format!r}")
    if not isinstance(scene, Scene):
        raise InvalidTypeError("scene", "a Scene", scene)
    if not scene.free_object:
        raise InvalidInputError("load_grasps needs a Scene with a free object")
    on_error = check_choice(on_error, "on_error", ("raise", "skip"))
    root = Path(path)
    files = sorted(root.rglob("*.npy")) if root.is_dir() else [root]
    if not files:
        raise InvalidInputError(f"{root}: no .npy grasp files")
    out, skipped = [], []
    for file in files:
        try:
            record = _read_npy(file)
            grasp = grasp_from_qpos(
                scene,
                record["obj_pose"],
                record.get("pregrasp_qpos", record["grasp_qpos"]),
                record["grasp_qpos"],
                record.get("squeeze_qpos", record["grasp_qpos"]),
                mu=mu,
            )
        except InvalidInputError as exc:
            if on_error == "raise":
                raise InvalidInputError(
                    str(exc) if str(file) in str(exc) else f"{file}: {exc}"
                ) from exc
            skipped.append(f"{file}: {exc}")
            continue
        grasp.parameters.update(
            source=str(file), obj_path=record.get("obj_path"), obj_scale=record.get("obj_scale")
        )
        out.append(grasp)
    if skipped:
        warnings.warn(
            f"load_grasps left out {len(skipped)} of {len(files)} files that are not grasps of "
            f"this scene; the first: {'; '.join(skipped[:3])}",
            stacklevel=2,
        )
    return out
