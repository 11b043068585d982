"""Data outputs (DataFrame, CSV) and pictures (GWS slices, batch plots), checked by their content."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pinocchio as pin
import pytest
from PIL import Image
from scipy.spatial import ConvexHull

import pingrasp as pg
from pingrasp.grasp_file import grasp_document
from pingrasp.viz import plots

from .grasps import random_batch, tilted_tripod
from .test_cli import pingrasp


def batch(num: int = 40, seed: int = 3):
    return random_batch(num, 4, seed)


def test_to_dataframe_holds_the_scores_by_id():
    points, normals = batch()
    scores = pg.score_grasps(points, normals, mu=0.5)
    ids = [f"g{i}" for i in range(len(points))]
    frame = scores.to_dataframe(ids)
    assert list(frame.index) == ids and frame.index.name == "id"
    np.testing.assert_array_equal(frame["force_closure"].to_numpy(), scores.is_force_closure)
    np.testing.assert_array_equal(frame["epsilon"].to_numpy(), scores.epsilon)
    np.testing.assert_array_equal(frame["torque_scale"].to_numpy(), scores.torque_scale)
    assert list(frame["status"]) == [str(s) for s in scores.status]
    with pytest.raises(pg.ShapeError):
        scores.to_dataframe(ids[:3])


def test_score_csv_and_plot_from_the_command(tmp_path):
    points, normals = batch(30, 4)
    ids = [f"grasp-{i}" for i in range(30)]
    document = grasp_document(list(points), list(normals), mu=0.5, ids=ids)
    path = tmp_path / "grasps.json"
    path.write_text(json.dumps(document))
    result = pingrasp(
        "score", str(path), "--json", "--csv", "out.csv", "--plot", "out.png", cwd=tmp_path
    )
    assert result.returncode == 0, result.stderr
    scores = json.loads(result.stdout)
    rows = list(csv.DictReader(io.StringIO((tmp_path / "out.csv").read_text())))
    assert [r["id"] for r in rows] == ids
    for row, score in zip(rows, scores, strict=True):
        assert row["force_closure"] == str(score["force_closure"])
        assert row["status"] == score["status"]
        assert float(row["epsilon"]) == score["epsilon"]
        assert float(row["torque_scale"]) == score["torque_scale"]
        assert row["why"] == score["why"] == pg.analysis.batch.STATUS_REASONS[score["status"]]
    image = np.asarray(Image.open(tmp_path / "out.png").convert("RGB"))
    assert image.shape[0] > 200 and image.shape[1] > 400
    blue = (image[..., 2] > 150) & (image[..., 0] < 100)  # the histogram's bars (tab:blue)
    green = (image[..., 1] > 120) & (image[..., 0] < 100) & (image[..., 2] < 100)  # status bars
    assert blue.mean() > 0.002 and green.mean() > 0.002


@pytest.mark.parametrize("cone", ["pyramid", "exact"])
def test_wrench_space_slices_contain_the_epsilon_ball_and_lie_in_the_hull(cone):
    contacts = tilted_tripod(0.3, 0.6)
    space = plots.wrench_space_slices(contacts, cone=cone)
    forces, torques, epsilon = space.forces, space.torques, space.epsilon
    assert space.sliced and epsilon > 0
    quality = pg.ferrari_canny(contacts, cone=cone)
    assert space.torque_scale == quality.torque_scale and epsilon == quality.epsilon
    # The exact cones are drawn with inscribed 16-edge pyramids, whose ball is the smaller one.
    edges = 8 if cone == "pyramid" else plots.DRAWN_EDGES
    W = pg.primitive_wrenches(contacts, cone_edges=edges)
    W[3:] *= quality.torque_scale
    equations = ConvexHull(W.T).equations
    ball = -equations[:, -1].max()  # the drawn hull's epsilon, by qhull
    if cone == "pyramid":
        assert ball == pytest.approx(epsilon, rel=1e-9)
    else:  # the exact set lies between the inscribed and the circumscribed pyramids
        outer = pg.primitive_wrenches(contacts, cone_edges=edges, outer=True)
        outer[3:] *= quality.torque_scale
        assert ball - 1e-12 <= epsilon <= -ConvexHull(outer.T).equations[:, -1].max() + 1e-12
    zeros = np.zeros_like(forces)
    for vertices, full in (
        (forces, np.hstack([forces, zeros])),
        (torques, np.hstack([np.zeros_like(torques), torques])),
    ):
        # Every vertex of the slice is a point of the 6-D hull (on its boundary) ...
        slack = full @ equations[:, :-1].T + equations[:, -1]
        assert slack.max() <= 1e-9 and np.abs(slack.max(axis=1)).max() <= 1e-9
        # ... and the slice contains the 3-D ball of the drawn hull's epsilon.
        inner = -ConvexHull(vertices).equations[:, -1]
        assert inner.min() >= ball - 1e-9
    figure = plots.plot_wrench_space(contacts)
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    image = np.asarray(Image.open(buffer).convert("RGB"))
    red = (image[..., 0] > 170) & (image[..., 1] < 110) & (image[..., 2] < 120)  # the epsilon ball
    assert red.mean() > 0.0005
    # Not force closure: projections, said so.
    flat = plots.wrench_space_slices(contacts[:2])
    assert flat.sliced is False and flat.epsilon == 0.0
    with pytest.raises(pg.InvalidTypeError):
        plots.plot_scores("not scores")


def test_plot_grasp_draws_cones_and_forces():
    contacts = tilted_tripod(0.3, 0.6)
    hold = pg.optimal_contact_forces(contacts, [0, 0, -3.0, 0, 0, 0])
    figure = plots.plot_grasp(contacts, hold.forces)
    ax = figure.axes[0]
    assert len(ax.lines) == 3 * 8  # every pyramid edge, from its contact into the object
    for line, contact in zip(ax.lines[::8], contacts, strict=True):
        xs, ys, zs = line.get_data_3d()
        np.testing.assert_allclose([xs[0], ys[0], zs[0]], contact.point)
        inward = np.array([xs[1] - xs[0], ys[1] - ys[0], zs[1] - zs[0]])
        assert inward @ contact.normal > 0  # the cone opens into the object, as the forces
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    image = np.asarray(Image.open(buffer).convert("RGB")).astype(int)
    magenta = (image[..., 0] > 180) & (image[..., 1] < 90) & (image[..., 2] > 180)
    teal = (
        (image[..., 0] < 60)
        & (image[..., 1] > 90)
        & (image[..., 2] > 90)
        & (np.abs(image[..., 1] - image[..., 2]) < 40)
    )
    assert magenta.sum() > 20 and teal.sum() > 50


def test_every_picture_of_a_grasp_shows_the_epsilon_the_command_line_reports():
    from pingrasp.viz.viewer import _draw_wrench_inset

    from .test_viewer import Node

    scene = pg.load_scene("cylinder")
    report = pg.analyze_grasp(scene, scene.close_hand())
    epsilon = report.epsilon.epsilon
    contacts = report.grasp.contacts
    radius = scene.object_radius
    figure = plots.plot_wrench_space(contacts, object_radius=radius)
    assert f"epsilon = {epsilon:.4f} N" in figure._suptitle.get_text()
    assert "1 / object radius" in figure._suptitle.get_text()
    inset = _draw_wrench_inset(Node(), contacts, pin.SE3.Identity(), radius, radius)
    assert f"epsilon = {epsilon:.4g} N" in inset.caption
    # Without the object, the plot falls back to the grasp's own scale, and says so.
    alone = plots.plot_wrench_space(contacts)
    assert "pass object_radius=" in alone._suptitle.get_text()
    # A batch plot names the scale its epsilons were measured at.
    points = np.array([[c.point for c in contacts]])
    normals = np.array([[c.normal for c in contacts]])
    scores = pg.score_grasps(points, normals, mu=0.5, object_radius=radius)
    assert scores.epsilon[0] == pytest.approx(epsilon, rel=1e-9)
    label = plots.plot_scores(scores).axes[0].get_xlabel()
    assert f"torque scale {1 / radius:.3g} 1/m" in label
