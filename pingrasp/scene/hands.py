"""Hands: a Pinocchio model with its fingers, the joints that close them, and a closing synergy.

A :class:`Hand` is loaded by :func:`load_hand` from a shipped name or a user's URDF:

- ``"three_finger"``: pingrasp's own hand (``urdf/three_finger_hand.urdf``: two spreading fingers
  and a thumb, rounded fingertips), the default;
- ``"allegro"``: the Allegro right hand (4 fingers, 16 revolute joints, box phalanges and sphere
  fingertips) from the ``example-robot-data`` package (the Pinocchio team's model set, installed
  from PyPI: pingrasp reads its URDF where pip put it, it ships no copy);
- ``"panda_gripper"``: the Franka hand (two prismatic fingers), carved out of example-robot-data's
  Panda arm URDF (the only place the package has it): the hand's frame ``panda_hand`` becomes the
  root, the arm's links are left out;
- ``"parallel_jaw"``: a parallel-jaw gripper of pingrasp's own (``urdf/parallel_jaw_gripper.urdf``:
  two prismatic jaws with wide flat pads).

A MuJoCo MJCF hand (``.xml``) is read by Pinocchio's MJCF parser; MuJoCo Menagerie's Allegro, LEAP
and Shadow right hands come with descriptions (:data:`MENAGERIE_DESCRIPTIONS`).

A **hand description** (a dict, or a JSON file) says what the kinematic tree alone cannot::

    {
      "fingers": {                       # each finger: its joints (proximal first) and tip frame
        "index": {"joints": ["j0", "j1", "j2"], "tip": "index_tip", "synergy": [0, 1, 1]}
      },
      "open": {"thumb_rotation": 1.2},   # the open configuration (default: 0 within the limits)
      "object_pose": [0, 0, 0.1, 0, 0, 0, 1],  # where an object sits in the root frame [m], xyz+quat
      "approach": [0, 0, 1]              # the approach axis (default: towards object_pose)
    }

Without a description, fingers are found from the tree: each chain of one-degree-of-freedom joints
from a branch point (or the root) to a leaf is a finger, its tip frame is the last frame on the leaf
joint, and it closes along every joint's positive direction (synergy all ones). The **synergy** is a
joint-velocity direction per finger (in the spirit of GraspIt!'s eigengrasps): closing moves each
finger's joints as :math:`q \\leftarrow q + s\\,\\sigma`, joints with :math:`\\sigma = 0` stay.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from .._files import read_regular_text
from .._validation import as_array
from ..errors import InvalidTypeError, ModelError
from ..tolerances import NORM_TOL, ROTATION_TOL
from ._urdf import hand_hulls, load_mjcf, load_urdf

__all__ = [
    "MENAGERIE_DESCRIPTIONS",
    "SHIPPED_HANDS",
    "Finger",
    "Hand",
    "finger_sequence",
    "load_hand",
    "models_dir",
]


def models_dir() -> Path:
    """The folder of the shipped models (``urdf/`` of the repository, installed as pingrasp/models)."""
    from importlib import resources

    try:
        installed = Path(str(resources.files("pingrasp.models")))
        if (installed / "three_finger_hand.urdf").is_file():
            return installed
    except ModuleNotFoundError:  # pragma: no cover - a checkout without install
        pass
    checkout = Path(__file__).resolve().parents[2] / "urdf"
    if (checkout / "three_finger_hand.urdf").is_file():
        return checkout
    raise ModelError(  # pragma: no cover - a broken install
        "the shipped models were not found; reinstall pingrasp (pip install .)"
    )


def _example_robot_data(relative: str, hand: str) -> tuple[Path, Path]:
    """(a file of example-robot-data, the folder that ``package://`` URIs resolve from); a missing
    package is an error that names the hand and the extra that installs it."""
    import importlib.metadata

    try:
        distribution = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:
        raise ModelError(
            f"the {hand} hand comes from the example-robot-data package, which is not installed: "
            'pip install "pingrasp[hands]" (or pip install example-robot-data)'
        ) from exc
    for entry in distribution.files or ():
        if str(entry).endswith(relative):
            path = Path(str(distribution.locate_file(entry)))
            # .../cmeel.prefix/share/example-robot-data/robots/<robot>/urdf/<file>
            return path, path.parents[4]
    raise ModelError(f"example-robot-data has no {relative}; upgrade it")  # pragma: no cover


#: Where the shipped hands come from, and their descriptions.
_SHIPPED: dict[str, dict] = {
    "three_finger": {
        "urdf": "three_finger_hand.urdf",
        "fingers": {
            finger: {
                "joints": ([f"{finger}_spread_joint"] if finger != "thumb" else [])
                + [f"{finger}_proximal_joint", f"{finger}_distal_joint"],
                "tip": f"{finger}_tip",
                # The distal phalanx curls faster, so that fingertips, not the inner sides of the
                # fingers, meet the objects (the rates of the first release).
                "synergy": ([0.0] if finger != "thumb" else []) + [0.3, 1.0],
            }
            for finger in ("f1", "f2", "thumb")
        },
        "object_pose": [0.0, 0.0, 0.11, 0.0, 0.0, 0.0, 1.0],
    },
    "allegro": {
        "example_robot_data": "allegro_hand_description/urdf/allegro_right_hand.urdf",
        "fingers": {
            name: {
                "joints": [f"joint_{4 * i + k}.0" for k in range(4)],
                "tip": f"link_{4 * i + 3}.0_tip",
                "synergy": [0.0, 1.0, 1.0, 1.0] if name != "thumb" else [0.0, 0.6, 1.0, 1.0],
            }
            for i, name in enumerate(("index", "middle", "ring", "thumb"))
        },
        # The thumb turned to oppose the fingers; the fingers' bases straight.
        "open": {"joint_12.0": 1.35, "joint_13.0": 0.2},
        # An object in front of the palm (+x), between the fingers and the thumb, turned by 90
        # degrees about z (a cylinder's axis along the row of fingers) [m].
        "object_pose": [0.055, 0.0, 0.025, 0.0, 0.0, 0.7071067811865476, 0.7071067811865476],
    },
    "panda_gripper": {
        "example_robot_data": "panda_description/urdf/panda.urdf",
        # The Franka hand, carved out of the Panda arm's URDF: its root frame is panda_hand.
        "carve": {"root": "panda_hand", "joints": ["panda_finger_joint1", "panda_finger_joint2"]},
        "fingers": {
            "left": {
                "joints": ["panda_finger_joint1"],
                "tip": "panda_leftfinger",
                "synergy": [-1.0],
            },
            "right": {
                "joints": ["panda_finger_joint2"],
                "tip": "panda_rightfinger",
                "synergy": [-1.0],
            },
        },
        "open": {"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04},
        # Between the fingertips' pads, where the hand's tool-centre frame (panda_hand_tcp) is.
        "object_pose": [0.0, 0.0, 0.1034, 0.0, 0.0, 0.0, 1.0],
    },
    "parallel_jaw": {
        "urdf": "parallel_jaw_gripper.urdf",
        "fingers": {
            "left": {"joints": ["left_jaw_joint"], "tip": "left_jaw", "synergy": [1.0]},
            "right": {"joints": ["right_jaw_joint"], "tip": "right_jaw", "synergy": [1.0]},
        },
        "object_pose": [0.0, 0.0, 0.045, 0.0, 0.0, 0.0, 1.0],
    },
}

#: Names of the shipped hands.
SHIPPED_HANDS = tuple(_SHIPPED)

#: Descriptions of MuJoCo Menagerie's hands (``wonik_allegro``, ``leap_hand``, ``shadow_hand``:
#: their ``right_hand.xml``), keyed by the MJCF's ``<mujoco model=...>``. :func:`load_hand` uses
#: one when it loads an MJCF of that name whose joints and frames are all there (a user's
#: description overrides any key). ``"frame"``: the body whose frame ``object_pose`` and
#: ``approach`` are given in (so that a copy rooted elsewhere, as DexGraspBench's Shadow without
#: its forearm, gets them right). Measured on Menagerie's files by
#: ``scripts/peers/menagerie_hands.py``.
MENAGERIE_DESCRIPTIONS: dict[str, dict] = {
    "allegro_right": {
        "fingers": {
            name: {
                "joints": [f"{prefix}j{k}" for k in range(4)],
                "tip": f"{prefix}_tip",
                "synergy": [0.0, 1.0, 1.0, 1.0] if prefix != "th" else [0.0, 0.6, 1.0, 1.0],
            }
            for name, prefix in (("index", "ff"), ("middle", "mf"), ("ring", "rf"), ("thumb", "th"))
        },
        # The palm frame is the URDF Allegro's: the same thumb opposition and object placement.
        "frame": "palm",
        "open": {"thj0": 1.35, "thj1": 0.2},
        "object_pose": [0.055, 0.0, 0.025, 0.0, 0.0, 0.7071067811865476, 0.7071067811865476],
    },
    "leap_rh": {
        "fingers": {
            **{
                name: {
                    # mcp flexes, rot spreads (kept), pip and dip flex.
                    "joints": [f"{p}_mcp", f"{p}_rot", f"{p}_pip", f"{p}_dip"],
                    "tip": f"{p}_ds",
                    "synergy": [1.0, 0.0, 1.0, 1.0],
                }
                for name, p in (("index", "if"), ("middle", "mf"), ("ring", "rf"))
            },
            "thumb": {
                "joints": ["th_cmc", "th_axl", "th_mcp", "th_ipl"],
                "tip": "th_ds",
                "synergy": [0.0, 0.0, 1.0, 1.0],
            },
        },
        # The thumb turned down in front of the palm (its face is the root frame's -z), the
        # object between it and the fingers [m].
        "frame": "palm",
        "open": {"th_cmc": 1.5, "th_axl": 1.0},
        "object_pose": [-0.03, -0.023, -0.065, 0.0, 0.0, 0.0, 1.0],
        "approach": [0.0, 0.0, -1.0],
    },
    "right_shadow_hand": {
        "fingers": {
            **{
                name: {
                    "joints": [f"rh_{p}J4", f"rh_{p}J3", f"rh_{p}J2", f"rh_{p}J1"],
                    "tip": f"rh_{p.lower()}distal",
                    "synergy": [0.0, 1.0, 1.0, 1.0],
                }
                for name, p in (("first", "FF"), ("middle", "MF"), ("ring", "RF"))
            },
            "little": {
                "joints": ["rh_LFJ5", "rh_LFJ4", "rh_LFJ3", "rh_LFJ2", "rh_LFJ1"],
                "tip": "rh_lfdistal",
                "synergy": [0.0, 0.0, 1.0, 1.0, 1.0],
            },
            "thumb": {
                "joints": ["rh_THJ5", "rh_THJ4", "rh_THJ3", "rh_THJ2", "rh_THJ1"],
                "tip": "rh_thdistal",
                "synergy": [0.0, 0.0, 0.0, 1.0, 1.0],
            },
        },
        # The fingers along the palm's +z, its face towards -y (Menagerie's grasp_site is at
        # (0, -0.035, 0.09)); the wrist joints stay at 0, the thumb opposed in front of the palm.
        "frame": "rh_palm",
        "open": {"rh_THJ5": 0.8, "rh_THJ4": 1.2},
        "object_pose": [0.01, -0.04, 0.093, 0.0, 0.0, -0.7071067811865476, 0.7071067811865476],
        "approach": [0.0, -1.0, 0.0],
    },
}

_DESCRIPTION_KEYS = {
    "urdf",
    "example_robot_data",
    "carve",
    "fingers",
    "open",
    "object_pose",
    "approach",
}

#: The largest hand description read [bytes]: a description is a few kB.
MAX_DESCRIPTION_BYTES = 1 << 20
_FINGER_KEYS = {"joints", "tip", "synergy"}


@dataclass(frozen=True, eq=False)
class Finger:
    """One finger of a hand.

    Attributes:
        name: the finger's name.
        joints: its joints, proximal first (Pinocchio joint names).
        joint_ids: their Pinocchio joint indices.
        q_indices: their indices in q.
        links: the bodies it moves (frame names of the links on its joints), proximal first.
        tip_frame: the fingertip frame's name.
        synergy: the closing direction of its joints (same order as ``joints``) [rad/s or m/s].
    """

    name: str
    joints: tuple[str, ...]
    joint_ids: tuple[int, ...]
    q_indices: tuple[int, ...]
    links: tuple[str, ...]
    tip_frame: str
    synergy: np.ndarray


@dataclass(frozen=True, eq=False)
class Hand:
    """A hand: its Pinocchio models, fingers, open configuration and default object placement.

    Attributes:
        name: the hand's name (the shipped name, or the URDF's stem).
        model: the Pinocchio model; its root (universe) frame is the hand's root frame.
        collision_model: coal collision geometry.
        visual_model: visual geometry.
        fingers: the fingers.
        q_open: the open configuration [rad, m].
        object_pose: where an object sits by default, in the root frame (``rMo``).
        source: the URDF the hand was loaded from.
        root_in_file: the root frame in the world frame of the hand's file, ``fMr``: an MJCF's
            root body's pose (Pinocchio's parser makes that body's frame the root and drops it),
            the identity for a URDF. A palm pose in a grasp file is the file frame's.
        approach: the hand's approach axis, a unit vector in the root frame: the planner turns
            approach directions onto it and backs objects off along it (the description's
            ``"approach"``; by default the direction of ``object_pose``'s translation, which
            suits a hand whose root frame is in its palm).
    """

    name: str
    model: pin.Model
    collision_model: pin.GeometryModel
    visual_model: pin.GeometryModel
    fingers: tuple[Finger, ...]
    q_open: np.ndarray
    object_pose: pin.SE3
    source: Path
    approach: np.ndarray = field(default_factory=lambda: np.zeros(3))
    root_in_file: pin.SE3 = field(default_factory=pin.SE3.Identity)

    def __post_init__(self) -> None:
        if not np.any(self.approach):
            centre = self.object_pose.translation
            norm = float(np.linalg.norm(centre))
            if norm == 0.0:
                raise ModelError(
                    "the hand's object_pose is at its root frame's origin, so it gives no approach "
                    'axis: give the description an "approach" (a unit 3-vector in the root frame)'
                )
            object.__setattr__(self, "approach", centre / norm)

    def finger(self, name: str) -> Finger:
        """The finger called ``name``.

        Raises:
            ModelError: no finger has that name (the error lists them).
        """
        for finger in self.fingers:
            if finger.name == name:
                return finger
        raise ModelError(f"no finger {name!r}; the hand's fingers are {self.finger_names}")

    @property
    def finger_names(self) -> list[str]:
        """The fingers' names, in order."""
        return [f.name for f in self.fingers]

    def finger_of_joint(self) -> dict[int, str]:
        """Pinocchio joint index -> name of the finger it belongs to."""
        return {j: f.name for f in self.fingers for j in f.joint_ids}


def _read_description(description: object) -> dict:
    if description is None:
        return {}
    if isinstance(description, str | Path):
        path = Path(description)
        text = read_regular_text(
            path,
            MAX_DESCRIPTION_BYTES,
            lambda reason: ModelError(f"the hand description {path} {reason}"),
        )
        try:
            description = json.loads(text)
        except RecursionError as exc:
            raise ModelError(f"the hand description {path} is nested too deeply") from exc
        except json.JSONDecodeError as exc:
            raise ModelError(f"the hand description {path} is not JSON: {exc.msg}") from exc
    if not isinstance(description, Mapping):
        raise InvalidTypeError("description", "a dict or the path of a JSON file", description)
    unknown = set(description) - _DESCRIPTION_KEYS
    if unknown:
        raise ModelError(
            f"unknown keys {sorted(unknown)} in the hand description; valid keys: "
            f"{sorted(_DESCRIPTION_KEYS - {'urdf', 'example_robot_data'})}"
        )
    return dict(description)


def _menagerie_description(name: str | None, model: pin.Model) -> tuple[str, dict] | None:
    """(name, description) of a Menagerie hand (:data:`MENAGERIE_DESCRIPTIONS`) when the MJCF is
    one: its model name is known and every joint the description names is in the model."""
    known = MENAGERIE_DESCRIPTIONS.get(str(name))
    if known is None:
        return None
    joints = [j for f in known["fingers"].values() for j in f["joints"]] + list(known["open"])
    frames = [known["frame"], *(f["tip"] for f in known["fingers"].values())]
    if not all(model.existJointName(j) for j in joints) or not all(map(model.existFrame, frames)):
        return None  # an edited copy: the tree decides, or the user's description
    # object_pose and approach from the named body's frame into the root frame, at q = 0.
    data = model.createData()
    q = np.clip(pin.neutral(model), model.lowerPositionLimit, model.upperPositionLimit)
    pin.framesForwardKinematics(model, data, q)
    rMf = data.oMf[model.getFrameId(known["frame"])]
    description = {k: v for k, v in known.items() if k != "frame"}
    description["object_pose"] = pin.SE3ToXYZQUAT(rMf * _pose(known["object_pose"])).tolist()
    description["approach"] = (rMf.rotation @ np.asarray(known.get("approach", [0, 0, 0]))).tolist()
    if "approach" not in known:
        del description["approach"]
    return str(name), description


def _check_joints(model: pin.Model, path: Path) -> None:
    """A hand's joints are revolute or prismatic (one degree of freedom, a non-zero axis): a
    floating or planar joint would let a finger drift free, and a zero axis never moves."""
    data = model.createData()
    q = pin.neutral(model)
    pin.computeJointJacobians(model, data, q)
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.nv != 1:
            raise ModelError(
                f"{path}: joint {model.names[j]!r} is a {joint.shortname()} joint with "
                f"{joint.nv} degrees of freedom; a hand's joints are revolute or prismatic"
            )
        jacobian = np.asarray(pin.getJointJacobian(model, data, j, pin.LOCAL)).reshape(6, -1)
        column = jacobian[:, joint.idx_v]
        if not np.linalg.norm(column) > NORM_TOL:
            raise ModelError(
                f"{path}: joint {model.names[j]!r} has a zero axis (it never moves); give its "
                "<axis xyz> a non-zero direction"
            )


def _children(model: pin.Model) -> dict[int, list[int]]:
    children: dict[int, list[int]] = {j: [] for j in range(model.njoints)}
    for j in range(1, model.njoints):
        children[model.parents[j]].append(j)
    return children


def _discover_fingers(model: pin.Model) -> dict[str, dict]:
    """Fingers from the tree: chains of 1-DoF joints from a branch point (or the root) to a leaf."""
    children = _children(model)
    fingers = {}
    for leaf in range(1, model.njoints):
        if children[leaf]:
            continue
        chain = [leaf]
        while model.parents[chain[-1]] != 0 and len(children[model.parents[chain[-1]]]) == 1:
            chain.append(model.parents[chain[-1]])
        chain.reverse()
        if any(model.joints[j].nq != 1 for j in chain):
            continue  # a free-flyer or spherical joint is no finger joint
        frames = [f for f in model.frames if f.parentJoint == leaf]
        if not frames:  # pragma: no cover - every joint of a parsed URDF has its child's frame
            raise ModelError(f"joint {model.names[leaf]!r} carries no link; give a description")
        tip = [f.name for f in frames if "tip" in f.name.lower()] or [frames[-1].name]
        fingers[model.names[chain[0]]] = {
            "joints": [model.names[j] for j in chain],
            "tip": tip[0],
            "synergy": [1.0] * len(chain),
        }
    if not fingers:
        raise ModelError(
            "no fingers found in the hand's kinematic tree (no chain of revolute or prismatic joints "
            'ends in a leaf); give a description: {"fingers": {"name": {"joints": [...], '
            '"tip": "frame", "synergy": [...]}}}'
        )
    return fingers


def _finger(model: pin.Model, name: str, spec: object) -> Finger:
    if not isinstance(spec, Mapping) or not {"joints", "tip"} <= set(spec):
        raise ModelError(
            f"finger {name!r}: give 'joints' (a list of joint names) and 'tip' (a frame)"
        )
    unknown = set(spec) - _FINGER_KEYS
    if unknown:
        raise ModelError(
            f"finger {name!r}: unknown keys {sorted(unknown)}; valid: {sorted(_FINGER_KEYS)}"
        )
    joints = list(spec["joints"])
    valid = list(model.names)[1:]
    ids = []
    for joint in joints:
        if not isinstance(joint, str) or not model.existJointName(joint):
            raise ModelError(f"finger {name!r}: no joint {joint!r}; the hand's joints are {valid}")
        index = model.getJointId(joint)
        if model.joints[index].nq != 1:
            raise ModelError(f"finger {name!r}: joint {joint!r} is not revolute or prismatic")
        ids.append(index)
    tip = spec["tip"]
    if not isinstance(tip, str) or not model.existFrame(tip):
        raise ModelError(f"finger {name!r}: no frame {tip!r} for its tip")
    synergy = as_array(spec.get("synergy", [1.0] * len(joints)), (len(joints),), f"{name} synergy")
    if not synergy.any():
        raise ModelError(f"finger {name!r}: the synergy is zero, so the finger would never close")
    links = tuple(
        f.name
        for j in ids
        for f in model.frames
        if f.parentJoint == j and f.type == pin.FrameType.BODY
    )
    return Finger(
        name=name,
        joints=tuple(joints),
        joint_ids=tuple(ids),
        q_indices=tuple(model.joints[j].idx_q for j in ids),
        links=links,
        tip_frame=tip,
        synergy=synergy,
    )


def _carve(
    model: pin.Model,
    collision: pin.GeometryModel,
    visual: pin.GeometryModel,
    root: str,
    joints: list[str],
) -> tuple[pin.Model, pin.GeometryModel, pin.GeometryModel]:
    """A hand that stands alone, cut out of a larger model (a gripper on an arm).

    The new model's universe is the frame ``root`` (fixed there, its body's inertia with it); each
    of ``joints`` (children of root's joint) keeps its placement relative to root, its inertia, its
    limits, its body frames and geometries; root's own geometries come along, re-expressed in it.
    """
    root_id = model.getFrameId(root)
    rootF = model.frames[root_id]
    base_joint = rootF.parentJoint
    jMr = rootF.placement  # root in its joint's frame
    hand = pin.Model()
    hand.name = root
    hand.appendBodyToJoint(0, rootF.inertia, pin.SE3.Identity())
    new_root = hand.addBodyFrame(root, 0, pin.SE3.Identity(), 0)
    for frame in model.frames:  # fixed frames on root's joint (e.g. a tool centre point)
        if (
            frame.parentJoint == base_joint
            and frame.name != root
            and frame.type == pin.FrameType.BODY
        ):
            hand.addFrame(
                pin.Frame(frame.name, 0, 0, jMr.actInv(frame.placement), pin.FrameType.OP_FRAME)
            )
    mapping = {base_joint: 0}
    for name in joints:
        j = model.getJointId(name)
        if model.parents[j] != base_joint:
            raise ModelError(f"carve: {name} is not a child of {root}'s joint")
        q = model.joints[j].idx_q
        new = hand.addJoint(
            0,
            model.joints[j],
            jMr.actInv(model.jointPlacements[j]),
            name,
            model.effortLimit[q : q + 1],
            model.velocityLimit[q : q + 1],
            model.lowerPositionLimit[q : q + 1],
            model.upperPositionLimit[q : q + 1],
        )
        hand.appendBodyToJoint(new, model.inertias[j], pin.SE3.Identity())
        joint_frame = hand.addJointFrame(new, new_root)
        for frame in model.frames:
            if frame.parentJoint == j and frame.type == pin.FrameType.BODY:
                hand.addBodyFrame(frame.name, new, frame.placement, joint_frame)
        mapping[j] = new
    out = []
    for gmodel in (collision, visual):
        carved = pin.GeometryModel()
        for g in gmodel.geometryObjects:
            if g.parentJoint not in mapping:
                continue
            if g.parentJoint == base_joint:
                if model.frames[g.parentFrame].name != root:
                    continue  # the arm's own links on that joint
                placement, frame_id = jMr.actInv(g.placement), new_root
            else:
                placement = g.placement
                frame_id = hand.getFrameId(model.frames[g.parentFrame].name)
            copy = pin.GeometryObject(
                g.name,
                mapping[g.parentJoint],
                frame_id,
                placement,
                g.geometry,
                g.meshPath,
                g.meshScale,
            )
            copy.meshColor = g.meshColor
            carved.addGeometryObject(copy)
        out.append(carved)
    return hand, out[0], out[1]


def _pose(values: object) -> pin.SE3:
    array = as_array(values, (7,), "object_pose")
    quaternion = array[3:]
    if abs(np.linalg.norm(quaternion) - 1.0) > ROTATION_TOL:
        raise ModelError("object_pose: the quaternion (x, y, z, w) must have norm 1")
    return pin.XYZQUATToSE3(array)


def load_hand(spec: str | Path | Hand = "three_finger", description: object = None) -> Hand:
    """Load a hand (see the module docstring).

    Args:
        spec: a shipped name (:data:`SHIPPED_HANDS`), the path of a hand URDF or MuJoCo MJCF
            (``.xml``, read by Pinocchio's MJCF parser), or a :class:`Hand` (returned as it is).
        description: a hand description (dict or JSON path) for a URDF; shipped hands have theirs.

    Raises:
        ModelError: an unknown name, an unreadable URDF, or a description that does not fit it.
    """
    if isinstance(spec, Hand):
        return spec
    if not isinstance(spec, str | Path):
        raise InvalidTypeError(
            "hand", f"a shipped hand ({', '.join(SHIPPED_HANDS)}), a URDF path or a Hand", spec
        )
    if isinstance(spec, str) and spec in _SHIPPED:
        shipped = _SHIPPED[spec]
        desc = {**shipped, **_read_description(description)}
        if "example_robot_data" in shipped:
            path, package = _example_robot_data(shipped["example_robot_data"], spec)
        else:
            path, package = models_dir() / shipped["urdf"], models_dir()
        name = spec
    else:
        path = Path(spec)
        if not path.is_file() or path.suffix.lower() not in (".urdf", ".xml"):
            raise ModelError(
                f"unknown hand {str(spec)!r}: not a shipped hand ({', '.join(SHIPPED_HANDS)}) and "
                "not a .urdf (or MuJoCo .xml) file"
            )
        desc, package, name = _read_description(description), path.parent, path.stem
    root_in_file = pin.SE3.Identity()
    if path.suffix.lower() == ".xml":
        model, collision, visual, root_in_file, mjcf_name = load_mjcf(path)
        known = _menagerie_description(mjcf_name, model)
        if known is not None:
            name, desc = known[0], {**known[1], **desc}
    else:
        model, collision, visual = load_urdf(path, False, [str(package), str(package.parent)])
        hand_hulls(collision, path)
    _check_joints(model, path)
    if "carve" in desc:
        model, collision, visual = _carve(model, collision, visual, **desc["carve"])
    if "fingers" in desc and not desc["fingers"]:
        raise ModelError(
            "the hand description's 'fingers' is empty; name each finger's joints and tip, or "
            "leave 'fingers' out to find them from the kinematic tree"
        )
    specs = desc.get("fingers") or _discover_fingers(model)
    if not isinstance(specs, Mapping):
        raise ModelError(
            "the description's 'fingers' must map finger names to their joints and tip"
        )
    fingers = tuple(_finger(model, name, spec) for name, spec in specs.items())
    q_open = np.clip(pin.neutral(model), model.lowerPositionLimit, model.upperPositionLimit)
    for joint, value in dict(desc.get("open", {})).items():
        if not model.existJointName(joint):
            raise ModelError(f"'open' names no joint {joint!r}")
        index = model.joints[model.getJointId(joint)].idx_q
        q_open[index] = float(as_array(value, (), f"open[{joint}]"))
    pose = _pose(desc.get("object_pose", [0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 1.0]))
    approach = np.zeros(3)
    if "approach" in desc:
        approach = as_array(desc["approach"], (3,), "approach")
        norm = float(np.linalg.norm(approach))
        if abs(norm - 1.0) > NORM_TOL:
            raise ModelError(f"'approach' must be a unit 3-vector, got {approach.tolist()}")
        approach = approach / norm
    return Hand(name, model, collision, visual, fingers, q_open, pose, path, approach, root_in_file)


def finger_sequence(hand: Hand, fingers: Sequence[str] | None) -> list[Finger]:
    """The fingers named (all when None), checked."""
    if fingers is None:
        return list(hand.fingers)
    if isinstance(fingers, str):
        raise InvalidTypeError(
            "fingers", f"a sequence of finger names from {hand.finger_names}", fingers
        )
    fingers = list(fingers)
    if not fingers:
        from ..errors import InvalidInputError

        raise InvalidInputError(
            f"fingers is empty: name at least one of {hand.finger_names}, or pass None for all"
        )
    unknown = [f for f in fingers if f not in hand.finger_names]
    if unknown:
        from ..errors import InvalidInputError

        raise InvalidInputError(
            f"unknown fingers {unknown}; the hand's fingers are {hand.finger_names}"
        )
    return [hand.finger(f) for f in fingers]
