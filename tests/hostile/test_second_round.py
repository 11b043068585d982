"""The second hostile round's families that this version fixes: friction coefficients beyond any
physical one, seeds that are not seeds, report counts that drop grasps, keys and ids given twice.

Each case asserts the exact error class (or the CLI's one line, status 2) and, where files are
involved, that no file changed (hashes before and after).
"""

from __future__ import annotations

import json
import os
import re

import numpy as np
import pytest

import pingrasp as pg
from pingrasp import grasp_file

from .cli import assert_one_line_error, digest, run
from .strategies import RING

RING_POINTS = np.array([c["point"] for c in RING], dtype=float)
RING_NORMALS = np.array([c["normal"] for c in RING], dtype=float)


@pytest.mark.parametrize("mu", [1e300, 101.0, np.inf])
def test_friction_beyond_any_physical_coefficient_is_refused_everywhere(mu):
    # mu = 1e300 used to crash closure, scoring and planning with "Eigenvalues did not converge".
    with pytest.raises(pg.InvalidFrictionError, match="from 0 to 100"):
        pg.Contact.from_point_normal(RING_POINTS[0], RING_NORMALS[0], "point_friction", mu)
    with pytest.raises(pg.InvalidFrictionError):
        pg.score_grasps(RING_POINTS[None], RING_NORMALS[None], mu=mu)
    with pytest.raises(pg.InvalidFrictionError):
        pg.score_grasps(np.stack([RING_POINTS] * 2), np.stack([RING_NORMALS] * 2), mu=[0.5, mu])
    with pytest.raises(pg.InvalidFrictionError):
        pg.friction_cone_edges("point_friction", mu)
    with pytest.raises(pg.InvalidFrictionError):
        pg.plan_grasps("sphere", n_samples=1, mu=mu)


def test_a_hundred_is_still_a_friction_coefficient():
    contacts = [
        pg.Contact.from_point_normal(p, n, "point_friction", 100.0)
        for p, n in zip(RING_POINTS, RING_NORMALS, strict=True)
    ]
    assert pg.force_closure(contacts).status in ("force_closure", "not_force_closure", "boundary")


@pytest.mark.parametrize("seed", [-1, 0.5, float("nan"), True, 2**64, "3"])
def test_seeds_are_integers_from_zero(seed):
    with pytest.raises(pg.PingraspError, match="seed"):
        pg.plan_grasps("sphere", n_samples=1, seed=seed)
    with pytest.raises(pg.PingraspError, match="seed"):
        pg.surface_samples("sphere", 4, seed=seed)


def test_a_zero_d_integer_array_is_a_seed():
    a = pg.surface_samples("sphere", 4, seed=np.array(3))
    b = pg.surface_samples("sphere", 4, seed=3)
    np.testing.assert_array_equal(a[0], b[0])


def test_plan_refuses_a_negative_seed_in_one_line(capsys, tmp_path):
    out = tmp_path / "plan.json"
    status, _, err = run(
        capsys, "plan", "--object", "sphere", "-n", "2", "--seed", "-1", "--out", str(out)
    )
    assert_one_line_error(status, err, "seed")
    assert not out.exists()


@pytest.mark.parametrize("top", ["0", "-1", "100000"])
def test_plan_top_must_keep_grasps(capsys, tmp_path, top):
    # --top 0 reported grasps and wrote no file; --top -1 dropped the last grasp.
    out = tmp_path / "plan.json"
    out.write_text("keep me\n")
    before = digest(out)
    status, _, err = run(
        capsys, "plan", "--object", "sphere", "-n", "2", "--top", top, "--out", str(out)
    )
    assert_one_line_error(status, err, "--top")
    assert digest(out) == before


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('{"mu": 0.5, "mu": 7.0, "contacts": %s}', "key 'mu' is given twice"),
        ('{"contacts": [{"point": [0, 0, 1], "point": [0, 0, 2], "normal": [0, 0, -1]}]}', "twice"),
    ],
)
def test_a_key_given_twice_is_refused(capsys, tmp_path, text, message):
    # JSON keeps the last of two equal keys: "mu": 0.5, "mu": 7.0 was scored at mu 7.
    path = tmp_path / "grasps.json"
    path.write_text(text.replace("%s", json.dumps(RING)) if "%s" in text else text)
    before = digest(path)
    status, _, err = run(capsys, "score", str(path))
    assert_one_line_error(status, err, message)
    with pytest.raises(pg.GraspFileError, match="twice"):
        grasp_file.load_grasp_file(path)
    assert digest(path) == before


@pytest.mark.parametrize(
    "ids",
    [("a", "a"), (1, "1"), (None, 0), (7, 7)],
    ids=["same-string", "int-and-string", "explicit-equals-default", "same-int"],
)
def test_grasp_ids_that_collide_are_refused(capsys, tmp_path, ids):
    grasps = []
    for name in ids:
        grasp = {"contacts": RING}
        if name is not None:
            grasp["id"] = name
        grasps.append(grasp)
    # (None, 0): the first grasp's default id is its index 0, which the second names explicitly.
    path = tmp_path / "grasps.json"
    path.write_text(json.dumps({"mu": 0.5, "grasps": grasps}))
    csv = tmp_path / "scores.csv"
    status, _, err = run(capsys, "score", str(path), "--csv", str(csv))
    assert_one_line_error(status, err, "the same id")
    assert not csv.exists()
    with pytest.raises(pg.GraspFileError, match="the same id"):
        grasp_file.load_grasp_file(path)


def test_a_misspelt_option_is_named_not_dropped():
    # score_grasps(epsillon=...) was a plain TypeError from a private function.
    with pytest.raises(pg.UnknownOptionError, match="did you mean 'epsilon'"):
        pg.score_grasps(RING_POINTS[None], RING_NORMALS[None], mu=0.5, epsillon=True)
    with pytest.raises(TypeError, match="did you mean 'solver'"):
        pg.batch_optimal_contact_forces(
            RING_POINTS[None], RING_NORMALS[None], [0, 0, 1, 0, 0, 0], mu=0.5, solvr="kernel"
        )


def test_closing_no_finger_or_at_no_distance_is_refused():
    scene = pg.load_scene("box")
    with pytest.raises(pg.InvalidInputError, match="fingers is empty"):
        scene.close_hand(fingers=[])
    for tol in (1e-300, 1.0):
        with pytest.raises(pg.InvalidInputError, match="tol must be from"):
            scene.close_hand(tol=tol)


def test_scale_is_applied_to_meshes_or_refused(capsys):
    # scale= used to be ignored for URDF primitives: the same radius at scale 1000.
    with pytest.raises(pg.ModelError, match="is a primitive"):
        pg.load_scene("box", scale=1000)
    status, _, err = run(capsys, "analyze", "--object", "box", "--scale", "1000", "--json")
    assert_one_line_error(status, err, "is a primitive")
    bottle = pg.load_scene("bottle", scale=0.5)  # a mesh: applied
    assert bottle.object_radius == pytest.approx(0.5 * pg.load_scene("bottle").object_radius)


def test_a_cone_edge_count_of_hundreds_of_digits_is_refused(tmp_path):
    # It raised OverflowError converting to float before the range check.
    path = tmp_path / "grasps.json"
    path.write_text('{"cone_edges": ' + "9" * 400 + ', "contacts": ' + json.dumps(RING) + "}")
    with pytest.raises(pg.GraspFileError, match="256"):
        grasp_file.load_grasp_file(path)


@pytest.mark.parametrize(
    ("pose", "message"),
    [
        (["0", "0", "0", "1e300", "0", "0"], "within +-4 pi rad"),
        (["0", "0", "1e9", "0", "0", "0"], "within 1000 m"),
        (["0", "0", "0", "nan", "0", "0"], "six finite numbers"),
    ],
)
def test_absurd_poses_are_refused_before_any_work(capsys, pose, message):
    status, _, err = run(capsys, "analyze", "--object", "box", "--json", "--pose", *pose)
    assert_one_line_error(status, err, message)


def test_a_path_with_a_nul_byte_is_one_line(capsys):
    status, _, err = run(capsys, "score", "a\0b.json")
    assert_one_line_error(status, err, "NUL byte")


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"object_mass": 1e300}, "object_mass must be at most 1000 kg"),
        ({"push_duration": 1000.0}, "must be at most 600 s"),
        ({"dt": 1e-9}, "more than 1,000,000"),
    ],
)
def test_hold_simulation_refuses_numbers_beyond_physics(options, message):
    # Each used to end in scipy's "array must not contain infs or NaNs".
    with pytest.raises(pg.InvalidInputError, match=message):
        pg.HoldSettings(**options)


def obj_file(path, vertices, faces):
    lines = [f"v {x} {y} {z}" for x, y, z in vertices] + [f"f {a} {b} {c}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")
    return path


TET_VERTICES = [(0, 0, 0), (0.05, 0, 0), (0, 0.05, 0), (0, 0, 0.05)]
TET_FACES = [(1, 3, 2), (1, 2, 4), (2, 3, 4), (1, 4, 3)]


@pytest.mark.parametrize(
    ("vertices", "faces", "scale", "message"),
    [
        ([("nan", 0, 0), *TET_VERTICES[1:]], TET_FACES, 1.0, "NaN or infinite"),
        (TET_VERTICES[:3], [(1, 2, 3)], 1.0, "a solid needs at least 4"),
        (TET_VERTICES, [*TET_FACES, (1, 2, 4)], 1.0, "repeats 1 of its 5 triangles"),
        (TET_VERTICES, TET_FACES, 1e300, "outside 1e-06 to 10000 m"),
        (TET_VERTICES, TET_FACES, 1e-8, "outside 1e-06 to 10000 m"),
    ],
    ids=["nan-vertex", "one-triangle", "duplicate-face", "scale-1e300", "a-nanometre"],
)
def test_impossible_meshes_are_refused_with_the_reason(tmp_path, vertices, faces, scale, message):
    path = obj_file(tmp_path / "thing.obj", vertices, faces)
    with pytest.raises(pg.ModelError, match=message):
        pg.load_scene(path, scale=scale)


def test_meshes_beyond_the_triangle_limit_are_refused(tmp_path, monkeypatch):
    from pingrasp.scene import _objects

    monkeypatch.setattr(_objects, "MAX_TRIANGLES", 3)
    path = obj_file(tmp_path / "thing.obj", TET_VERTICES, TET_FACES)
    with pytest.raises(pg.ModelError, match="has 4 triangles, more than 3: simplify it"):
        pg.load_scene(path)


def hand_urdf(joint: str, axis: str = "0 0 1") -> str:
    return f"""<robot name="h">
  <link name="palm"><collision><geometry><box size="0.04 0.04 0.01"/></geometry></collision>
    <inertial><mass value="0.1"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tip"><collision><geometry><sphere radius="0.005"/></geometry></collision>
    <inertial><mass value="0.01"/><inertia ixx="1e-7" iyy="1e-7" izz="1e-7" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j" type="{joint}"><parent link="palm"/><child link="tip"/>
    <origin xyz="0 0 0.05"/><axis xyz="{axis}"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"""


@pytest.mark.parametrize(
    ("joint", "axis", "message"),
    [
        ("floating", "0 0 1", "degrees of freedom"),
        ("planar", "0 0 1", "degrees of freedom"),
        ("revolute", "0 0 0", "zero axis"),
    ],
)
def test_hands_with_joints_a_finger_cannot_have_are_refused(tmp_path, joint, axis, message):
    path = tmp_path / "hand.urdf"
    path.write_text(hand_urdf(joint, axis))
    with pytest.raises(pg.ModelError, match=message):
        pg.load_hand(path)


def test_hand_descriptions_are_read_as_files_are(tmp_path):
    path = tmp_path / "hand.urdf"
    path.write_text(hand_urdf("revolute"))
    assert pg.load_hand(path).finger_names  # the one finger is found from the tree
    fifo = tmp_path / "description.json"
    os.mkfifo(fifo)  # reading it would block forever
    with pytest.raises(pg.ModelError, match="FIFO"):
        pg.load_hand(path, fifo)
    with pytest.raises(pg.ModelError, match="not a regular file"):
        pg.load_hand(path, "/dev/zero")
    empty = tmp_path / "empty.json"
    empty.write_text('{"fingers": {}}')
    with pytest.raises(pg.ModelError, match="'fingers' is empty"):
        pg.load_hand(path, empty)


def test_masked_arrays_are_refused_not_unmasked():
    masked = np.ma.masked_array(RING_POINTS[None], mask=np.ones((1, 3, 3), dtype=bool))
    with pytest.raises(pg.InvalidTypeError, match="masked array"):
        pg.score_grasps(masked, RING_NORMALS[None], mu=0.5)
    with pytest.raises(pg.InvalidTypeError, match="masked array"):
        pg.Contact.from_point_normal(masked[0, 0], RING_NORMALS[0], "point_friction", 0.5)


@pytest.mark.parametrize("scale", [1e-300, 1e-100, 1e-3, 20.0, 1e3, 1e100])
def test_gws_volume_scales_as_the_cube_of_the_torque_scale(scale):
    # Scaling the 3 torque rows by s multiplies the 6-D volume by s^3 (exactly, not to 1e-300:
    # at torque_scale 1e-300 it returned 0.0 for a full-dimensional hull).
    contacts = [
        pg.Contact.from_point_normal(p, n, "point_friction", 0.5)
        for p, n in zip(RING_POINTS + np.array([0, 0, 0.01]), RING_NORMALS, strict=True)
    ]
    reference = pg.gws_volume(contacts, torque_scale=1.0)
    assert reference > 0
    expected = reference * scale**3
    if 0.0 < expected < np.inf:
        assert pg.gws_volume(contacts, torque_scale=scale) == pytest.approx(expected, rel=1e-9)
    else:
        with pytest.raises(pg.InvalidInputError, match="beyond the range of a float"):
            pg.gws_volume(contacts, torque_scale=scale)


@pytest.mark.subprocess
def test_score_workers_die_with_a_killed_parent(tmp_path):
    # The pool's workers watch their parent (pingrasp._processes): SIGKILL of the command leaves
    # no worker computing on.
    import signal
    import subprocess
    import sys
    import time

    import psutil

    rng = np.random.default_rng(0)
    grasps = []
    for _ in range(4000):
        p = rng.normal(size=(4, 3))
        p *= 0.05 / np.linalg.norm(p, axis=1, keepdims=True)
        n = -p / 0.05 + 0.3 * rng.normal(size=(4, 3))
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        contacts = [{"point": a.tolist(), "normal": b.tolist()} for a, b in zip(p, n, strict=True)]
        grasps.append({"contacts": contacts})
    path = tmp_path / "many.json"
    path.write_text(json.dumps({"mu": 0.5, "grasps": grasps}))
    process = subprocess.Popen(
        [sys.executable, "-m", "pingrasp.cli", "score", str(path), "--workers", "2"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    workers: list[psutil.Process] = []
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and process.poll() is None:
        workers = psutil.Process(process.pid).children(recursive=True)
        if len(workers) >= 2:
            break
        time.sleep(0.1)
    try:
        assert len(workers) >= 2, "the pool started its workers"
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=10)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            alive = [w for w in workers if w.is_running() and w.status() != psutil.STATUS_ZOMBIE]
            if not alive:
                break
            time.sleep(0.1)
        assert not alive, [w.pid for w in alive]
    finally:
        for worker in workers:
            if worker.is_running():
                worker.kill()


CHILD = """
import sys, time
from pingrasp._processes import die_with_parent
if sys.argv[1] == "watch":
    die_with_parent()
print("ready", flush=True)
time.sleep(60)  # a long task: a hold simulation of the Allegro takes about that
"""

PARENT = """
import subprocess, sys, time
child = subprocess.Popen([sys.executable, "-c", sys.argv[1], sys.argv[2]], stdout=subprocess.PIPE)
child.stdout.readline()
print(child.pid, flush=True)
time.sleep(60)
"""


@pytest.mark.subprocess
@pytest.mark.parametrize("watch", [True, False])
def test_a_watching_child_dies_with_its_killed_parent(watch):
    # The control (watch=False) shows the test can fail: an unwatched child in a long task
    # outlives its parent's SIGKILL.
    import signal
    import subprocess
    import sys
    import time

    import psutil

    parent = subprocess.Popen(
        [sys.executable, "-c", PARENT, CHILD, "watch" if watch else "plain"],
        stdout=subprocess.PIPE,
        text=True,
    )
    child = psutil.Process(int(parent.stdout.readline()))
    try:
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=10)
        deadline = time.monotonic() + 3
        while time.monotonic() < deadline and child.is_running():
            if child.status() == psutil.STATUS_ZOMBIE:
                break
            time.sleep(0.05)
        gone = not child.is_running() or child.status() == psutil.STATUS_ZOMBIE
        assert gone is watch
    finally:
        if child.is_running():
            child.kill()
        parent.stdout.close()


def test_a_link_with_two_parents_is_refused(tmp_path):
    # urdfdom kept one parent without a word, and finger discovery raised IndexError.
    text = hand_urdf("revolute").replace(
        "</robot>",
        '<joint name="k" type="revolute"><parent link="palm"/><child link="tip"/>'
        '<axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        "</robot>",
    )
    path = tmp_path / "hand.urdf"
    path.write_text(text)
    with pytest.raises(pg.ModelError, match="'tip' is the child of 2 joints"):
        pg.load_hand(path)


@pytest.mark.parametrize(
    ("geometry", "inertia", "message"),
    [
        ('<box size="1e-9 1e-9 1e-9"/>', (1e-20, 1e-20, 1e-20), "outside 1e-06 to 10000 m"),
        ('<box size="0.05 0.05 0.05"/>', (1.0, 1.0, 1.0), "needs mass farther out"),
    ],
    ids=["a-nanometre-box", "placeholder-inertia"],
)
def test_objects_the_geometry_cannot_be_are_refused(tmp_path, geometry, inertia, message):
    from .test_models import urdf

    path = tmp_path / "thing.urdf"
    path.write_text(urdf("0.1", inertia, geometry))
    with pytest.raises(pg.ModelError, match=message):
        pg.load_scene(path)


def test_a_mesh_whose_parts_overlap_is_refused(tmp_path):
    # Two copies of a tetrahedron, the second shifted by a quarter of its size: closed, no repeated
    # triangle, but the divergence theorem counts their common volume twice.
    shifted = [(x + 0.0125, y, z) for x, y, z in TET_VERTICES]
    faces = [*TET_FACES, *[(a + 4, b + 4, c + 4) for a, b, c in TET_FACES]]
    path = obj_file(tmp_path / "two.obj", [*TET_VERTICES, *shifted], faces)
    with pytest.raises(pg.ModelError, match="overlap or its surface crosses itself"):
        pg.load_scene(path)
    single = obj_file(tmp_path / "one.obj", TET_VERTICES, TET_FACES)
    assert pg.load_scene(single).object_inertia.mass > 0


def test_an_argument_of_the_wrong_kind_is_a_type_error_everywhere(tmp_path):
    """A type error is an InvalidTypeError (a TypeError and a PingraspError) that names the
    argument and the type it got, not an InvalidInputError (#29 item 6)."""
    scene = pg.load_scene("box", free_object=True)
    grasp = scene.close_hand()
    calls = {
        "executor": lambda: pg.plan_dataset("box", out=tmp_path / "x", executor=object()),
        "SolverSettings.eps_abs": lambda: pg.SolverSettings(eps_abs="1e-9"),
        "SolverSettings.max_iter": lambda: pg.SolverSettings(max_iter=10.0),
        "scene": lambda: pg.planning.planner.random_grasps("box", 3),
        "settings": lambda: pg.hold_margin(scene, grasp, settings={"push": 1.0}),
        "chart": lambda: pg.textbook.surfaces.ChartSurface("u, v"),
        "obj": lambda: pg.surface_samples(3.0, 10),
    }
    for name, call in calls.items():
        with pytest.raises(pg.InvalidTypeError, match=rf"^{re.escape(name)} must be") as error:
            call()
        assert isinstance(error.value, TypeError) and error.value.name == name
    with pytest.raises(pg.InvalidTypeError, match=r"^scene must be"):
        pg.save_grasps(tmp_path / "out", "box", [grasp])
    with pytest.raises(pg.InvalidTypeError, match=r"^scene must be"):
        pg.load_grasps(tmp_path, "box")


def test_the_peer_defaults_cannot_be_changed_behind_every_caller_s_back():
    """DEXNET_DEFAULTS are read-only (a dict would let one caller change every later call's
    defaults) and still spread as keyword arguments."""
    for defaults in (pg.DEXNET_DEFAULTS, pg.DEXNET_OBJECT_DEFAULTS):
        with pytest.raises(TypeError):
            defaults["samples"] = 1  # type: ignore[index]
    points, normals = RING_POINTS[None], RING_NORMALS[None]
    quality = pg.robust_quality(points, normals, mu=0.5, **{**pg.DEXNET_DEFAULTS, "samples": 3})
    assert quality.p_force_closure.shape == (1,)
