"""The fixed grasps the peer scripts run their tools on, and the bookkeeping they share."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np

#: Friction coefficient and pyramid edges of every grasp.
MU, EDGES = 0.5, 8


def grasps() -> list[dict]:
    """The fixed grasps: random ones on a 5 cm sphere and a box, and the seed's rectangle."""
    rng = np.random.default_rng(2026)
    out = []
    for i in range(40):
        n = 3 + i % 3
        points = rng.normal(size=(n, 3))
        points *= 0.05 / np.linalg.norm(points, axis=1, keepdims=True)
        inward = -points / 0.05 + 0.3 * rng.normal(size=(n, 3))
        inward /= np.linalg.norm(inward, axis=1, keepdims=True)
        out.append({"name": f"sphere-{i}", "points": points, "inward_normals": inward})
    half = np.array([0.04, 0.03, 0.02])
    for i in range(20):
        n = 3 + i % 2
        faces = rng.choice(6, size=n, replace=False)
        points = rng.uniform(-half, half, size=(n, 3))
        inward = np.zeros((n, 3))
        for j, face in enumerate(faces):
            axis, sign = face % 3, (1.0 if face < 3 else -1.0)
            points[j, axis] = sign * half[axis]
            inward[j, axis] = -sign
        out.append({"name": f"box-{i}", "points": points, "inward_normals": inward})
    # The seed's rectangle: four fingers on a 10 x 6 cm rectangle's long sides, offset.
    points = np.array(
        [[0.02, 0.03, 0.0], [-0.02, 0.03, 0.0], [0.01, -0.03, 0.0], [-0.03, -0.03, 0]]
    )
    inward = np.array([[0, -1.0, 0], [0, -1.0, 0], [0, 1.0, 0], [0, 1.0, 0]])
    out.append({"name": "rectangle", "points": points, "inward_normals": inward})
    return out


def commit_of(source: Path) -> str:
    """The commit of a checkout (a work tree or a bare git directory)."""
    where = ["-C", str(source)] if (source / ".git").exists() else ["--git-dir", str(source)]
    done = subprocess.run(["git", *where, "rev-parse", "HEAD"], capture_output=True, text=True)
    return done.stdout.strip()


def read_source(source: Path, relative: str) -> str:
    """A file of a checkout, from its work tree or (a bare repository) from HEAD."""
    if (source / relative).exists():
        return (source / relative).read_text()
    done = subprocess.run(
        ["git", "--git-dir", str(source), "show", f"HEAD:{relative}"],
        capture_output=True,
        text=True,
        check=True,
    )
    return done.stdout


def write_json(data: dict, out: Path) -> None:
    """Write ``data`` to ``out`` through a temporary file in the same folder."""
    out.parent.mkdir(parents=True, exist_ok=True)
    temporary = out.with_name(out.name + ".tmp")
    temporary.write_text(json.dumps(data, indent=1) + "\n")
    os.replace(temporary, out)
