"""Loading and closing each shipped hand on each shipped object: times, printed (not asserted).

    python benchmarks/bench_scene.py [--repeat 5] [--json]

Beside each, the baseline a user would otherwise run: Pinocchio's URDF parse of the same hand alone
(``pin.buildModelsFromUrdf``), measured in the same run.
"""

from __future__ import annotations

import argparse
import json
import time

import pinocchio as pin

import pingrasp as pg
from pingrasp.scene.hands import SHIPPED_HANDS, load_hand
from pingrasp.scene.scene import SHIPPED_OBJECTS


def best_of(repeat: int, call) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        out = call()
        best = min(best, time.perf_counter() - start)
    return best, out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--json", action="store_true", help="end with one JSON line")
    args = parser.parse_args(argv)
    rows = []
    print(
        f"{'hand':>13} {'object':>9} {'urdf [ms]':>10} {'load [ms]':>10} {'close [ms]':>11} "
        f"{'contacts':>9} {'closure':>8}"
    )
    for hand_name in SHIPPED_HANDS:
        hand = load_hand(hand_name)
        dirs = [str(p) for p in list(hand.source.parents)[:6]]
        urdf, _ = best_of(
            args.repeat,
            lambda h=hand, d=dirs: pin.buildModelsFromUrdf(str(h.source), package_dirs=d),
        )
        for obj in SHIPPED_OBJECTS:
            try:
                load, scene = best_of(
                    args.repeat, lambda o=obj, h=hand_name: pg.load_scene(o, hand=h)
                )
            except pg.PingraspError as exc:  # e.g. an object too large for the gripper
                print(f"{hand_name:>13} {obj:>9} refused: {exc}")
                rows.append({"hand": hand_name, "object": obj, "refused": str(exc)})
                continue
            close, grasp = best_of(args.repeat, scene.close_hand)
            verdict = pg.force_closure(grasp.contacts).status if grasp.contacts else "no contact"
            rows.append(
                {
                    "hand": hand_name,
                    "object": obj,
                    "urdf_ms": 1e3 * urdf,
                    "load_ms": 1e3 * load,
                    "close_ms": 1e3 * close,
                    "contacts": len(grasp.contacts),
                    "closure": verdict,
                }
            )
            print(
                f"{hand_name:>13} {obj:>9} {1e3 * urdf:10.1f} {1e3 * load:10.1f} {1e3 * close:11.1f} "
                f"{len(grasp.contacts):9d} {verdict:>8}"
            )
    if args.json:
        print(json.dumps(rows))


if __name__ == "__main__":
    main()
