"""The force benchmark, small: every cell's verdicts and force norms agree with a daqp loop written
independently, the infeasible cells are certified by the kernels (none is left to proxsuite), and
the worst cell is the one reported."""

from __future__ import annotations

import json

from .scripts import load

bench = load("benchmarks/bench_forces.py")


def test_small_run_agrees_with_the_daqp_loop_on_every_cell(capsys):
    bench.main(["--grasps", "12", "--repeats", "1", "--json"])
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    cells = result["cells"]
    assert result["agree"] and all(c["agree"] for c in cells)
    assert {c["kind"] for c in cells} == {"feasible", "infeasible"}
    assert {(c["object"], c["contacts"]) for c in cells} >= {
        (o, n) for o in ("sphere", "box") for n in (3, 4, 8)
    }
    assert all(c["not_by_the_kernel"] == 0 for c in cells if c["kind"] == "infeasible")
    assert result["forces_vs_daqp_min"] == min(c["speed_up"] for c in cells)
