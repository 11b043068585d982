"""MuJoCo Menagerie's hands in pingrasp: parse, geometry and kinematics against MuJoCo, plans, holds.

For each of Menagerie's ``wonik_allegro``, ``leap_hand`` and ``shadow_hand`` (``right_hand.xml``)
found under ``--menagerie``:

1. ``pg.load_hand`` reads it through Pinocchio's MJCF parser (with its description from
   ``pingrasp.scene.hands.MENAGERIE_DESCRIPTIONS``); the XML's SHA-256 is recorded.
2. Geometry: per body, the bounding box (body frame) of its collision geometry as pingrasp holds
   it against the one MuJoCo compiles from the same file (MuJoCo's own vertices and sizes), the
   largest difference [m].
3. Kinematics: at 20 random configurations within the limits, every body's pose relative to the
   root body, Pinocchio's forward kinematics against MuJoCo's ``mj_kinematics``: the largest
   position [m] and rotation [rad] differences.
4. Plans and holds: ``plan_grasps`` on each shipped object (``--samples`` poses, seed 0), the
   force-closure grasps found, and the share of the top ``--top`` that hold under
   DexGraspBench's protocol in each engine.

    python scripts/peers/menagerie_hands.py --menagerie /path/to/mujoco_menagerie --json
    python scripts/peers/menagerie_hands.py --hand /path/to/DexGraspBench/assets/hand/allegro/right_hand.xml
"""

from __future__ import annotations

import argparse
import hashlib
import json
import time
import warnings
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

import pingrasp as pg
from pingrasp.dynamics._mujoco import _hand_file_spec
from pingrasp.scene.scene import SHIPPED_OBJECTS

HANDS = ("wonik_allegro", "leap_hand", "shadow_hand")


def _box(points: np.ndarray) -> np.ndarray:
    return np.r_[points.min(axis=0), points.max(axis=0)]


def _corners(low: np.ndarray, high: np.ndarray) -> np.ndarray:
    return np.array(
        [[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1]) for z in (low[2], high[2])]
    )


def _pingrasp_boxes(hand: pg.Hand) -> dict[str, np.ndarray]:
    model, boxes = hand.model, {}
    for g in hand.collision_model.geometryObjects:
        frame = model.frames[g.parentFrame]
        bMg = frame.placement.actInv(g.placement)
        shape = g.geometry
        if isinstance(shape, coal.ConvexBase):
            local = np.asarray(shape.points())
        elif isinstance(shape, coal.BVHModelBase):
            local = np.asarray(shape.vertices())
        else:
            shape.computeLocalAABB()
            local = _corners(np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_))
        points = local @ bMg.rotation.T + bMg.translation
        boxes.setdefault(frame.name, []).append(points)
    return {name: _box(np.vstack(p)) for name, p in boxes.items()}


def _mujoco_boxes(mj, mujoco) -> dict[str, np.ndarray]:
    boxes: dict[str, list[np.ndarray]] = {}
    for i in range(mj.ngeom):
        if mj.geom_contype[i] == 0 and mj.geom_conaffinity[i] == 0:
            continue  # a visual geom
        body = mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_BODY, mj.geom_bodyid[i])
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, mj.geom_quat[i])
        if mj.geom_type[i] == mujoco.mjtGeom.mjGEOM_MESH:
            k = mj.geom_dataid[i]
            local = mj.mesh_vert[mj.mesh_vertadr[k] : mj.mesh_vertadr[k] + mj.mesh_vertnum[k]]
        else:
            centre, half = mj.geom_aabb[i][:3], mj.geom_aabb[i][3:]
            local = _corners(centre - half, centre + half)
        boxes.setdefault(body, []).append(local @ rotation.reshape(3, 3).T + mj.geom_pos[i])
    return {name: _box(np.vstack(p)) for name, p in boxes.items()}


def _kinematics(hand: pg.Hand, mj, mujoco, rng: np.random.Generator) -> tuple[float, float]:
    model = hand.model
    data, mjd = model.createData(), mujoco.MjData(mj)
    bodies = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
    root = mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_BODY, 1)
    worst_p = worst_r = 0.0
    for _ in range(20):
        q = rng.uniform(model.lowerPositionLimit, model.upperPositionLimit)
        for j in range(1, model.njoints):
            mjd.qpos[mj.joint(model.names[j]).qposadr[0]] = q[model.joints[j].idx_q]
        mujoco.mj_kinematics(mj, mjd)
        pin.framesForwardKinematics(model, data, q)

        def mj_pose(name: str) -> pin.SE3:
            b = mj.body(name).id
            return pin.SE3(mjd.xmat[b].reshape(3, 3).copy(), mjd.xpos[b].copy())

        mj_root, pin_root = mj_pose(root), data.oMf[model.getFrameId(root)]
        for name in bodies:
            expected = mj_root.actInv(mj_pose(name))
            got = pin_root.actInv(data.oMf[model.getFrameId(name)])
            worst_p = max(worst_p, float(np.linalg.norm(got.translation - expected.translation)))
            worst_r = max(
                worst_r, float(np.linalg.norm(pin.log3(expected.rotation.T @ got.rotation)))
            )
    return worst_p, worst_r


def measure(path: Path, samples: int, top: int) -> dict:
    import mujoco

    out: dict = {"file": f"{path.parent.name}/{path.name}"}
    out["sha256"] = hashlib.sha256(path.read_bytes()).hexdigest()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        hand = pg.load_hand(path)
    out["name"], out["fingers"] = hand.name, hand.finger_names
    out["warnings"] = [str(w.message) for w in caught]
    # MuJoCo's own compile of the file (less any geom whose mesh file is missing, as the engine).
    mj = _hand_file_spec(mujoco, path).compile()
    ours, theirs = _pingrasp_boxes(hand), _mujoco_boxes(mj, mujoco)
    out["bodies_with_collision"] = len(theirs)
    out["bodies_matched"] = sorted(ours) == sorted(theirs)
    out["geometry_max_diff_m"] = max(
        float(np.abs(ours[b] - theirs[b]).max()) for b in theirs if b in ours
    )
    position, rotation = _kinematics(hand, mj, mujoco, np.random.default_rng(0))
    out["kinematics_max_diff_m"], out["kinematics_max_diff_rad"] = position, rotation
    objects = {}
    for obj in SHIPPED_OBJECTS:
        scene = pg.load_scene(obj, hand=hand, free_object=True)
        start = time.perf_counter()
        plan = pg.plan_grasps(scene, n_samples=samples, seed=0)
        entry: dict = {"s_plan": round(time.perf_counter() - start, 1)}
        entry["force_closure"] = sum(g.is_force_closure for g in plan.grasps)
        entry["best_epsilon"] = round(plan.grasps[0].epsilon, 4) if plan.grasps else None
        for engine in ("pinocchio", "mujoco"):
            held = [pg.simulate_hold(scene, g, engine=engine).held for g in plan.grasps[:top]]
            entry[f"held_{engine}"] = f"{sum(held)}/{len(held)}"
        objects[obj] = entry
        print(out["file"], obj, entry, flush=True)
    out["objects"] = objects
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--menagerie", type=Path, help="a Menagerie checkout")
    parser.add_argument(
        "--hand", type=Path, action="append", default=[], help="another MJCF hand (repeatable)"
    )
    parser.add_argument("--samples", type=int, default=100, help="planner poses per object")
    parser.add_argument("--top", type=int, default=5, help="planned grasps simulated per object")
    parser.add_argument("--json", action="store_true", help="print one JSON line at the end")
    args = parser.parse_args()
    results = {}
    for name in HANDS if args.menagerie else ():
        if not (args.menagerie / name / "right_hand.xml").is_file():
            print(f"{name}: not under {args.menagerie}")
            continue
        results[name] = measure(args.menagerie / name / "right_hand.xml", args.samples, args.top)
    for path in args.hand:
        results[str(path)] = measure(path, args.samples, args.top)
    if args.json:
        print(json.dumps(results))


if __name__ == "__main__":
    main()
