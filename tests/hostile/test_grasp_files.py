"""Grasp files, hostile and mistyped: each is scored correctly or refused in one line, status 2.

The command runs in-process (``pingrasp.cli.main``); the JSON Schema is the authority, and the fast
one-pass check pingrasp runs first is tested against jsonschema on every generated document.
"""

from __future__ import annotations

import json
import os

import jsonschema
import pytest
from hypothesis import given, settings

import pingrasp as pg
from pingrasp import grasp_file
from pingrasp.cli import main

from .cli import assert_one_line_error, run
from .strategies import OFF_RING, RING, dumps, grasp_documents


def write(tmp_path, text: str):
    path = tmp_path / "grasps.json"
    path.write_text(text)
    return str(path)


# Each case: the file, and the words its error must contain. Before this suite, each of the first
# seven was scored silently with the key dropped (a ring with "mu " = 0 scored as force closure).
SILENT_BEFORE = [
    ({"mu ": 0.0, "contacts": RING}, "unknown key 'mu '; did you mean 'mu'?"),
    ({"torque-scale": 2.0, "contacts": RING}, "did you mean 'torque_scale'?"),
    ({"cone_edge": 6, "contacts": RING}, "did you mean 'cone_edges'?"),
    ({"modle": "frictionless", "contacts": RING}, "did you mean 'model'?"),
    ({"friction": 0.0, "contacts": RING}, "unknown key 'friction'"),
    ({"grasps": [{"mu": 0.1, "contacts": RING}]}, "'mu' is a file-level setting"),
    ({"contacts": [{**RING[0], "mu": 0.1}, *RING[1:]]}, "contacts[0]: unknown key 'mu'"),
    ({"grasps": [{"contacts": RING}], "contacts": RING}, "not both"),
    ({"mu": "0.5", "contacts": RING}, "mu: must be a number"),
    ({"mu": True, "contacts": RING}, "mu: must be a number"),
    ({"cone_edges": 10_000, "contacts": RING}, "cone_edges: must be <= 256"),
    ({"cone_edges": 2, "contacts": RING}, "cone_edges: must be >= 3"),
    ({"cone_edges": 8.5, "contacts": RING}, "cone_edges: must be an integer"),
    ({"torque_scale": 0, "contacts": RING}, "torque_scale: must be > 0"),
    ({"model": "glue", "contacts": RING}, "is not one of"),
    ({"contacts": [{"point": [0, 0, 1e7], "normal": [0, 0, 1]}]}, "farther than 1e+06 m"),
    (
        {"grasps": [{"contacts": RING}, {"contacts": [{"point": [0, 0, 0], "normal": [0, 0, 0]}]}]},
        "grasps[1].contacts[0].normal is the zero vector",
    ),
    ({"grasps": [{"contacts": RING, "id": [1]}]}, "grasps[0].id: must be a string or integer"),
    ([RING], "expected a JSON object"),
]


@pytest.mark.parametrize(("document", "message"), SILENT_BEFORE)
def test_mistakes_are_named(tmp_path, capsys, document, message):
    status, out, err = run(capsys, "score", write(tmp_path, json.dumps(document)))
    assert_one_line_error(status, err, message)
    assert out == ""


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('{"mu": NaN, "contacts": []}', "NaN is not a number JSON allows"),
        ('{"mu": Infinity, "contacts": []}', "Infinity is not a number"),
        ('{"mu": 1e400, "contacts": ' + json.dumps(RING) + "}", "mu must be a finite"),
        (
            '{"mu": 1' + "0" * 400 + ', "contacts": ' + json.dumps(RING) + "}",
            "too large for a float",
        ),
        ("[" * 100_000 + "]" * 100_000, "nested too deeply"),
        ('{"contacts": ' + "[" * 100_000 + "]" * 100_000 + "}", "nested too deeply"),
        ("\xff\xfe{", "malformed JSON"),
        ("", "malformed JSON"),
    ],
)
def test_hostile_json_is_refused(tmp_path, capsys, text, message):
    status, _, err = run(capsys, "score", write(tmp_path, text))
    assert_one_line_error(status, err, message)


def test_non_regular_and_huge_files_are_refused_before_reading(tmp_path, capsys, monkeypatch):
    assert_one_line_error(*run(capsys, "score", "/dev/zero")[::2], "not a regular file")
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)  # no writer: opening it would block forever
    assert_one_line_error(*run(capsys, "score", str(fifo))[::2], "not a regular file")
    assert_one_line_error(*run(capsys, "score", str(tmp_path))[::2], "is a directory")
    monkeypatch.setattr(grasp_file, "MAX_FILE_BYTES", 100)
    big = write(tmp_path, json.dumps({"contacts": RING}))
    assert_one_line_error(*run(capsys, "score", big)[::2], "larger than")


def test_json_errors_are_json_on_stdout(tmp_path, capsys):
    status, out, err = run(capsys, "score", write(tmp_path, '{"mu ": 1}'), "--json")
    assert_one_line_error(status, err, "unknown key")
    error = json.loads(out)
    assert error["exit_status"] == 2 and error["type"] == "GraspFileError"
    assert "unknown key 'mu '" in error["error"]


def test_ids_and_statuses_are_carried_to_the_output(tmp_path, capsys):
    document = {"grasps": [{"id": "ring", "contacts": OFF_RING}, {"id": 7, "contacts": RING[:2]}]}
    status, out, _ = run(capsys, "score", write(tmp_path, json.dumps(document)), "--json")
    assert status == 0
    rows = json.loads(out)
    assert [r["id"] for r in rows] == ["ring", 7]
    # Two point contacts cannot resist a torque about the line through them: G has rank 5.
    assert [r["status"] for r in rows] == ["force_closure", "degenerate"]


@settings(max_examples=300)
@given(document=grasp_documents())
def test_fast_check_agrees_with_the_schema(document):
    valid = jsonschema.Draft202012Validator(grasp_file.grasp_file_schema()).is_valid(document)
    fast = isinstance(document, dict) and grasp_file._conforms(document)
    assert fast == valid


@settings(max_examples=150)
@given(document=grasp_documents())
def test_any_document_is_scored_or_refused_in_one_line(tmp_path_factory, document):
    path = tmp_path_factory.mktemp("doc") / "grasps.json"
    path.write_text(dumps(document))
    import contextlib
    import io

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(["score", str(path), "--json"])
    if status == 0:
        rows = json.loads(out.getvalue())
        parsed = grasp_file.parse_grasp_document(document)
        assert len(rows) == len(parsed.points)
        # The file's settings were used, not defaults: re-score the first grasp by hand.
        first = pg.score_grasps(
            parsed.points[0][None],
            parsed.normals[0][None],
            mu=parsed.mu,
            contact_model=parsed.contact_model,
            cone=parsed.cone,
            cone_edges=parsed.cone_edges,
            torsion_mu=parsed.torsion_mu,
            epsilon=False,  # the verdict is what is compared
        )
        assert rows[0]["force_closure"] == bool(first.is_force_closure[0])
    else:
        assert_one_line_error(status, err.getvalue())
