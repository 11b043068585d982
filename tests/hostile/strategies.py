"""Hostile inputs, as strategies: what a careless user or an attacker passes where a number, an array,
a grasp file or a model file is expected."""

from __future__ import annotations

import copy
import json

import numpy as np
from hypothesis import strategies as st

#: Values that are not real numbers, or not finite: every numeric parameter must refuse them.
NOT_REAL = [
    "0.5",
    "1",
    "",
    "nan",
    b"1",
    True,
    False,
    np.bool_(True),
    1 + 0j,
    0.5 + 1e-3j,
    np.complex128(1),
    None,
    [0.5],
    (0.5,),
    {"mu": 0.5},
    object(),
    10**400,
    float("nan"),
    float("inf"),
    -float("inf"),
    np.array("0.5"),
    np.array(True),
    np.array(1 + 2j),
    np.array([0.5, 0.5]),
    np.float64("nan"),
]


def value_id(value: object) -> str:
    """A test id that is the same in every process (a bare ``object()``'s repr has its address,
    which made pytest-xdist's workers collect different tests)."""
    return "object()" if type(value) is object else repr(value)


#: Real values in every accepted form, all equal to 0.5.
HALF = [0.5, np.float64(0.5), np.float32(0.5), np.array(0.5), np.array(0.5, dtype=np.float32)]

hostile_scalars = st.one_of(
    st.sampled_from(NOT_REAL),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.text(max_size=5),
    st.complex_numbers(allow_nan=False, max_magnitude=10),
)

#: A valid three-contact ring grasp (force closure at mu = 0.5).
RING = [
    {"point": [0.05, 0, 0], "normal": [-1, 0, 0]},
    {"point": [-0.025, 0.0433, 0], "normal": [0.5, -0.866025403784, 0]},
    {"point": [-0.025, -0.0433, 0], "normal": [0.5, 0.866025403784, 0]},
]

#: The ring with its first contact moved off the plane and the symmetry. The exact cones'
#: epsilon of the symmetric ring takes seconds (its cone sections are coplanar, and the expanding
#: polytope builds a million facets), about 0.1 s for this one.
OFF_RING = [{"point": [0.05, 0.004, 0.003], "normal": [-1, 0, 0]}, *RING[1:]]

json_leaves = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**20), max_value=10**20),
    st.floats(allow_nan=False, allow_infinity=False),
    st.text(max_size=8),
)
json_values = st.recursive(
    json_leaves,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=12,
)
keys = st.one_of(
    st.sampled_from(
        [
            "mu",
            "mu ",
            "Mu",
            "model",
            "modle",
            "torsion_mu",
            "cone_edges",
            "cone_edge",
            "torque_scale",
            "torque-scale",
            "friction",
            "grasps",
            "contacts",
            "id",
            "point",
            "normal",
            "points",
            "normals",
        ]
    ),
    st.text(max_size=10),
)


def _paths(document: object, prefix: tuple = ()) -> list[tuple]:
    """Every path to a container in a JSON document."""
    out = [prefix]
    if isinstance(document, dict):
        for key, value in document.items():
            out += _paths(value, (*prefix, key))
    elif isinstance(document, list):
        for i, value in enumerate(document):
            out += _paths(value, (*prefix, i))
    return out


def _get(document: object, path: tuple) -> object:
    for part in path:
        document = document[part]  # type: ignore[index]
    return document


@st.composite
def grasp_documents(draw: st.DrawFn) -> object:
    """A valid grasp document, then 0-3 mutations: a key added, removed or retyped anywhere."""
    document: object = draw(
        st.sampled_from(
            [
                {"mu": 0.5, "cone": "exact", "contacts": OFF_RING},
                {
                    "mu": 0.4,
                    "model": "soft_finger",
                    "torsion_mu": 0.001,
                    "cone": "pyramid",
                    "grasps": [{"contacts": RING}],
                },
                {
                    "cone_edges": 6,
                    "torque_scale": 20.0,
                    "grasps": [{"id": "a", "contacts": RING}, {"contacts": RING[:2]}],
                },
            ]
        )
    )
    document = copy.deepcopy(document)
    for _ in range(draw(st.integers(0, 3))):
        paths = _paths(document)
        path = draw(st.sampled_from(paths))
        if not path:
            if draw(st.booleans()):
                document = draw(json_values)
            elif isinstance(document, dict):
                document[draw(keys)] = draw(json_values)
            continue
        parent = _get(document, path[:-1])
        action = draw(st.sampled_from(["retype", "add", "remove"]))
        if action == "retype":
            parent[path[-1]] = draw(json_values)
        elif action == "add" and isinstance(_get(document, path), dict):
            _get(document, path)[draw(keys)] = draw(json_values)
        elif action == "remove":
            del parent[path[-1]]
    return document


def dumps(document: object) -> str:
    return json.dumps(document, allow_nan=True)
