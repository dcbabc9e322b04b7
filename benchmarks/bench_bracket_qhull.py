"""The L1 bracket where Qhull builds its polytopes (4, 5 and 7 PCWF contacts): medians and tails,
against a baseline tree in the same run.

    python benchmarks/bench_bracket_qhull.py [--baseline main] [--seeds 7 11 31] [--grasps 8]

Per seed, one generator draws ``--grasps`` random force-closure grasps for each of 4, 5 and 7
contacts and mu 0.3, 0.6 and 1.0 (``bench_bracket.closed_grasps``: the ellipsoid 1 x 1.5 x 2,
worst value above 0.02), so a seed gives 72 grasps and the default 216; the tests' regression cases
(``tests/test_bracket.py``) are among them. Each tree runs in its own process (``PYTHONPATH`` set
to it: this checkout, and ``--baseline REF`` extracted with ``git archive`` as ``bench_speed.py``
does), the trees alternating seed by seed. Per grasp the best of 2 brackets (after one untimed: the
kernels loaded). Columns per contact count: median, 90th percentile, largest and total
milliseconds, and how many brackets ended wider than 1e-3 (the issue's width) and the widest.
Not part of the test command.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

from bench_speed import run_probe, trees_under_test  # (this script's folder is on sys.path)

SCRIPT = Path(__file__).resolve()
COUNTS = (4, 5, 7)
FRICTIONS = (0.3, 0.6, 1.0)


def _probe(seed: int, grasps: int) -> dict:
    import numpy as np

    from bench_bracket import closed_grasps

    from graspplan.quality.epsilon.bracket import bracket
    from graspplan.quality.epsilon.support_function import SupportFunction
    from graspplan.quality.epsilon.worst_direction import worst_direction

    rng = np.random.default_rng(seed)
    out = {}
    for count in COUNTS:
        times, widths = [], []
        for mu in FRICTIONS:
            for contacts in closed_grasps(count, grasps, rng, mu):
                support = SupportFunction(contacts, "l1", compiled=True)
                worst = worst_direction(support)
                bracket(support, worst)
                best = float("inf")
                for _ in range(2):
                    began = time.perf_counter()
                    found = bracket(support, worst)
                    best = min(best, time.perf_counter() - began)
                times.append(best)
                widths.append((found.upper - found.lower) / found.upper)
        out[count] = {"times": times, "widths": widths}
    return out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="main", help="git ref of the baseline, or 'none'")
    parser.add_argument("--seeds", type=int, nargs="+", default=[7, 11, 31])
    parser.add_argument("--grasps", type=int, default=8, help="grasps per contact count and friction, per seed")
    parser.add_argument("--probe", nargs=2, type=int, metavar=("SEED", "GRASPS"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.probe:
        print(json.dumps(_probe(*args.probe)))
        return
    import numpy as np

    trees = trees_under_test(args.baseline)
    load = os.getloadavg()
    gathered = {name: {count: {"times": [], "widths": []} for count in COUNTS} for name in trees}
    for seed in args.seeds:
        for name, tree in trees.items():
            for count, found in run_probe(tree, SCRIPT, seed, args.grasps).items():
                for key in ("times", "widths"):
                    gathered[name][count][key] += found[key]
    print(f"\nMachine: {os.cpu_count()} cores; load {load[0]:.1f} at the start, {os.getloadavg()[0]:.1f} at the end; "
          f"seeds {args.seeds}, {args.grasps} grasps per contact count and friction per seed; baseline: {args.baseline}.\n")  # fmt: skip
    print("| contacts | tree | grasps | median ms | p90 ms | max ms | total s | wider than 1e-3 | widest |")
    print("|---:|---|---:|---:|---:|---:|---:|---:|---:|")
    for count in COUNTS:
        for name in trees:
            times = np.array(gathered[name][count]["times"]) * 1e3
            widths = np.array(gathered[name][count]["widths"])
            print(f"| {count} | {name} | {len(times)} | {np.median(times):.1f} | {np.quantile(times, 0.9):.0f} | {times.max():.0f} | "
                  f"{times.sum() / 1e3:.2f} | {int(np.sum(widths > 1e-3))} | {widths.max():.1e} |")  # fmt: skip


if __name__ == "__main__":
    main()
