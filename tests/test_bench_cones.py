"""The exact-cone benchmark, small: it runs every cell, its exact batch gives the one-grasp
verdicts, and pingrasp agrees with Clarabel (the benchmark's own checks)."""

from __future__ import annotations

from .scripts import load

bench = load("benchmarks/bench_cones.py")


def test_small_run_agrees_with_clarabel_and_the_one_grasp_functions(capsys):
    result = bench.main(["--grasps", "3", "--json"])
    assert result["verdicts_agree"] and result["boundary_share"] == 1.0
    assert result["batch_exact_ms_per_grasp_max"] > result["batch_pyramid_ms_per_grasp_max"] > 0
