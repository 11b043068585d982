"""The closing benchmark, small: its from-scratch baseline reaches close_hand's configurations,
and the rates it reports are the ones it measured."""

from __future__ import annotations

from .scripts import load

bench = load("benchmarks/bench_closing.py")


def test_small_run_agrees_with_its_baseline(capsys):
    result = bench.main(
        ["--poses", "2", "--repeat", "1", "--hands", "three_finger", "--objects", "box", "--json"]
    )
    assert result["max_q_difference"] <= 1e-9
    rate, baseline = result["closed_per_s_three_finger"], result["baseline_per_s_three_finger"]
    assert rate > 0 and baseline > 0
    assert abs(result["speedup_three_finger"] - rate / baseline) <= 1e-12 * rate / baseline
    assert '"closed_per_s_three_finger"' in capsys.readouterr().out
