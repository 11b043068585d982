"""The holding margin: the LP checked by a second solver (Clarabel, on the same problem written
here from the grasp map, the hand Jacobian and the push), by its own residuals, and by the
identities it must obey (a push twice as strong halves the margin; more torque never lowers it).
"""

from __future__ import annotations

import clarabel
import numpy as np
import pytest
import scipy.sparse as sp

import pingrasp as pg
from pingrasp.dynamics._engine import object_model


@pytest.fixture(scope="module")
def grasps():
    out = []
    for hand, obj in (("three_finger", "box"), ("parallel_jaw", "cylinder")):
        scene = pg.load_scene(obj, hand=hand, free_object=True)
        out.append((scene, scene.close_hand(mu=0.6)))
    return out


def clarabel_margin(scene, grasp, direction, tau, settings, edges=8) -> float:
    state = scene.at(grasp.q)
    found = state.contacts(mu=settings.mu, tol=2e-3, on_penetration="report")
    contacts = [
        pg.Contact(c.oMc, pg.ContactModel.POINT_FRICTION, settings.mu) for c in found.contacts
    ]
    n = len(contacts)
    G = pg.grasp_map(contacts)
    _, _, mass = object_model(scene, settings.object_mass)
    J = state.hand_jacobian(found)[:, : len(tau)]
    push = state.wMo.rotation.T @ (mass * settings.push * np.asarray(direction, float))
    w = np.concatenate([push, np.cross(scene.object_inertia.lever, push)])
    size = 3 * n + 1
    rows, b, cones = [np.column_stack([G, w])], [np.zeros(6)], [clarabel.ZeroConeT(6)]
    facet = settings.mu * np.cos(np.pi / edges)
    inequalities = []
    for i in range(n):  # f_t . (cos a, sin a) <= mu cos(pi/k) f_z, and f_z >= 0
        for a in 2 * np.pi * (np.arange(edges) + 0.5) / edges:
            row = np.zeros(size)
            row[3 * i : 3 * i + 3] = [np.cos(a), np.sin(a), -facet]
            inequalities.append((row, 0.0))
        row = np.zeros(size)
        row[3 * i + 2] = -1.0
        inequalities.append((row, 0.0))
    for j in range(len(tau)):
        for sign in (1.0, -1.0):
            row = np.zeros(size)
            row[: 3 * n] = sign * J[:, j]
            inequalities.append((row, tau[j]))
    for sign, bound in ((-1.0, 0.0), (1.0, 1000.0)):
        row = np.zeros(size)
        row[-1] = sign
        inequalities.append((row, bound))
    rows.append(np.array([r for r, _ in inequalities]))
    b.append(np.array([v for _, v in inequalities]))
    cones.append(clarabel.NonnegativeConeT(len(inequalities)))
    settings_ = clarabel.DefaultSettings()
    settings_.verbose = False
    cost = np.zeros(size)
    cost[-1] = -1.0
    solver = clarabel.DefaultSolver(
        sp.csc_matrix((size, size)),
        cost,
        sp.csc_matrix(np.vstack(rows)),
        np.concatenate(b),
        cones,
        settings_,
    )
    solution = solver.solve()
    assert str(solution.status) == "Solved"
    return float(solution.x[-1])


def test_the_margin_is_the_lp_optimum_by_a_second_solver(grasps):
    settings = pg.HoldSettings()
    for scene, grasp in grasps:
        result = pg.hold_margin(scene, grasp)
        assert result.contacts == len(result.forces)
        for k, direction in enumerate(result.directions):
            other = clarabel_margin(scene, grasp, direction, result.torque_limits, settings)
            assert result.per_direction[k] == pytest.approx(other, rel=1e-6, abs=1e-7)
        assert result.margin == result.per_direction.min()
        assert result.limiting == pg.dynamics.hold.PUSH_NAMES[int(result.per_direction.argmin())]


def test_the_limiting_forces_balance_the_push_inside_the_pyramids_and_torques(grasps):
    settings = pg.HoldSettings()
    for scene, grasp in grasps:
        result = pg.hold_margin(scene, grasp)
        f = result.forces
        assert np.all(f[:, 2] >= -1e-9)
        assert np.all(np.linalg.norm(f[:, :2], axis=1) <= settings.mu * f[:, 2] + 1e-7)  # cones
        state = scene.at(grasp.q)
        found = state.contacts(mu=settings.mu, tol=2e-3, on_penetration="report")
        J = state.hand_jacobian(found)[:, : len(result.torque_limits)]
        assert np.all(np.abs(J.T @ f.ravel()) <= result.torque_limits + 1e-6)
        contacts = [pg.Contact(c.oMc, "point_friction", settings.mu) for c in found.contacts]
        k = int(result.per_direction.argmin())
        _, _, mass = object_model(scene, settings.object_mass)
        push = state.wMo.rotation.T @ (mass * settings.push * result.directions[k])
        w = np.concatenate([push, np.cross(scene.object_inertia.lever, push)])
        balance = pg.grasp_map(contacts) @ f.ravel() + result.margin * w
        np.testing.assert_allclose(balance, 0.0, atol=1e-7)


def test_margin_identities(grasps):
    for scene, grasp in grasps:
        base = pg.hold_margin(scene, grasp)
        stronger = pg.hold_margin(scene, grasp, settings=pg.HoldSettings(push=20.0))
        np.testing.assert_allclose(stronger.per_direction, base.per_direction / 2, rtol=1e-6)
        more = pg.hold_margin(scene, grasp, torque_limits=2 * base.torque_limits)
        assert np.all(more.per_direction >= base.per_direction - 1e-9)
        assert np.all(more.per_direction <= 2 * base.per_direction + 1e-6)
        none = pg.hold_margin(scene, grasp, torque_limits=0 * base.torque_limits)
        assert none.margin == pytest.approx(0.0, abs=1e-9)  # no torque, no force: nothing held
        one = pg.hold_margin(scene, grasp, directions=[[0.0, 0.0, -3.0]])
        assert one.per_direction[0] == pytest.approx(base.per_direction[4], rel=1e-6)


def test_hold_margin_refuses_bad_input(grasps):
    scene, grasp = grasps[0]
    with pytest.raises(pg.InvalidInputError, match="torque_limits"):
        pg.hold_margin(scene, grasp, torque_limits="infinite")
    with pytest.raises(pg.InvalidInputError, match="non-zero"):
        pg.hold_margin(scene, grasp, directions=[[0.0, 0.0, 0.0]])
    with pytest.raises(pg.InvalidInputError, match=">= 0"):
        pg.hold_margin(scene, grasp, torque_limits=-np.ones(scene.model.nv - 6))
    with pytest.raises(pg.InvalidInputError, match="free object"):
        fixed = pg.load_scene("box")
        pg.hold_margin(fixed, fixed.close_hand())
    with pytest.raises(pg.PingraspError):
        pg.hold_margin(scene, grasp, deflection=float("nan"))
