"""The robust-quality benchmark, small: robust_quality and its baseline (one ConvexHull per
perturbed sample, written independently) agree on every verdict and on the epsilon means."""

from __future__ import annotations

import json

from .scripts import load

bench = load("benchmarks/bench_robust.py")


def test_small_run_agrees_with_the_qhull_loop(capsys):
    bench.main(["--grasps", "6", "--baseline", "3", "--json"])
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["agree_3_contacts"] and result["agree_4_contacts"]
    assert all(result[f"ms_per_grasp_{n}_contacts"] > 0 for n in (3, 4))
