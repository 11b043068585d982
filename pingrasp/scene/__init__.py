"""Hands and objects in Pinocchio and coal: hand specs and finger discovery, objects (primitives,
meshes, refusals), the Scene (scene) with its frozen per-configuration state (state), closing the
hand (closing).
"""

from __future__ import annotations

from .closing import PLACEMENT_CLEARANCE as PLACEMENT_CLEARANCE
from .closing import PREGRASP_DISTANCE as PREGRASP_DISTANCE
from .closing import SQUEEZE_DEPTH as SQUEEZE_DEPTH
from .hands import SHIPPED_HANDS as SHIPPED_HANDS
from .hands import Finger as Finger
from .hands import Hand as Hand
from .hands import finger_sequence as finger_sequence
from .hands import load_hand as load_hand
from .hands import models_dir as models_dir
from .scene import SHIPPED_OBJECTS as SHIPPED_OBJECTS
from .scene import Scene as Scene
from .scene import check_object as check_object
from .scene import load_scene as load_scene
from .state import CONTACT_TOL as CONTACT_TOL
from .state import HandGrasp as HandGrasp
from .state import SceneContacts as SceneContacts
from .state import SceneState as SceneState

__all__ = [
    "CONTACT_TOL",
    "PLACEMENT_CLEARANCE",
    "PREGRASP_DISTANCE",
    "SHIPPED_HANDS",
    "SHIPPED_OBJECTS",
    "SQUEEZE_DEPTH",
    "Finger",
    "Hand",
    "HandGrasp",
    "Scene",
    "SceneContacts",
    "SceneState",
    "check_object",
    "finger_sequence",
    "load_hand",
    "load_scene",
    "models_dir",
]
