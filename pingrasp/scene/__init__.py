"""Hands and objects in Pinocchio and coal: hand specs and finger discovery, objects (primitives,
meshes, refusals), the Scene with its frozen per-configuration state, closing the hand.
"""

from __future__ import annotations

from .hands import SHIPPED_HANDS as SHIPPED_HANDS
from .hands import Finger as Finger
from .hands import Hand as Hand
from .hands import finger_sequence as finger_sequence
from .hands import load_hand as load_hand
from .hands import models_dir as models_dir
from .scene import CONTACT_TOL as CONTACT_TOL
from .scene import SHIPPED_OBJECTS as SHIPPED_OBJECTS
from .scene import HandGrasp as HandGrasp
from .scene import Scene as Scene
from .scene import SceneContacts as SceneContacts
from .scene import SceneState as SceneState
from .scene import check_object as check_object
from .scene import load_scene as load_scene

__all__ = [
    "CONTACT_TOL",
    "SHIPPED_HANDS",
    "SHIPPED_OBJECTS",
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
