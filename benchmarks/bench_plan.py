"""Grasp planning against two baselines at the same number of close_hand calls, over 3 seeds.

    python benchmarks/bench_plan.py [--samples 100] [--seeds 3] [--json] [--bound]

For each shipped hand with fingers (three_finger, allegro) and each shipped object, plus two
non-convex objects made here (a mug with a handle, as a URDF of 20 convex pieces, and an
L-shaped drill, one closed mesh): the planner (``--samples`` random approach poses, then as many
annealing steps), a cross-entropy search (``method="cem"``: the same random poses, then
generations of 30 from a Gaussian fitted to the 8 best) and random sampling (2 x ``--samples``
poses), each at the same number of ``close_hand`` calls (refused ones counted) and the same
seeds, in the same run. Printed: the 3-seed mean best epsilon of each, the planner's ratio to the
better baseline and to random sampling, its fewest distinct force-closure grasps over the seeds,
the latest call at which its first force-closure grasp came, the largest share of refused
calls, and the planner's time per closed grasp split into closing (backing off included),
scoring and the rest (keys ``close_ms_per_grasp``, ``score_ms_per_grasp``, ``other_ms_per_grasp``).

``--bound`` adds how far any planner could go with the three-finger hand on the sphere: a rotation
of the sphere moves no contact (it only turns the pyramids about the normals), so the two finger
spreads and the standoff offset decide the grasp. Printed as multiples of random sampling's best:
the best over a grid of them (25 x 25 spreads over the joints' range, 5 offsets near the best),
the best over 300 object rotations at that grid point, and an upper bound for every rotation (the
pyramids circumscribed about the cones, at the 40 best grid points).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from pingrasp.analysis.batch import score_grasps
from pingrasp.planning.planner import _Candidate, _Planner, plan_grasps
from pingrasp.scene.scene import SHIPPED_OBJECTS, load_scene

HANDS = ("three_finger", "allegro")


def mug_urdf(folder: Path) -> Path:
    """A mug with a handle as a URDF of convex pieces (a convex decomposition): a 4 cm radius,
    9 cm tall wall of 16 boxes, a base, and a handle of three boxes."""
    pieces = [
        '<origin xyz="0 0 -0.04"/><geometry><cylinder radius="0.04" length="0.01"/></geometry>'
    ]
    for k in range(16):
        a = 2 * np.pi * k / 16
        x, y = 0.036 * np.cos(a), 0.036 * np.sin(a)
        pieces.append(
            f'<origin xyz="{x:.5f} {y:.5f} 0.005" rpy="0 0 {a:.5f}"/>'
            '<geometry><box size="0.008 0.0155 0.09"/></geometry>'
        )
    for xyz, size in (
        ("0.05 0 0.03", "0.024 0.012 0.008"),
        ("0.058 0 0.005", "0.008 0.012 0.05"),
        ("0.05 0 -0.02", "0.024 0.012 0.008"),
    ):
        pieces.append(f'<origin xyz="{xyz}"/><geometry><box size="{size}"/></geometry>')
    body = "".join(f"<collision>{p}</collision>" for p in pieces)
    path = folder / "mug.urdf"
    path.write_text(
        '<robot name="mug"><link name="mug"><inertial><mass value="0.3"/><inertia ixx="1" '
        f'ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>{body}</link></robot>'
    )
    return path


def drill_stl(folder: Path) -> Path:
    """An L-shaped drill: a 12 cm body and a 9 cm grip, 3 cm thick, as one closed surface."""
    outline = np.array([[0, 0], [3, 0], [3, 6], [12, 6], [12, 9], [0, 9]], float) * 0.01
    outline -= outline.mean(axis=0)
    fan = [(2, 3, 4), (2, 4, 5), (2, 5, 0), (2, 0, 1)]  # from the reflex corner
    low, high = -0.015, 0.015
    triangles = []
    for a, b, c in fan:
        triangles.append([[*outline[a], high], [*outline[b], high], [*outline[c], high]])
        triangles.append([[*outline[a], low], [*outline[c], low], [*outline[b], low]])
    for k in range(6):
        p, q = outline[k], outline[(k + 1) % 6]
        quad = [[*p, low], [*q, low], [*q, high], [*p, high]]
        triangles += [[quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]]
    lines = ["solid drill"]
    for tri in np.array(triangles):
        n = np.cross(tri[1] - tri[0], tri[2] - tri[0])
        n = n / np.linalg.norm(n)
        lines += [f"facet normal {n[0]} {n[1]} {n[2]}", "outer loop"]
        lines += [f"vertex {v[0]} {v[1]} {v[2]}" for v in tri]
        lines += ["endloop", "endfacet"]
    path = folder / "drill.stl"
    path.write_text("\n".join([*lines, "endsolid drill"]) + "\n")
    return path


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=100)
    parser.add_argument("--seeds", type=int, default=3, help="seeds 0 to N-1")
    parser.add_argument("--json", action="store_true", help="end with one JSON line")
    parser.add_argument("--bound", action="store_true", help="the sphere's grid ceiling too")
    args = parser.parse_args(argv)
    rows = []
    print(
        f"{'hand':>13} {'object':>9} {'planner':>8} {'cem':>8} {'random':>8} {'vs best':>7} "
        f"{'vs rand':>7} {'distinct':>8} {'first':>5} {'refused':>7} {'close ms':>8} {'score ms':>8}"
        "  (3-seed means of best epsilon; ms per closed grasp)"
    )
    folder = Path(tempfile.mkdtemp(prefix="bench_plan_"))
    objects = [*SHIPPED_OBJECTS, str(mug_urdf(folder)), str(drill_stl(folder))]
    calls = 2 * args.samples
    for hand in HANDS:
        for obj in objects:
            name = Path(obj).stem
            scene = load_scene(obj, hand=hand, free_object=True, inertia="geometry")
            best: dict[str, list[float]] = {"anneal": [], "cem": [], "random": []}
            distinct, first, refused, seconds = [], [], [], []
            split: dict[str, list[float]] = {"close": [], "score": [], "other": []}
            for seed in range(args.seeds):
                for method in ("anneal", "cem", "random"):
                    plan = plan_grasps(
                        scene,
                        n_samples=calls if method == "random" else args.samples,
                        refine=0 if method == "random" else args.samples,
                        seed=seed,
                        method="anneal" if method == "random" else method,
                        random_only=method == "random",
                    )
                    best[method].append(plan.grasps[0].epsilon if plan.grasps else 0.0)
                    if method == "anneal":
                        distinct.append(len(plan.grasps))
                        first.append(_first_call(scene, seed, args.samples))
                        refused.append(plan.skipped / max(plan.closed + plan.skipped, 1))
                        seconds.append(plan.elapsed)
                        for part, spent in plan.timings.items():
                            split[part].append(spent / max(plan.closed, 1))
            mean = {k: float(np.mean(v)) for k, v in best.items()}
            baseline = max(mean["cem"], mean["random"])
            row = {
                "hand": hand,
                "object": name,
                "calls": calls,
                "seeds": args.seeds,
                "best_epsilon": mean["anneal"],
                "cem_best_epsilon": mean["cem"],
                "random_best_epsilon": mean["random"],
                "per_seed": best,
                "vs_better_baseline": mean["anneal"] / baseline if baseline else float("inf"),
                "vs_random": mean["anneal"] / mean["random"] if mean["random"] else float("inf"),
                "min_distinct_force_closure": int(min(distinct)),
                # None: some seed found no force-closure grasp in its random phase
                "max_first_force_closure_call": None if None in first else max(first),
                "refused_share": float(max(refused)),
                "seconds": float(np.mean(seconds)),
                # Where the planner's time per closed grasp went [ms]: backing off and closing
                # the hand, scoring, and the rest.
                **{f"{part}_ms_per_grasp": 1e3 * float(np.mean(v)) for part, v in split.items()},
            }
            rows.append(row)
            print(
                f"{hand:>13} {name:>9} {mean['anneal']:8.4f} {mean['cem']:8.4f} "
                f"{mean['random']:8.4f} {row['vs_better_baseline']:7.2f} {row['vs_random']:7.2f} "
                f"{row['min_distinct_force_closure']:8d} {row['max_first_force_closure_call']!s:>5} "
                f"{row['refused_share']:7.1%} {row['close_ms_per_grasp']:8.1f} "
                f"{row['score_ms_per_grasp']:8.1f}",
                flush=True,
            )
    if args.bound:
        ceiling = sphere_ceiling()
        random_best = next(
            r["random_best_epsilon"]
            for r in rows
            if r["hand"] == "three_finger" and r["object"] == "sphere"
        )
        print(
            f"three_finger on the sphere, random sampling's best {random_best:.4f}: grid best "
            f"{ceiling['grid']:.4f} ({ceiling['grid'] / random_best:.2f}x), over object rotations "
            f"{ceiling['rotated']:.4f} ({ceiling['rotated'] / random_best:.2f}x), upper bound "
            f"{ceiling['bound']:.4f} ({ceiling['bound'] / random_best:.2f}x)"
        )
        rows.append({"sphere_ceiling": ceiling, "random_best_epsilon": random_best})
    if args.json:
        print(json.dumps(rows))


def _first_call(scene, seed: int, samples: int) -> int | None:
    """The call at which the planner's random phase first closes a force-closure grasp."""
    planner = _Planner(scene, 0.5, "epsilon", np.random.default_rng(seed), math.inf)
    for k in range(samples):
        candidate = planner.random()
        planner.close(candidate)
        planner.score([candidate])
        if np.isfinite(candidate.score):
            return k + 1
    return None


def sphere_ceiling(spreads: int = 25, rotations: int = 300) -> dict:
    """The best epsilon of the three-finger hand on the sphere: over a grid of finger spreads (each
    over its joint range) and standoff offsets, approaching along z with no roll; then over random
    object rotations at the best of them (a rotation of the sphere moves no contact but turns the
    pyramids about the normals); and an upper bound for any rotation, the epsilon with the
    pyramids circumscribed about the cones (mu / cos(pi / k)) at the 40 best grid points."""
    scene = load_scene("sphere", hand="three_finger", free_object=True)
    rng = np.random.default_rng(0)
    planner = _Planner(scene, 0.5, "epsilon", rng, math.inf)
    candidates = []
    low, high = planner.preshape_low, planner.preshape_high
    grid = [np.linspace(a, b, spreads) for a, b in zip(low, high, strict=True)]
    for offset in np.linspace(-0.04, 0.12, 5) * planner.radius:
        for pre in np.array(np.meshgrid(*grid)).reshape(len(grid), -1).T:
            candidate = _Candidate(np.array([0.0, 0.0, 1.0]), 0.0, float(offset), pre)
            planner.close(candidate)
            candidates.append(candidate)
    planner.score(candidates)
    ranked = sorted((c for c in candidates if np.isfinite(c.score)), key=lambda c: -c.score)
    best = ranked[0]
    turned = []
    for _ in range(rotations):
        direction = rng.normal(size=3)
        candidate = _Candidate(
            direction / np.linalg.norm(direction),
            float(rng.uniform(-np.pi, np.pi)),
            best.offset,
            best.preshape,
        )
        planner.close(candidate)
        turned.append(candidate)
    planner.score(turned)
    outer = 0.5 / math.cos(math.pi / 8)
    bound = 0.0
    for c in ranked[:40]:
        contacts = c.grasp.contacts if c.grasp is not None else []
        points = np.array([[k.point for k in contacts]])
        normals = np.array([[k.normal for k in contacts]])
        scores = score_grasps(points, normals, mu=outer, object_radius=planner.radius)
        bound = max(bound, float(scores.epsilon[0]))
    return {
        "grid": best.score,
        "rotated": max(c.score for c in turned if np.isfinite(c.score)),
        "bound": bound,
    }


if __name__ == "__main__":
    # Time the compiled kernels, never their Python code (pingrasp.core._jit).
    os.environ.setdefault("PINGRASP_COMPILE", "always")
    main()
