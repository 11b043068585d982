"""Run Dex-Net's own epsilon (``ferrari_canny_L1``) on a fixed set of grasps and record the numbers.

Dex-Net is not on PyPI and its package pulls in meshes, SDFs and a robot stack, so this script loads
its two files, ``src/dexnet/grasping/contacts.py`` and ``quality.py``, unmodified, with stand-ins
for the imports that the epsilon never reaches (meshpy, autolab_core, skimage, sklearn, plotting),
and gives ``Contact3D`` a graspable whose signed-distance field answers with the grasp's own
outward normals. Dex-Net's code then builds the friction cones (``Contact3D.friction_cone``, with
its ``tangents(align_axes=True)``), the torques and the grasp matrix, and measures epsilon with its
per-facet cvxopt QPs on pyhull's hull, through ``PointGraspMetrics3D.grasp_quality``.

Usage (the peer's code is never part of pingrasp; fetch it yourself)::

    git clone https://github.com/BerkeleyAutomation/dex-net /tmp/dex-net
    python -m venv /tmp/peer && /tmp/peer/bin/pip install numpy scipy cvxopt pyhull
    /tmp/peer/bin/python scripts/peers/dexnet.py --source /tmp/dex-net \\
        --out tests/data/peers/dexnet.json

The grasps and their inputs are written beside the numbers, so the test reads one file.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import tempfile
import types
from pathlib import Path

import numpy as np
from grasps import EDGES, MU, commit_of, grasps, read_source, write_json


def _stub(name: str, **attributes) -> types.ModuleType:
    module = types.ModuleType(name)
    module.__dict__.update(attributes)
    sys.modules[name] = module
    return module


def load_dexnet(source: Path):
    """contacts.py and quality.py of a Dex-Net checkout (a work tree or a bare git directory)."""

    class PointGrasp:
        pass

    class GraspableObject3D:
        pass

    class GraspQualityConfig(dict):
        def __getattr__(self, key):
            return self[key]

        def __setattr__(self, key, value):
            self[key] = value

    class Anything:
        def __getattr__(self, name):
            return Anything()

        def __call__(self, *args, **kwargs):
            return Anything()

    for name in ("meshpy", "meshpy.obj_file", "meshpy.sdf_file", "mayavi", "mayavi.mlab"):
        _stub(name, **{"obj_file": Anything(), "sdf_file": Anything(), "mlab": Anything()})
    _stub("IPython")
    _stub("autolab_core", RigidTransform=Anything)
    _stub("skimage")
    _stub("skimage.restoration", denoise_bilateral=Anything())
    _stub("sklearn")
    _stub("sklearn.decomposition", PCA=Anything)
    _stub("matplotlib", pyplot=Anything())
    _stub("matplotlib.pyplot")
    _stub("mpl_toolkits")
    _stub("mpl_toolkits.mplot3d", Axes3D=Anything)
    _stub("dexnet")
    _stub("dexnet.constants", NO_CONTACT_DIST=0.002, WIN_DIST_LIM=0.02)
    grasping = _stub(
        "dexnet.grasping",
        PointGrasp=PointGrasp,
        GraspableObject3D=GraspableObject3D,
        GraspQualityConfig=GraspQualityConfig,
    )
    folder = Path(tempfile.mkdtemp())
    for name in ("contacts", "quality"):
        relative = f"src/dexnet/grasping/{name}.py"
        text = read_source(source, relative)
        (folder / f"{name}.py").write_text(text)
        spec = importlib.util.spec_from_file_location(
            f"dexnet.grasping.{name}", folder / f"{name}.py"
        )
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module
        spec.loader.exec_module(module)
        setattr(grasping, name, module)
    return grasping


def run(source: Path) -> dict:
    dexnet = load_dexnet(source)
    Contact3D = dexnet.contacts.Contact3D
    Metrics = dexnet.quality.PointGraspMetrics3D

    class Field:
        """A signed-distance field that answers with one contact's outward normal."""

        def __init__(self, outward):
            self.outward = outward

        def transform_pt_obj_to_grid(self, point, direction=False):
            return point

        def transform_pt_grid_to_obj(self, point, direction=False):
            return point

        def on_surface(self, point):
            return True, 0.0

        def surface_normal(self, point):
            return self.outward

    class Graspable(dexnet.GraspableObject3D):
        def __init__(self, contacts_outward, half_extent):
            self.fields = contacts_outward
            self.half_extent = half_extent
            self.mesh = types.SimpleNamespace(bounding_box=lambda: (-half_extent, half_extent))

        def moment_arm(self, point):
            return point  # the centre of mass at the object origin

    class Grasp(dexnet.PointGrasp):
        def __init__(self, contacts):
            self.contacts = contacts

        def close_fingers(self, obj, check_approach=False, vis=False):
            return True, self.contacts

    results = []
    for grasp in grasps():
        half_extent = np.full(3, 0.05)
        graspable = Graspable(None, half_extent)
        contacts = []
        for p, n in zip(grasp["points"], grasp["inward_normals"], strict=True):
            graspable.sdf = Field(-np.asarray(n, dtype=float))
            contacts.append(Contact3D(graspable, np.asarray(p, dtype=float)))
        params = dexnet.GraspQualityConfig(
            quality_method="ferrari_canny_L1",
            friction_coef=MU,
            num_cone_faces=EDGES,
            soft_fingers=False,
            check_approach=False,
            all_contacts_required=True,
        )
        quality = Metrics.grasp_quality(Grasp(contacts), graspable, params)
        results.append(
            {
                "name": grasp["name"],
                "points": np.asarray(grasp["points"]).tolist(),
                "inward_normals": np.asarray(grasp["inward_normals"]).tolist(),
                "torque_scaling": float(params.torque_scaling),
                "epsilon": float(quality),
            }
        )
    return {"mu": MU, "cone_edges": EDGES, "grasps": results}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--source", type=Path, required=True, help="a Dex-Net checkout or git dir")
    parser.add_argument("--out", type=Path, required=True, help="the JSON file to write")
    args = parser.parse_args()
    data = run(args.source)
    data = {
        "peer": "BerkeleyAutomation/dex-net",
        "commit": commit_of(args.source),
        "files": ["src/dexnet/grasping/contacts.py", "src/dexnet/grasping/quality.py"],
        "ran_with": {"numpy": np.__version__, "python": sys.version.split()[0]},
        **data,
    }
    write_json(data, args.out)
    print(f"{len(data['grasps'])} grasps -> {args.out}")


if __name__ == "__main__":
    main()
