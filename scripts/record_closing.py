"""Record what :meth:`Scene.close_hand <pingrasp.Scene.close_hand>` gives on random approach poses,
so that a faster closing can be checked against the one it replaces.

    python scripts/record_closing.py [--poses 6] [--out tests/data/closing_reference.json]

For every shipped hand and object, ``--poses`` random poses drawn as the planner draws them (the
object turned at random about its centre, offset along the approach axis, preshape joints within
+-30 % of their range), each backed off until the open hand clears the object; the record holds
each input q (after backing off) and close_hand's q, contacts (points, normals, links) and finger
statuses, with the commit that produced them. Floats are written by ``repr``: they read back exact.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin

import pingrasp as pg
from pingrasp.scene.hands import SHIPPED_HANDS
from pingrasp.scene.scene import SHIPPED_OBJECTS

#: Settings besides the defaults, one per pose index modulo their number.
SETTINGS = ({}, {}, {}, {"tol": 2e-3}, {"steps": 32}, {"tol": 5e-4, "steps": 100})


def poses(scene: pg.Scene, count: int, rng: np.random.Generator) -> list[np.ndarray]:
    """``count`` backed-off random approach poses of the scene's free object."""
    hand = scene.hand
    axis = hand.object_pose.translation / np.linalg.norm(hand.object_pose.translation)
    low, high = scene.model.lowerPositionLimit, scene.model.upperPositionLimit
    preshape = [i for f in hand.fingers for k, i in enumerate(f.q_indices) if f.synergy[k] == 0]
    found: list[np.ndarray] = []
    while len(found) < count:
        q = scene.neutral()
        for i in preshape:
            span = high[i] - low[i]
            q[i] = np.clip(hand.q_open[i] + 0.3 * span * rng.uniform(-1, 1), low[i], high[i])
        R = pin.Quaternion(*rng.normal(size=4)).normalized().matrix()
        centre = scene.oMg.translation
        target = hand.object_pose.translation + rng.uniform(-0.3, 0.3) * scene.object_radius * axis
        q[-7:] = pin.SE3ToXYZQUAT(pin.SE3(R, target - R @ centre))
        try:
            found.append(scene.backed_off(q, axis=axis))
        except pg.PingraspError:
            continue
    return found


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=6)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="tests/data/closing_reference.json")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    commit = subprocess.run(
        ["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True
    ).stdout.strip()
    cases = []
    for hand in SHIPPED_HANDS:
        for obj in SHIPPED_OBJECTS:
            scene = pg.load_scene(obj, hand=hand, free_object=True)
            for k, q in enumerate(poses(scene, args.poses, rng)):
                settings = SETTINGS[k % len(SETTINGS)]
                grasp = scene.close_hand(q, **settings)
                cases.append(
                    {
                        "hand": hand,
                        "object": obj,
                        "settings": settings,
                        "q_open": q.tolist(),
                        "q": grasp.q.tolist(),
                        "points": [c.point.tolist() for c in grasp.contacts],
                        "normals": [c.normal.tolist() for c in grasp.contacts],
                        "fingers": list(grasp.fingers),
                        "status": grasp.finger_status,
                        "pregrasp_q": grasp.pregrasp_q.tolist(),
                        "squeeze_q": grasp.squeeze_q.tolist(),
                    }
                )
    record = {"commit": commit, "seed": args.seed, "cases": cases}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.NamedTemporaryFile("w", dir=out.parent, delete=False, suffix=".tmp") as f:
        json.dump(record, f, indent=1)
    os.chmod(f.name, 0o644)
    os.replace(f.name, out)
    print(f"{len(cases)} closings of commit {commit[:7]} written to {out}")


if __name__ == "__main__":
    main()
