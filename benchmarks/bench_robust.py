"""Robust quality (Dex-Net's 25 perturbations) against a loop of qhull hulls on the same samples.

    python benchmarks/bench_robust.py [--grasps 400] [--baseline 40] [--json]

For random force-closure grasps of 3 and 4 contacts (mu = 0.5, 8-edge pyramids, torque scale
1 / 5 cm), :func:`pingrasp.robust_quality` with :data:`pingrasp.DEXNET_DEFAULTS`, with and without
epsilon, in milliseconds per grasp. Beside it, in the same run, the loop a skilled user writes:
the same perturbed wrenches (built vectorised, no ``Contact`` objects), one scipy ``ConvexHull``
per sample, closure when every facet lies beyond the origin by more than 1e-9 (qhull's rounding puts
boundary grasps at +-1e-17) and epsilon the nearest facet. The
two must agree on every sample's verdict and on the epsilon statistics (1e-9). Each side is the
fastest of three runs (this shared VM varies by up to 2x). The last line (``--json``) holds the
numbers.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np
from scipy.spatial import ConvexHull, QhullError

import pingrasp as pg
from pingrasp.analysis.batch import batch_primitive_wrenches
from pingrasp.analysis.robust import perturbed_grasps

MU, EDGES, SCALE = 0.5, 8, 20.0


def random_closure_grasps(rng: np.random.Generator, n: int, count: int):
    """Random contacts on a 5 cm sphere with noisy inward normals, kept when force closure."""
    points, normals = [], []
    while len(points) < count:
        p = rng.normal(size=(4 * count, n, 3))
        p *= 0.05 / np.linalg.norm(p, axis=2, keepdims=True)
        m = -p / 0.05 + 0.3 * rng.normal(size=p.shape)
        m /= np.linalg.norm(m, axis=2, keepdims=True)
        keep = pg.score_grasps(p, m, cone="pyramid", mu=MU, epsilon=False).is_force_closure
        points += list(p[keep])
        normals += list(m[keep])
    return np.array(points[:count]), np.array(normals[:count])


def qhull_loop(points, normals, x_axes, mus) -> np.ndarray:
    """Epsilon of each perturbed sample by one ConvexHull (0 when not force closure)."""
    eps = np.zeros(len(points))
    for b in range(len(points)):
        _, W = batch_primitive_wrenches(
            points[b : b + 1],
            normals[b : b + 1],
            mu=mus[b],
            cone_edges=EDGES,
            x_axes=x_axes[b : b + 1],
        )
        W = W[0]
        W[3:] *= SCALE
        try:
            offsets = -ConvexHull(W.T).equations[:, -1]
        except QhullError:
            continue
        eps[b] = offsets.min() if offsets.min() > 1e-9 else 0.0  # rounding on the boundary
    return eps


def best_of(runs: int, fn, *args, **kwargs):
    best, out = np.inf, None
    for _ in range(runs):
        start = time.perf_counter()
        out = fn(*args, **kwargs)
        best = min(best, time.perf_counter() - start)
    return out, best


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grasps", type=int, default=400)
    parser.add_argument("--baseline", type=int, default=40, help="grasps the qhull loop scores")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="end with one JSON line")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    options = dict(
        mu=MU,
        cone="pyramid",
        cone_edges=EDGES,
        torque_scale=SCALE,
        seed=args.seed,
        **pg.DEXNET_DEFAULTS,
    )
    pg.robust_quality(*random_closure_grasps(rng, 3, 40), **options)  # compile / load the kernels
    result: dict = {}
    for n in (3, 4):
        points, normals = random_closure_grasps(rng, n, args.grasps)
        robust, t_eps = best_of(3, pg.robust_quality, points, normals, **options)
        _, t_closure = best_of(3, pg.robust_quality, points, normals, epsilon=False, **options)
        few = slice(0, args.baseline)
        # The perturbations of all grasps (the stream depends on the batch), the loop on a few.
        samples = perturbed_grasps(
            points,
            normals,
            mu=MU,
            mu_sigma=options["mu_sigma"],
            position_sigma=options["position_sigma"],
            normal_sigma=options["normal_sigma"],
            samples=options["samples"],
            seed=args.seed,
        )
        samples = tuple(a[: args.baseline * options["samples"]] for a in samples)
        eps, t_qhull = best_of(3, qhull_loop, *samples)
        eps = eps.reshape(args.baseline, -1)
        agree = bool(
            np.array_equal((eps > 0).mean(axis=1), robust.p_force_closure[few])
            and np.allclose(eps.mean(axis=1), robust.epsilon_mean[few], rtol=1e-9, atol=1e-12)
        )
        ours = 1e3 * t_eps / args.grasps
        theirs = 1e3 * t_qhull / args.baseline
        result[f"ms_per_grasp_{n}_contacts"] = round(ours, 3)
        result[f"ms_per_grasp_{n}_contacts_closure_only"] = round(1e3 * t_closure / args.grasps, 3)
        result[f"qhull_loop_ms_per_grasp_{n}_contacts"] = round(theirs, 3)
        result[f"speedup_{n}_contacts"] = round(theirs / ours, 1)
        result[f"agree_{n}_contacts"] = agree
        print(
            f"{n} contacts, 25 samples: robust_quality {ours:.2f} ms/grasp with epsilon "
            f"({1e3 * t_closure / args.grasps:.2f} without), qhull loop {theirs:.2f} ms/grasp: "
            f"{theirs / ours:.1f}x; agree: {agree}"
        )
    if args.json:
        print(json.dumps(result))


if __name__ == "__main__":
    # Time the compiled kernels, never their Python code (pingrasp.core._jit).
    os.environ.setdefault("PINGRASP_COMPILE", "always")
    main()
