"""The batched force QP beside a daqp loop, over every kind of grasp a user brings.

    python benchmarks/bench_forces.py [--grasps 300] [--repeats 5] [--json]

Cells: the shipped sphere and box, 3, 4 and 8 point contacts sampled on their surfaces (uniform by
area, inward normals), mu 0.3 and 0.8, 8-edge pyramids; and in each cell two kinds of wrench:

* feasible: force-closure grasps holding the object's weight (1 kg along -z), where forces exist;
* infeasible: grasps that are not force closure, each pushed along its own unresisted wrench, so
  that no forces in the cones balance it (every grasp of the cell is checked so by daqp).

pingrasp: ``batch_optimal_contact_forces`` on the cell's grasps. Baseline: the loop a skilled user
writes from scratch with daqp (``daqp.solve`` per grasp on min |f|^2/2 s.t. G f = -F, C f >= 0,
with G from ``batch_primitive_wrenches`` and C the pyramids' halfspaces in contact coordinates).
Both run interleaved, ``--repeats`` times, and each cell reports the medians' ratio (daqp time /
pingrasp time: above 1, pingrasp is faster). Feasibility verdicts and force norms must agree (to
1e-6 relative). The last line (``--json``) holds every cell and ``forces_vs_daqp_min``, the worst
cell (the issue's target: >= 2).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

import pingrasp as pg
from pingrasp.analysis._force_qp import block_halfspaces
from pingrasp.analysis.batch import batch_primitive_wrenches
from pingrasp.planning.sampling import surface_samples

EDGES = 8
GRAVITY = np.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0])  # 1 kg, torques about the object origin
MIN_CELL = 10  # grasps of a kind below which a cell is not timed (8 contacts at mu 0.8 are
# nearly all force closure: the sampler finds one or two that are not)


def daqp_loop(G: np.ndarray, C: np.ndarray, wrenches: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-norm forces of each grasp by daqp.solve: (feasible (B,), norms (B,))."""
    import daqp

    m, rows = G.shape[2], C.shape[0]
    sense = np.r_[np.full(6, 5), np.zeros(rows)].astype(np.int32)  # 5: equality rows
    H, f = np.eye(m), np.zeros(m)
    feasible = np.zeros(len(G), dtype=bool)
    norms = np.full(len(G), np.nan)
    for b in range(len(G)):
        A = np.vstack([G[b], C])
        upper = np.r_[-wrenches[b], np.full(rows, 1e30)]
        lower = np.r_[-wrenches[b], np.zeros(rows)]
        x, _, flag, _ = daqp.solve(H, f, A, upper, lower, sense)
        if flag == 1:
            feasible[b], norms[b] = True, float(np.linalg.norm(x))
    return feasible, norms


def cell_grasps(obj: str, n: int, mu: float, count: int, rng: np.random.Generator):
    """(feasible: points, normals, wrenches), (infeasible: likewise), each up to ``count``."""
    points, normals = surface_samples(obj, 4000, seed=int(rng.integers(1 << 30)))
    picks = np.array([rng.choice(len(points), n, replace=False) for _ in range(40 * count)])
    P, N = points[picks], normals[picks]
    scores = pg.score_grasps(P, N, mu=mu, cone="pyramid", cone_edges=EDGES)
    closure = np.flatnonzero(scores.is_force_closure)[:count]
    feasible = (P[closure], N[closure], np.tile(GRAVITY, (len(closure), 1)))
    chosen, wrenches = [], []
    for b in np.flatnonzero(~scores.is_force_closure):
        if scores.status[b] != "not_force_closure":
            continue  # degenerate sets: not the kind of grasp a user asks forces of
        contacts = [
            pg.Contact.from_point_normal(p, q, "point_friction", mu)
            for p, q in zip(P[b], N[b], strict=True)
        ]
        u = pg.force_closure(contacts, cone="pyramid").unresisted_wrench
        if u is None:
            continue
        chosen.append(b)
        wrenches.append(9.81 * np.asarray(u))
        if len(chosen) == count:
            break
    infeasible = (P[chosen], N[chosen], np.array(wrenches).reshape(-1, 6))
    return feasible, infeasible


def measure(points, normals, wrenches, mu, repeats):
    """Median times [s] of pingrasp and the daqp loop (interleaved), and whether they agree."""
    G, _ = batch_primitive_wrenches(points, normals, mu=mu, cone_edges=EDGES)
    contacts = [
        pg.Contact.from_point_normal(p, q, "point_friction", mu)
        for p, q in zip(points[0], normals[0], strict=True)
    ]
    C = block_halfspaces(contacts, EDGES, False)
    ours, theirs = [], []
    for _ in range(repeats):
        start = time.perf_counter()
        result = pg.batch_optimal_contact_forces(points, normals, wrenches, mu=mu, cone_edges=EDGES)
        ours.append(time.perf_counter() - start)
        start = time.perf_counter()
        feasible, norms = daqp_loop(G, C, wrenches)
        theirs.append(time.perf_counter() - start)
    agree = bool(np.array_equal(result.feasible, feasible)) and bool(
        np.allclose(result.norm[feasible], norms[feasible], rtol=1e-6)
    )
    return float(np.median(ours)), float(np.median(theirs)), agree, result


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grasps", type=int, default=300, help="grasps per cell and kind")
    parser.add_argument("--repeats", type=int, default=5, help="interleaved timings per cell")
    parser.add_argument("--json", action="store_true", help="print the numbers as a JSON line")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    # Load the compiled kernels and daqp before timing anything.
    (warm, *_), _ = cell_grasps("sphere", 4, 0.8, 4, np.random.default_rng(1)), None
    measure(*warm, 0.8, 1)
    cells = []
    print("object  n  mu   kind        grasps  pingrasp [us/grasp]  daqp [us/grasp]  speed-up")
    for obj in ("sphere", "box"):
        for n in (3, 4, 8):
            for mu in (0.3, 0.8):
                for kind, (P, N, F) in zip(
                    ("feasible", "infeasible"),
                    cell_grasps(obj, n, mu, args.grasps, rng),
                    strict=True,
                ):
                    if len(P) < MIN_CELL:  # a batch of one or two measures call overhead only
                        print(f"{obj:7s} {n}  {mu}  {kind:10s}  {len(P)} sampled: no cell")
                        continue
                    ours, theirs, agree, result = measure(P, N, F, mu, args.repeats)
                    unsolved = int(
                        (
                            ~np.isin(result.solver_status, ["KERNEL_OPTIMAL", "KERNEL_CERTIFICATE"])
                        ).sum()
                    )
                    cell = {
                        "object": obj,
                        "contacts": n,
                        "mu": mu,
                        "kind": kind,
                        "grasps": len(P),
                        "pingrasp_us": 1e6 * ours / len(P),
                        "daqp_us": 1e6 * theirs / len(P),
                        "speed_up": theirs / ours,
                        "agree": agree,
                        "not_by_the_kernel": unsolved,
                    }
                    cells.append(cell)
                    print(
                        f"{obj:7s} {n}  {mu}  {kind:10s}  {len(P):6d}  {cell['pingrasp_us']:19.1f}"
                        f"  {cell['daqp_us']:15.1f}  {cell['speed_up']:8.2f}"
                        f"{'' if agree else '  DISAGREE'}  ({unsolved} past the kernels)"
                    )
    summary = {
        "forces_vs_daqp_min": min(c["speed_up"] for c in cells),
        "forces_vs_daqp_median": float(np.median([c["speed_up"] for c in cells])),
        "agree": all(c["agree"] for c in cells),
        "cells": cells,
    }
    if args.json:
        print(json.dumps(summary))
    return summary


if __name__ == "__main__":
    # Time the compiled kernels, never their Python code (pingrasp.core._jit).
    os.environ.setdefault("PINGRASP_COMPILE", "always")
    main()
