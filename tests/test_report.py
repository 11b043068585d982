"""analyze_grasp: the pipeline of the demo and `pingrasp analyze` as one library call, checked
against the functions it chains, run one by one, and against the command's JSON."""

from __future__ import annotations

import json

import numpy as np
import pytest

import pingrasp as pg
from pingrasp.cli import main


def test_the_report_is_the_pipeline_run_step_by_step():
    scene = pg.load_scene("box", free_object=True)
    grasp = scene.close_hand(mu=0.4)
    report = pg.analyze_grasp(scene, grasp)
    closure = pg.force_closure(grasp.contacts)
    epsilon = pg.ferrari_canny(grasp.contacts, object_radius=scene.object_radius)
    holding = pg.optimal_contact_forces(grasp.contacts, scene.gravity_wrench(grasp.q))
    assert report.closure.status == closure.status
    assert report.closure.margin == pytest.approx(closure.margin, abs=1e-12)
    assert report.epsilon.epsilon == pytest.approx(epsilon.epsilon, rel=1e-12)
    np.testing.assert_allclose(report.holding_forces, holding.forces, atol=1e-12)
    assert report.grasp_map_rank == np.linalg.matrix_rank(pg.grasp_map(grasp.contacts))
    assert report.mu == 0.4 and report.contact_model is pg.ContactModel.POINT_FRICTION
    # The forces hold the object still in Pinocchio's contact dynamics.
    assert report.dynamics is not None and report.dynamics.skipped is None
    assert report.dynamics.max_acceleration < 1e-8
    assert report.dynamics.max_force_difference < 1e-8
    # The labelled forces are the stacked ones, contact by contact.
    data = report.to_dict()
    stacked = np.concatenate([c["force"] for c in data["contact_forces"]])
    np.testing.assert_allclose(stacked, data["forces"])
    json.dumps(data)  # JSON-ready


def test_the_command_prints_the_reports_dict(capsys):
    assert main(["analyze", "--object", "box", "--mu", "0.4", "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    scene = pg.load_scene("box", free_object=True)
    report = pg.analyze_grasp(scene, scene.close_hand(mu=0.4), mu=0.4)
    # The same computation in the same process: equal to the last bit (JSON keeps every float).
    assert printed == json.loads(json.dumps(report.to_dict()))


def test_nothing_touching_is_reported_not_analysed_and_bad_input_refused():
    import pinocchio as pin

    far = pin.SE3(np.eye(3), np.array([0.0, 0.0, 2.0]))  # 2 m beyond the fingers
    scene = pg.load_scene("box", object_pose=far, free_object=True)
    empty = scene.close_hand()
    assert not empty.contacts
    report = pg.analyze_grasp(scene, empty, mu=0.7)
    assert not report.touches and report.status == "no contact" and report.closure is None
    data = report.to_dict()
    assert data["status"] == "no contact" and data["mu"] == 0.7 and not data["force_closure"]
    fixed = pg.load_scene("box")  # the object fixed in the world: no dynamics to check
    grasp = fixed.close_hand()
    skipped = pg.analyze_grasp(fixed, grasp).dynamics
    assert skipped is not None and skipped.skipped.startswith("the object is fixed")
    with pytest.raises(pg.InvalidTypeError, match="HandGrasp"):
        pg.analyze_grasp(scene, grasp.q)
    with pytest.raises(pg.InvalidTypeError, match="Scene"):
        pg.analyze_grasp("box", grasp)
    with pytest.raises(pg.InvalidFrictionError):
        pg.analyze_grasp(scene, grasp, mu=-1.0)
