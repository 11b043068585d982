"""Grasp files: JSON documents of contact points and normals, checked against a published schema.

A grasp file (read by ``pingrasp score``) is one JSON object::

    {
      "mu": 0.5,                      # friction coefficient [-]             (default 0.5)
      "model": "point_friction",      # frictionless | point_friction | soft_finger
      "torsion_mu": 0.0,              # soft-finger torsion coefficient [m]  (default 0)
      "cone": "exact",                # exact | pyramid  (default exact; pyramid if cone_edges is given)
      "cone_edges": 8,                # edges of each friction pyramid, 3-256 (cone pyramid; default 8)
      "torque_scale": 20.0,           # [1/m] for epsilon     (default: 1 / object_radius, or 1 / max |p|)
      "object_radius": 0.05,          # the object's bounding-sphere radius about its origin [m]
      "grasps": [                     # or, for one grasp, "contacts" at the top level
        {"id": "pinch-1", "contacts": [{"point": [x, y, z], "normal": [nx, ny, nz]}, ...]},
        ...
      ]
    }

Points [m] and unit inward normals are in the object frame; ``id`` (a string or an integer) is
optional and carried to the output (default: the grasp's index). The schema is
``pingrasp/grasp_file.schema.json`` (:data:`SCHEMA_PATH`), and every file is validated against it
before anything is computed: an unknown key (``"mu "``, ``"torque-scale"``, a ``mu`` inside one grasp)
is an error that names it and the nearest valid key, never silently ignored. Before parsing, a file
that is not a regular file (a FIFO, a device, a directory) or is larger than :data:`MAX_FILE_BYTES`
is refused; NaN, Infinity, numbers that overflow a float and nesting deeper than Python can parse are
refused too.
"""

from __future__ import annotations

import difflib
import itertools
import json
import os
from collections.abc import Iterable
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from ._files import read_regular_text
from ._validation import (
    as_unit_vectors,
    check_finite,
    check_friction,
    check_points,
    check_positive,
)
from .core.contact import ContactModel
from .errors import GraspFileError, InvalidInputError

__all__ = [
    "MAX_FILE_BYTES",
    "SCHEMA_PATH",
    "GraspFile",
    "grasp_document",
    "grasp_file_schema",
    "load_grasp_file",
    "parse_grasp_document",
]

#: The JSON Schema (draft 2020-12) of grasp files.
SCHEMA_PATH = Path(__file__).with_name("grasp_file.schema.json")

#: Largest grasp file read [bytes] (1 GiB: about 5 million 3-contact grasps).
MAX_FILE_BYTES = 1 << 30


@dataclass(frozen=True, eq=False)
class GraspFile:
    """A validated grasp file.

    Attributes:
        mu: friction coefficient [-].
        contact_model: the contact model of every contact.
        torsion_mu: torsional friction coefficient [m].
        cone: ``"exact"`` (the Coulomb cones) or ``"pyramid"``; a file that gives ``cone_edges``
            and no ``cone`` means pyramids (what it was scored with before the exact cones
            became the default).
        cone_edges: edges of each friction pyramid (``cone="pyramid"``), else None.
        torque_scale: the file's torque scale [1/m], or None (then the rule of
            :mod:`pingrasp.core.scaling`: 1 / ``object_radius`` if given, else 1 / max |p| per grasp).
        object_radius: the object's bounding-sphere radius about its origin [m], or None.
        ids: one id per grasp (the file's ``id``, or the grasp's index).
        points: per grasp, contact points of shape (n_i, 3) [m].
        normals: per grasp, unit inward normals of shape (n_i, 3) [-].
    """

    mu: float
    contact_model: ContactModel
    torsion_mu: float
    cone: str
    cone_edges: int | None
    torque_scale: float | None
    object_radius: float | None
    ids: list[str | int]
    points: list[np.ndarray]
    normals: list[np.ndarray]


@cache
def grasp_file_schema() -> dict:
    """The grasp-file JSON Schema, as a dict."""
    return json.loads(SCHEMA_PATH.read_text())


def _location(path: Iterable[object]) -> str:
    """``grasps[3].contacts[1].point`` from a JSON path (a deque of keys and indices)."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "top level"


def _valid_keys(error: Any) -> list[str]:
    return sorted(error.schema.get("properties", {}))


def _nearest(key: str, valid: list[str]) -> str | None:
    normal = key.strip().lower().replace("-", "_").replace(" ", "_")
    if normal in valid:
        return normal
    close = difflib.get_close_matches(normal, valid, n=1, cutoff=0.6)
    return close[0] if close else None


def _message(error: Any, schema: dict) -> str:
    """One line for a jsonschema error: where, what is wrong, and how to fix it."""
    where = _location(error.absolute_path)
    instance, validator = error.instance, error.validator
    if validator == "additionalProperties":
        valid = _valid_keys(error)
        unknown = sorted(set(instance) - set(valid))
        key = unknown[0]
        hint = ""
        nearest = _nearest(key, valid)
        if nearest is not None:
            hint = f"; did you mean {nearest!r}?"
        elif key in schema["properties"]:
            hint = f"; {key!r} is a file-level setting: give it once, at the top level"
        return f"{where}: unknown key {key!r}{hint} (valid keys: {', '.join(valid)})"
    if validator == "oneOf" and not error.absolute_path:
        both = "grasps" in instance and "contacts" in instance
        return "top level: give either 'grasps' (a list of grasps) or 'contacts' (one grasp), " + (
            "not both" if both else "and neither is there"
        )
    if validator == "required":
        return f"{where}: {error.message}"
    if validator == "type":
        expected = error.validator_value
        expected = " or ".join(expected) if isinstance(expected, list) else expected
        article = "an" if expected[0] in "aeiou" else "a"
        return f"{where}: must be {article} {expected}, got {json.dumps(instance)[:60]}"
    if validator in ("minItems", "maxItems") and error.schema.get(
        "minItems"
    ) == 3 == error.schema.get("maxItems"):
        return f"{where}: must be a list of 3 numbers, got {json.dumps(instance)[:60]}"
    if validator == "minItems":
        return f"{where}: must have at least {error.validator_value} item(s), got {len(instance)}"
    if validator == "maxItems":
        return f"{where}: must have at most {error.validator_value} items, got {len(instance)}"
    if validator == "enum":
        choices = ", ".join(map(str, error.validator_value))
        return f"{where}: {json.dumps(instance)[:60]} is not one of: {choices}"
    if validator in ("minimum", "maximum", "exclusiveMinimum"):
        word = {"minimum": ">=", "maximum": "<=", "exclusiveMinimum": ">"}[validator]
        what = error.schema.get("description", "").split(" (default")[0]
        return f"{where}: must be {word} {error.validator_value} ({what}), got {instance!r}"
    return f"{where}: {error.message}"


_TOP_KEYS = frozenset(
    (
        "mu",
        "model",
        "torsion_mu",
        "cone",
        "cone_edges",
        "torque_scale",
        "object_radius",
        "grasps",
        "contacts",
        "id",
    )
)
_GRASP_KEYS = frozenset(("contacts", "id"))
_CONTACT_KEYS = frozenset(("point", "normal"))
_MODELS = ("frictionless", "point_friction", "soft_finger")


_NUMBER_TYPES = (int, float)  # exactly: bool is not a number in JSON Schema


def _is_number(value: object) -> bool:
    return type(value) in _NUMBER_TYPES


def _is_vector(value: object) -> bool:
    return (
        type(value) is list
        and len(value) == 3
        and type(value[0]) in _NUMBER_TYPES
        and type(value[1]) in _NUMBER_TYPES
        and type(value[2]) in _NUMBER_TYPES
    )


def _conforms_contacts(contacts: object) -> bool:
    if type(contacts) is not list or not 1 <= len(contacts) <= 128:
        return False
    for contact in contacts:
        if type(contact) is not dict or contact.keys() != _CONTACT_KEYS:
            return False
        if not (_is_vector(contact["point"]) and _is_vector(contact["normal"])):
            return False
    return True


def _is_id(value: object) -> bool:
    return isinstance(value, str) or (isinstance(value, int) and not isinstance(value, bool))


def _conforms(document: dict) -> bool:
    """Whether a document follows the schema: the same rules as ``grasp_file.schema.json``, checked
    in one pass (jsonschema takes about 0.4 ms a grasp; the tests check that both agree)."""
    if not document.keys() <= _TOP_KEYS or ("grasps" in document) == ("contacts" in document):
        return False
    for key in ("mu", "torsion_mu"):
        if key in document and not (_is_number(document[key]) and document[key] >= 0):
            return False
    if "model" in document and document["model"] not in _MODELS:
        return False
    if "cone" in document and document["cone"] not in ("exact", "pyramid"):
        return False
    if "cone_edges" in document:
        edges = document["cone_edges"]
        # The range first: a 400-digit integer overflows float().
        if not (_is_number(edges) and 3 <= edges <= 256 and float(edges).is_integer()):
            return False
    for key in ("torque_scale", "object_radius"):
        if key in document and not (_is_number(document[key]) and document[key] > 0):
            return False
    if "id" in document and not _is_id(document["id"]):
        return False
    if "contacts" in document:
        return _conforms_contacts(document["contacts"])
    grasps = document["grasps"]
    if type(grasps) is not list or not grasps:
        return False
    for grasp in grasps:
        if type(grasp) is not dict or "contacts" not in grasp or not grasp.keys() <= _GRASP_KEYS:
            return False
        if "id" in grasp and not _is_id(grasp["id"]):
            return False
        if not _conforms_contacts(grasp["contacts"]):
            return False
    return True


def _reject_constant(name: str) -> float:
    raise ValueError(f"{name} is not a number JSON allows; give a finite number")


def _read_text(path: Path) -> str:
    return read_regular_text(path, MAX_FILE_BYTES, lambda reason: GraspFileError(str(path), reason))


def _unique_keys(pairs: list[tuple[str, object]]) -> dict:
    """A JSON object as a dict, refusing a key given twice (JSON keeps the last one silently:
    ``"mu": 0.5, "mu": 7.0`` scored at mu 7)."""
    document: dict = {}
    for key, value in pairs:
        if key in document:
            raise ValueError(f"key {key!r} is given twice in one object; keep one")
        document[key] = value
    return document


def load_grasp_file(path: str | os.PathLike) -> GraspFile:
    """Read and validate a grasp file (see the module docstring).

    Raises:
        GraspFileError: the file is missing, not a regular file, too large, not JSON, or does not
            follow the schema; the message says where and how to fix it.
        InvalidNormalError, InvalidInputError: a normal is not a unit vector, a point is absurd.
    """
    path = Path(path)
    text = _read_text(path)
    try:
        # Numbers parse natively: 1e400 becomes inf and a 400-digit integer stays an int; both are
        # refused when the numbers are converted below.
        document = json.loads(text, parse_constant=_reject_constant, object_pairs_hook=_unique_keys)
    except json.JSONDecodeError as exc:
        raise GraspFileError(
            str(path), f"malformed JSON ({exc.msg} at line {exc.lineno}, column {exc.colno})"
        ) from exc
    except ValueError as exc:
        raise GraspFileError(str(path), str(exc)) from exc
    except RecursionError as exc:
        raise GraspFileError(str(path), "is nested too deeply to be a grasp file") from exc
    return parse_grasp_document(document, str(path))


def parse_grasp_document(document: object, where: str = "grasp file") -> GraspFile:
    """Validate a decoded grasp document against the schema and convert it to arrays.

    Args:
        document: the decoded JSON.
        where: the file's name, for the messages.

    Raises:
        GraspFileError: the document does not follow the schema.
    """
    import jsonschema

    schema = grasp_file_schema()
    if not isinstance(document, dict):
        raise GraspFileError(where, "expected a JSON object at the top level")
    if not _conforms(document):
        # The schema is the authority: jsonschema says what is wrong, and where.
        validator = jsonschema.Draft202012Validator(schema)
        try:
            error = jsonschema.exceptions.best_match(validator.iter_errors(document))
        except RecursionError as exc:  # pragma: no cover - json.loads refuses such depth first
            raise GraspFileError(where, "is nested too deeply to be a grasp file") from exc
        if error is None:  # pragma: no cover - _conforms and the schema agree (tested)
            raise GraspFileError(where, "does not follow the grasp-file schema")
        raise GraspFileError(where, _message(error, schema))
    grasps = document["grasps"] if "grasps" in document else [document]
    counts = [len(grasp["contacts"]) for grasp in grasps]
    try:
        p = np.array([c["point"] for grasp in grasps for c in grasp["contacts"]], dtype=np.float64)
        n = np.array([c["normal"] for grasp in grasps for c in grasp["contacts"]], dtype=np.float64)
        for key in ("mu", "torsion_mu", "torque_scale", "object_radius", "cone_edges"):
            if key in document:
                float(document[key])
    except OverflowError as exc:
        raise GraspFileError(
            where, "a number is too large for a float (an integer of hundreds of digits?)"
        ) from exc
    try:
        try:
            check_points(p, (None, 3))
            n = as_unit_vectors(check_finite(n, "normal"), "normal")
        except InvalidInputError:  # say which contact of which grasp: check them one by one
            starts = np.cumsum([0, *counts])
            for i, j in itertools.product(range(len(grasps)), range(max(counts))):
                if j < counts[i]:
                    here = f"grasps[{i}]" if "grasps" in document else "contacts"
                    here = f"{here}.contacts[{j}]" if "grasps" in document else f"{here}[{j}]"
                    check_points(p[starts[i] + j], (3,), f"{here}.point")
                    as_unit_vectors(
                        check_finite(n[starts[i] + j], f"{here}.normal"), f"{here}.normal"
                    )
            raise  # pragma: no cover - one of them fails
        mu = check_friction(document.get("mu", 0.5), "mu")
        torsion_mu = check_friction(document.get("torsion_mu", 0.0), "torsion_mu")
        scale = document.get("torque_scale")
        scale = None if scale is None else check_positive(scale, "torque_scale", "[1/m]")
        radius = document.get("object_radius")
        radius = None if radius is None else check_positive(radius, "object_radius", "[m]")
    except InvalidInputError as exc:
        raise GraspFileError(where, str(exc)) from exc
    ids = [grasp.get("id", i) for i, grasp in enumerate(grasps)]
    # Ids name rows in every output (tables, plots, JSON): two grasps must not share one, and
    # 1 and "1" print alike, as does an explicit id equal to another grasp's default index.
    seen: dict[str, int] = {}
    for i, name in enumerate(ids):
        text = str(name)
        if text in seen:
            raise GraspFileError(
                where,
                f"grasps {seen[text]} and {i} have the same id {name!r} (ids print as text, "
                "and an unnamed grasp's id is its index); give each grasp its own",
            )
        seen[text] = i
    cone = document.get("cone", "pyramid" if "cone_edges" in document else "exact")
    if cone == "exact" and "cone_edges" in document:
        raise GraspFileError(
            where,
            '"cone_edges" sets the edges of friction pyramids, and "cone": "exact" has none: '
            'give "cone": "pyramid" with it, or drop "cone_edges"',
        )
    splits = np.cumsum(counts)[:-1]
    return GraspFile(
        mu=mu,
        contact_model=ContactModel.parse(document.get("model", "point_friction")),
        torsion_mu=torsion_mu,
        cone=cone,
        cone_edges=int(document.get("cone_edges", 8)) if cone == "pyramid" else None,
        torque_scale=scale,
        object_radius=radius,
        ids=ids,
        points=np.split(p, splits),
        normals=np.split(n, splits),
    )


def grasp_document(
    points: list[np.ndarray],
    normals: list[np.ndarray],
    *,
    mu: float,
    contact_model: ContactModel | str = ContactModel.POINT_FRICTION,
    cone: str = "exact",
    cone_edges: int | None = None,
    torque_scale: float | None = None,
    object_radius: float | None = None,
    ids: list[str | int] | None = None,
) -> dict:
    """A grasp document (the JSON a grasp file holds) for grasps given as points and normals.

    The inverse of :func:`parse_grasp_document`: ``parse_grasp_document(grasp_document(...))`` gives
    the same numbers back (JSON keeps floats exactly).
    """
    grasps = []
    for i, (p, n) in enumerate(zip(points, normals, strict=True)):
        grasp: dict = {
            "contacts": [
                {"point": a.tolist(), "normal": b.tolist()} for a, b in zip(p, n, strict=True)
            ]
        }
        if ids is not None:
            grasp["id"] = ids[i]
        grasps.append(grasp)
    document: dict = {
        "mu": float(mu),
        "model": ContactModel.parse(contact_model).value,
        "cone": cone,
    }
    if cone_edges is not None:
        document["cone_edges"] = int(cone_edges)
    if torque_scale is not None:
        document["torque_scale"] = float(torque_scale)
    if object_radius is not None:
        document["object_radius"] = float(object_radius)
    document["grasps"] = grasps
    return document
