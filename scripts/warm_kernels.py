"""Compile pingrasp's numba kernels once, into the environment's cache, for the inputs users bring.

    python scripts/warm_kernels.py

The first call of each compiled kernel in a fresh environment compiles it (tens of seconds, longer
under a tracer such as coverage); the machine code is then cached beside the package and loaded by
every later process. ``.ci/run`` runs this before the tests so that compilation happens once,
untraced, instead of inside the first test (and inside subprocesses under coverage) that needs
each kernel. Nothing here is asserted: the tests check the numbers.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import pingrasp as pg

# Compile on first use (pingrasp.core._jit), whatever the work.
os.environ["PINGRASP_COMPILE"] = "always"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.parse_args()
    start = time.monotonic()
    rng = np.random.default_rng(0)
    for n in (3, 4):
        points = rng.normal(size=(40, n, 3))
        points *= 0.05 / np.linalg.norm(points, axis=2, keepdims=True)
        normals = -points / 0.05 + 0.3 * rng.normal(size=points.shape)
        normals /= np.linalg.norm(normals, axis=2, keepdims=True)
        # batch closure, parallel epsilon; serial, Minkowski
        pg.score_grasps(points, normals, mu=0.8, cone="pyramid")
        pg.score_grasps(points[:2], normals[:2], mu=0.8, cone="pyramid", norm="Linf")
        pg.score_grasps(points[:8], normals[:8], mu=0.8)  # the exact cones' batch
        pg.batch_optimal_contact_forces(points, normals, [0, 0, -9.81, 0, 0, 0], mu=0.8)
        contacts = [
            pg.Contact.from_point_normal(p, m, "point_friction", 0.8)
            for p, m in zip(points[0], normals[0], strict=True)
        ]
        pg.force_closure(contacts)
        pg.force_closure(contacts, cone="pyramid")
        pg.force_closure(contacts, cone="pyramid", solver="proxsuite")  # the certifier alone
        pg.ferrari_canny(contacts)
        pg.ferrari_canny(contacts, cone="pyramid")
        pg.optimal_contact_forces(contacts, [0, 0, -9.81, 0, 0, 0])
    # Forces that cannot exist (3 contacts at mu 0.3 rarely hold a weight): the infeasibility
    # certificate's kernel, for a batch and for one grasp.
    batch = pg.batch_optimal_contact_forces(points, normals, [0, 0, -9.81, 0, 0, 0], mu=0.3)
    for b in np.flatnonzero(~batch.feasible)[:1]:
        contacts = [
            pg.Contact.from_point_normal(p, m, "point_friction", 0.3)
            for p, m in zip(points[b], normals[b], strict=True)
        ]
        pg.optimal_contact_forces(contacts, [0, 0, -9.81, 0, 0, 0])
    scene = pg.load_scene("cylinder")
    grasp = scene.close_hand()
    pg.ferrari_canny(grasp.contacts, object_radius=scene.object_radius)
    where = pg.__file__.rsplit("/", 2)[0]
    print(f"pingrasp's kernels ({where}) compiled and cached in {time.monotonic() - start:.0f} s")


if __name__ == "__main__":
    main()
