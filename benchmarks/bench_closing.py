"""Closing the hand: close_hand per second beside a plain autoGrasp loop on the same poses.

    python benchmarks/bench_closing.py [--poses 12] [--repeat 3] [--json]

For each shipped hand and object, ``--poses`` random approach poses drawn as the planner draws
them and backed off until the open hand clears the object (``scripts/record_closing.py``'s
``poses``). Timed on the same poses, interleaved, best of ``--repeat``:

- ``close_hand`` (conservative advancement: coal is asked only where a lower bound on the
  distance comes within ``tol``);
- the baseline a user would write from Pinocchio alone: the same steps and bisection, with one
  forward-kinematics pass and ``pin.computeDistances`` over every collision pair (finger-object,
  palm-object, finger-finger) at every probe, then the contacts, pregrasp and squeeze
  (``Scene.grasp_stages``) that close_hand also returns. It reaches the same configuration
  (checked: the poses where q differs by more than 1e-9 are counted, with the largest
  difference). Coal's GJK answers a box-cylinder distance to about 1e-6 m, and the answer
  depends on where its last query of the pair left off, which differs when close_hand skips
  queries: a distance within that of the touch threshold tol / 2 can fall on either side (one
  pose in 192 on 2026-12-22: 0.50027 mm in the baseline, 0.49979 mm in close_hand).

With ``--json`` the last line holds ``closed_per_s_<hand>`` (close_hand calls per second over
every object), ``baseline_per_s_<hand>``, ``speedup_<hand>``, ``poses``, ``differing_poses``,
``max_q_difference`` [rad, m] and
``backed_off_per_s_<hand>`` (the planner's other step per pose, ``Scene.backed_off``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import pingrasp as pg
from pingrasp.scene.hands import SHIPPED_HANDS
from pingrasp.scene.scene import SHIPPED_OBJECTS

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
from record_closing import poses


def baseline_close(scene: pg.Scene, q_open: np.ndarray, tol: float = 1e-3, steps: int = 64):
    """GraspIt!'s autoGrasp as close_hand specifies it, every probe a full distance pass."""
    model, cm = scene.model, scene.collision_model
    data, gdata = model.createData(), pin.GeometryData(cm)
    links = scene._links
    link_pairs = [scene._object_pair[link.geometry] for link in links]
    finger_pairs = list(zip(scene._finger_pairs, scene._finger_pair_index, strict=True))
    drives = {link.name: list(scene._drives[link.name]) for link in links}

    def distances(q):
        pin.framesForwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, cm, gdata)
        pin.computeDistances(cm, gdata)
        results = gdata.distanceResults
        return [results[i].min_distance for i in link_pairs], {
            i: results[i].min_distance for _, i in finger_pairs
        }

    low, high = model.lowerPositionLimit, model.upperPositionLimit
    q = q_open.copy()
    velocity = np.zeros(model.nq)
    for finger in scene.hand.fingers:
        velocity[list(finger.q_indices)] = finger.synergy
        ranges = [
            (high[i] - low[i]) / abs(finger.synergy[k])
            for k, i in enumerate(finger.q_indices)
            if finger.synergy[k] != 0 and np.isfinite(high[i] - low[i])
        ]
        velocity[list(finger.q_indices)] *= (min(ranges) if ranges else 1.0) / steps
    active = velocity != 0.0
    _, start_pairs = distances(q)
    pairs = [(p, i) for p, i in finger_pairs if start_pairs[i] > tol / 2]

    def event(found, level):
        link_d, pair_d = found
        return any(link_d[k] <= level / 2 for k in moving) or any(
            pair_d[i] <= level / 2 for _, i in watched
        )

    for _ in range(20 * steps):
        if not active.any():
            break
        step = np.where(active, velocity, 0.0)
        moving = [k for k, link in enumerate(links) if active[drives[link.name]].any()]
        names = {links[k].name for k in moving}
        watched = [(p, i) for p, i in pairs if p[0].name in names or p[1].name in names]
        reached = np.clip(q + step, low, high)
        found = distances(reached)
        if event(found, tol):
            t_low, t_high = 0.0, 1.0
            for _ in range(50):
                mid = 0.5 * (t_low + t_high)
                trial = np.clip(q + mid * step, low, high)
                trial_found = distances(trial)
                if event(trial_found, 0.0):
                    t_high = mid
                elif event(trial_found, tol):
                    reached, found = trial, trial_found
                    break
                else:
                    t_low = mid
            else:
                reached = np.clip(q + t_low * step, low, high)
                found = distances(reached)
        q = reached
        active &= ~(((velocity > 0) & (q >= high - 1e-12)) | ((velocity < 0) & (q <= low + 1e-12)))
        link_d, pair_d = found
        for k in moving:
            if link_d[k] <= tol / 2 + 1e-12:
                active[drives[links[k].name]] = False
        for (a, b), i in watched:
            if pair_d[i] <= tol / 2 + 1e-12:
                active[drives[a.name]] = False
                active[drives[b.name]] = False
    scene.grasp_stages(q, q_open)  # the contacts, the pregrasp and the squeeze, as close_hand's
    return q


def best_of(repeat: int, call) -> float:
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        call()
        best = min(best, time.perf_counter() - start)
    return best


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=12)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--hands", nargs="+", default=list(SHIPPED_HANDS))
    parser.add_argument("--objects", nargs="+", default=list(SHIPPED_OBJECTS))
    parser.add_argument("--json", action="store_true", help="end with one JSON line")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    summary: dict[str, float] = {"poses": 0, "differing_poses": 0, "max_q_difference": 0.0}
    print(f"{'hand':>13} {'object':>9} {'close_hand/s':>12} {'baseline/s':>10} {'speedup':>7}")
    for hand in args.hands:
        totals = {"close": 0.0, "baseline": 0.0, "backed_off": 0.0}
        count = 0
        for obj in args.objects:
            scene = pg.load_scene(obj, hand=hand, free_object=True)
            starts = poses(scene, args.poses, rng)
            for q in starts:  # the same configurations, or the timing means nothing
                difference = np.abs(scene.close_hand(q).q - baseline_close(scene, q)).max()
                summary["max_q_difference"] = max(summary["max_q_difference"], float(difference))
                summary["poses"] += 1
                summary["differing_poses"] += int(difference > 1e-9)
            close = best_of(args.repeat, lambda s=scene, qs=starts: [s.close_hand(q) for q in qs])
            base = best_of(
                args.repeat, lambda s=scene, qs=starts: [baseline_close(s, q) for q in qs]
            )
            axis = scene.hand.object_pose.translation
            moved = [q.copy() for q in starts]
            for q in moved:  # back into the object, as a random pose often is
                q[-7:-4] -= 0.3 * scene.object_radius * axis / np.linalg.norm(axis)
            backed = best_of(
                args.repeat, lambda s=scene, qs=moved, a=axis: [s.backed_off(q, axis=a) for q in qs]
            )
            totals["close"] += close
            totals["baseline"] += base
            totals["backed_off"] += backed
            count += len(starts)
            print(
                f"{hand:>13} {obj:>9} {len(starts) / close:12.0f} {len(starts) / base:10.0f} "
                f"{base / close:7.2f}",
                flush=True,
            )
        summary[f"closed_per_s_{hand}"] = count / totals["close"]
        summary[f"baseline_per_s_{hand}"] = count / totals["baseline"]
        summary[f"speedup_{hand}"] = totals["baseline"] / totals["close"]
        summary[f"backed_off_per_s_{hand}"] = count / totals["backed_off"]
    print(
        f"largest difference in q between close_hand and the baseline: {summary['max_q_difference']:.2g}"
    )
    if args.json:
        print(json.dumps(summary))
    return summary


if __name__ == "__main__":
    main()
