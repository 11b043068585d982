"""The metric-against-simulation benchmark: its statistics against brute force, and one small run."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from .scripts import load

bench = load("benchmarks/bench_predict.py")


def brute_auc(scores, labels):
    pos = [s for s, y in zip(scores, labels, strict=True) if y]
    neg = [s for s, y in zip(scores, labels, strict=True) if not y]
    wins = sum(1.0 if p > n else 0.5 if p == n else 0.0 for p, n in itertools.product(pos, neg))
    return wins / (len(pos) * len(neg))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 4), st.booleans()), min_size=2, max_size=30))
def test_roc_auc_is_the_pairwise_win_rate(pairs):
    scores = np.array([s for s, _ in pairs], dtype=float)
    labels = np.array([y for _, y in pairs])
    if labels.all() or not labels.any():
        assert np.isnan(bench.roc_auc(scores, labels))
    else:
        assert bench.roc_auc(scores, labels) == pytest.approx(brute_auc(scores, labels), abs=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 3), st.booleans()), min_size=1, max_size=40))
def test_top_decile_hold_rate_is_the_mean_over_random_tie_breaks(pairs):
    scores = np.array([s for s, _ in pairs], dtype=float)
    held = np.array([y for _, y in pairs], dtype=float)
    k = max(1, int(np.ceil(0.1 * len(scores))))
    rng = np.random.default_rng(0)
    draws = []
    for _ in range(400):  # brute force: shuffle, then a stable sort by score
        order = rng.permutation(len(scores))
        top = order[np.argsort(-scores[order], kind="stable")[:k]]
        draws.append(held[top].mean())
    assert bench.top_decile_hold_rate(scores, held) == pytest.approx(np.mean(draws), abs=0.08)


def test_a_small_run_ends_with_the_json_the_readme_quotes(capsys):
    bench.main(
        [
            "--grasps",
            "3",
            "--hands",
            "three_finger",
            "--objects",
            "sphere",
            "--workers",
            "1",
            "--duration",
            "0.05",
            "--json",
        ]
    )
    last = capsys.readouterr().out.strip().splitlines()[-1]
    result = json.loads(last)
    assert {"grasps", "held_rate", "auc_epsilon", "auc_closure", "s_per_grasp"} <= set(result)
    assert result["grasps"] > 0 and 0.0 <= result["held_rate"] <= 1.0
    assert set(result["auc"]) == set(bench.METRICS)
