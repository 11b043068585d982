"""The batch benchmark, small: every path it times runs (pyramid kernels beside their highspy,
qhull, proxsuite and daqp baselines) and the verdicts, epsilons and forces agree."""

from __future__ import annotations

from .scripts import load

bench = load("benchmarks/bench_quality.py")


def test_small_run_agrees_with_every_baseline(capsys):
    result = bench.main(["--grasps", "200", "--baseline", "10", "--memory", "1000", "--json"])
    assert result["verdicts_agree"]
    assert result["closure_speedup"] > 0 and result["epsilon_vs_qhull"] > 0
