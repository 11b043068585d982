"""The simulation-speed benchmark, small: both engines run the three-finger box and the numbers
it reports are the ones it measured."""

from __future__ import annotations

from .scripts import load

bench = load("benchmarks/bench_sim.py")


def test_small_run_times_both_engines_and_profiles_the_pinocchio_one(capsys):
    result = bench.main(["--scenes", "three_finger_box", "--push-duration", "0.2", "--json"])
    pinocchio = result["sim_s_per_simulated_s_three_finger_box_pinocchio"]
    mujoco = result["sim_s_per_simulated_s_three_finger_box_mujoco"]
    assert pinocchio > 0 and mujoco > 0
    assert result["pinocchio_vs_mujoco_three_finger_box"] == pinocchio / mujoco
    shares = [share for _, share in result["profile_three_finger_box"]]
    assert len(shares) == bench.TOP and shares == sorted(shares, reverse=True) and sum(shares) <= 1
    assert '"push_duration": 0.2' in capsys.readouterr().out
