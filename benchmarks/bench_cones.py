"""Exact friction cones: pingrasp's closure and epsilon beside a conic solver and the pyramids.

    python benchmarks/bench_cones.py [--grasps 30] [--json]

On random grasps of 3, 4 and 8 point contacts on a 5 cm sphere (mu 0.3 and 0.8, force closure and
not, torque scale 1 / 5 cm), in milliseconds per grasp:

* ``force_closure(cone="exact")`` beside the SOCP a skilled user writes for the same exact gauge
  (Clarabel, ``min lambda`` over the cones; see ``tests/test_cones.py``), built once per grasp
  and solved in the same run, and beside the 8-edge pyramid (``cone="pyramid"``);
* ``ferrari_canny(cone="exact")`` (L1) beside the 8-edge pyramid and the 64-edge pyramid
  (about 1e-3 from the exact value), for the force-closure grasps, at the default certified
  bracket (1e-10 of the set's size) and at ``rel_gap=1e-4`` (still a certified lower bound).

A last cell puts 4- and 8-contact grasps on the boundary (mu bisected to the friction at which
the exact gauge is 1, to 1e-12), where a closure must end in ``"boundary"`` as fast as anywhere.

The batch, ``score_grasps`` (closure, margin and epsilon of a cell's grasps at once), exact (at
both brackets) beside ``cone="pyramid"`` (the compiled kernels), on the same grasps.

The verdicts of pingrasp and Clarabel must agree wherever neither is within 1e-6 of the boundary,
and the margins to 1e-6. The last line (``--json``) holds the medians and the worst cells; the
issue's targets are ``exact_epsilon_vs_pyramid`` <= 3 and ``exact_closure_ms_max`` <= 5; the first
is met at the relaxed gap (``exact_epsilon_relaxed_vs_pyramid``), not at 1e-10.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

import pingrasp as pg

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.test_cones import clarabel_gauge  # the tests' SOCP: one definition


def grasps(rng: np.random.Generator, n: int, mu: float, count: int) -> list[list[pg.Contact]]:
    out = []
    for _ in range(count):
        p = rng.normal(size=(n, 3))
        p *= 0.05 / np.linalg.norm(p, axis=1, keepdims=True)
        m = -p / 0.05 + 0.4 * rng.normal(size=(n, 3))
        m /= np.linalg.norm(m, axis=1, keepdims=True)
        out.append(
            [
                pg.Contact.from_point_normal(a, b, "point_friction", mu)
                for a, b in zip(p, m, strict=True)
            ]
        )
    return out


#: The looser bracket of the relaxed epsilon column (``ferrari_canny(rel_gap=)``) [-].
RELAXED_GAP = 1e-4


def critical_friction(contacts: list[pg.Contact]) -> float | None:
    """The friction coefficient at which the grasp's exact gauge is 1 (bisection), or None."""

    def gauge(mu: float) -> float:
        tilted = [pg.Contact(c.oMc, c.contact_model, mu) for c in contacts]
        return pg.force_closure(tilted, cone="exact", tol=1e-14).gauge

    low, high = 1e-3, 20.0
    if not gauge(high) < 1.0 < gauge(low):
        return None
    for _ in range(60):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if gauge(middle) > 1.0 else (low, middle)
    return high


def timed(function, *args, **kwargs):
    start = time.perf_counter()
    value = function(*args, **kwargs)
    return value, 1e3 * (time.perf_counter() - start)


def as_arrays(cell: list[list[pg.Contact]]) -> tuple[np.ndarray, np.ndarray]:
    """The grasps of a cell as (B, n, 3) points and inward normals, for the batch functions."""
    points = np.array([[c.point for c in g] for g in cell])
    return points, np.array([[c.normal for c in g] for g in cell])


def batch_cell(cell: list[list[pg.Contact]], mu: float) -> dict:
    """score_grasps (closure, margin and epsilon) of a cell, exact (at both brackets) and
    pyramid: ``{cone: (scores, ms a grasp)}``."""
    points, normals = as_arrays(cell)
    batch = {}
    for name, cone, extra in (
        ("exact", "exact", {}),
        ("relaxed", "exact", {"rel_gap": RELAXED_GAP}),
        ("pyramid", "pyramid", {}),
    ):
        scores, ms = timed(
            pg.score_grasps, points, normals, mu=mu, cone=cone, object_radius=0.05, **extra
        )
        batch[name] = (scores, ms / len(cell))
    return batch


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grasps", type=int, default=30, help="grasps per cell")
    parser.add_argument("--json", action="store_true", help="print the numbers as a JSON line")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    # Warm every path once (kernels loaded, qhull imported) on a force-closure grasp of its own.
    warm = next(g for g in grasps(np.random.default_rng(99), 8, 0.8, 20) if pg.force_closure(g))
    for cone in ("exact", "pyramid"):
        pg.force_closure(warm, cone=cone)
        pg.ferrari_canny(warm, cone=cone)
    pg.ferrari_canny(warm, cone="exact", rel_gap=RELAXED_GAP)
    pg.ferrari_canny(warm, cone="pyramid", cone_edges=64)
    clarabel_gauge(warm)
    batch_cell([warm] * 2, 0.8)
    rows, agree = [], True
    closure_all, epsilon_ratio, relaxed_ratio, batch_ratio, batch_relaxed = [], [], [], [], []
    batch_exact_ms, batch_pyramid_ms = [], []
    for n in (3, 4, 8):
        for mu in (0.3, 0.8):
            exact_ms, socp_ms, pyramid_ms, eps_ms, eps8_ms, eps64_ms = [], [], [], [], [], []
            gap_ms = []
            closures = 0
            cell = grasps(rng, n, mu, args.grasps)
            # The batch on the same grasps: the exact one must give the one-grasp verdicts.
            batch = batch_cell(cell, mu)
            batch_exact_ms.append(batch["exact"][1])
            batch_pyramid_ms.append(batch["pyramid"][1])
            batch_ratio.append(batch["exact"][1] / batch["pyramid"][1])
            batch_relaxed.append(batch["relaxed"][1] / batch["pyramid"][1])
            for b, contacts in enumerate(cell):
                result, ms = timed(pg.force_closure, contacts, cone="exact")
                exact_ms.append(ms)
                agree &= bool(batch["exact"][0].is_force_closure[b] == result.is_force_closure)
                gauge, ms = timed(clarabel_gauge, contacts)
                socp_ms.append(ms)
                pyramid_ms.append(timed(pg.force_closure, contacts, cone="pyramid")[1])
                if abs(1.0 - gauge) > 1e-6 and result.status != "boundary":
                    agree &= result.is_force_closure == (gauge < 1.0)
                    if result.is_force_closure:
                        agree &= abs(result.margin - (1.0 - gauge)) < 1e-6
                if result.is_force_closure:
                    closures += 1
                    eps_ms.append(timed(pg.ferrari_canny, contacts, cone="exact")[1])
                    gap_ms.append(
                        timed(pg.ferrari_canny, contacts, cone="exact", rel_gap=RELAXED_GAP)[1]
                    )
                    eps8_ms.append(timed(pg.ferrari_canny, contacts, cone="pyramid")[1])
                    eps64_ms.append(
                        timed(pg.ferrari_canny, contacts, cone="pyramid", cone_edges=64)[1]
                    )
            closure_all += exact_ms
            row = {
                "contacts": n,
                "mu": mu,
                "closure": closures,
                "exact_closure_ms": float(np.median(exact_ms)),
                "exact_closure_ms_max": float(np.max(exact_ms)),
                "clarabel_ms": float(np.median(socp_ms)),
                "pyramid_closure_ms": float(np.median(pyramid_ms)),
                "batch_exact_ms": batch["exact"][1],
                "batch_exact_relaxed_ms": batch["relaxed"][1],
                "batch_pyramid_ms": batch["pyramid"][1],
            }
            if eps_ms:
                row |= {
                    "exact_epsilon_ms": float(np.median(eps_ms)),
                    "exact_epsilon_relaxed_ms": float(np.median(gap_ms)),
                    "pyramid8_epsilon_ms": float(np.median(eps8_ms)),
                    "pyramid64_epsilon_ms": float(np.median(eps64_ms)),
                }
                epsilon_ratio.append(np.median(eps_ms) / np.median(eps8_ms))
                relaxed_ratio.append(np.median(gap_ms) / np.median(eps8_ms))
            rows.append(row)
            print(
                f"{n} contacts, mu {mu}: {closures:2d}/{args.grasps} closure | closure "
                f"exact {row['exact_closure_ms']:6.2f} ms (max {row['exact_closure_ms_max']:6.1f})"
                f", Clarabel {row['clarabel_ms']:5.2f}, pyramid {row['pyramid_closure_ms']:5.2f}"
                + (
                    f" | epsilon exact {row['exact_epsilon_ms']:6.2f} ms "
                    f"({row['exact_epsilon_relaxed_ms']:5.2f} at rel_gap {RELAXED_GAP:g}), pyramid 8 "
                    f"{row['pyramid8_epsilon_ms']:5.2f}, 64 {row['pyramid64_epsilon_ms']:6.2f}"
                    if eps_ms
                    else ""
                )
                + f" | batch exact {row['batch_exact_ms']:6.2f} ms a grasp "
                f"({row['batch_exact_relaxed_ms']:5.2f} at rel_gap {RELAXED_GAP:g}), pyramid "
                f"{row['batch_pyramid_ms']:6.3f}"
            )
    boundary_ms, boundary_statuses = [], []
    for n in (4, 8):
        for contacts in grasps(rng, n, 0.5, max(3, args.grasps // 3)):
            mu = critical_friction(contacts)
            if mu is None:
                continue
            tilted = [pg.Contact(c.oMc, c.contact_model, mu) for c in contacts]
            result, ms = timed(pg.force_closure, tilted, cone="exact")
            boundary_ms.append(ms)
            boundary_statuses.append(result.status)
    closure_all += boundary_ms
    print(
        f"boundary (4 and 8 contacts at their critical friction): {len(boundary_ms)} grasps, "
        f"{boundary_statuses.count('boundary')} 'boundary', median {np.median(boundary_ms):.2f} ms"
        f" (max {np.max(boundary_ms):.1f})"
    )
    summary = {
        "exact_closure_ms_median": float(np.median(closure_all)),
        "boundary_closure_ms_max": float(np.max(boundary_ms)),
        "boundary_share": boundary_statuses.count("boundary") / len(boundary_statuses),
        "exact_closure_ms_max": float(np.max(closure_all)),
        "exact_epsilon_vs_pyramid": float(np.max(epsilon_ratio)),
        "exact_epsilon_relaxed_vs_pyramid": float(np.max(relaxed_ratio)),
        "batch_exact_ms_per_grasp_max": float(np.max(batch_exact_ms)),
        "batch_pyramid_ms_per_grasp_max": float(np.max(batch_pyramid_ms)),
        "batch_exact_vs_pyramid": float(np.max(batch_ratio)),
        "batch_exact_relaxed_vs_pyramid": float(np.max(batch_relaxed)),
        "verdicts_agree": bool(agree),
    }
    if args.json:
        print(json.dumps(summary))
    return summary


if __name__ == "__main__":
    # Time the compiled kernels, never their Python code (pingrasp.core._jit).
    os.environ.setdefault("PINGRASP_COMPILE", "always")
    main()
