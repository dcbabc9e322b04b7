"""The L2 worst-direction search compiled (graspplan.quality.epsilon.l2_kernels) against the
reference path (Clarabel tangent-plane steps), side by side in one run, on the same grasps.

    python benchmarks/bench_l2_search.py [--grasps 8] [--contacts 3,4,6,10] [--repeats 3]

Random force-closure grasps on the ellipsoid (1, 1.5, 2), PCWF mu 0.6 (and FPC, 7 contacts),
torque scale 1.5; per row: the median time of one whole search (``worst_direction``: screening,
race, polish) on each path (the fastest of ``--repeats``), their ratio, how many values agree to
1e-9 relative or come out lower on the compiled path (a lower value is a better upper bound on r:
a minimum the reference's race missed), the largest compiled stationarity ``|G x* - h d|``.
Then the paper's Example 1 (g1, one start) whole, warm, on each path. Not part of the test command.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from epsilon_helpers import closed_grasp  # noqa: E402

from graspplan.quality.epsilon import worst_direction as wd  # noqa: E402
from graspplan.quality.epsilon.support_function import SupportFunction  # noqa: E402


def _timed(contacts, compiled: bool, repeats: int):
    wd.COMPILED = compiled
    try:
        best, worst = float("inf"), None
        for _ in range(repeats):
            began = time.perf_counter()
            worst = wd.worst_direction(SupportFunction(contacts, "l2"))
            best = min(best, time.perf_counter() - began)
        return best, worst
    finally:
        wd.COMPILED = True


def _example1(compiled: bool) -> tuple[float, float]:
    import yaml

    from graspplan.optimize import run_job
    from graspplan.spec import parse_job

    file = ROOT / "configs" / "example1_max_transfer.yaml"
    wd.COMPILED = compiled
    try:
        job = parse_job(yaml.safe_load(file.read_text()), str(file))
        began = time.perf_counter()
        run = run_job(job, str(file), file.parent)
        return time.perf_counter() - began, run.document["grasps"][0]["quality"]["value"]
    finally:
        wd.COMPILED = True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--grasps", type=int, default=8)
    parser.add_argument("--contacts", default="3,4,6,10")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    rows = [("pcwf", int(k)) for k in args.contacts.split(",")] + [("fpc", 7)]
    _timed(closed_grasp("pcwf", 3), True, 1)  # the kernels loaded before any timing
    print("| contacts | compiled ms | reference ms | ratio | same | lower | higher | max stationarity |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for model, count in rows:
        fast, slow, same, lower, higher, stationarity = [], [], 0, 0, 0, 0.0
        for seed in range(args.grasps):
            contacts = closed_grasp(model, count, seed=seed)
            t_compiled, compiled = _timed(contacts, True, args.repeats)
            t_reference, reference = _timed(contacts, False, args.repeats)
            fast.append(t_compiled)
            slow.append(t_reference)
            if abs(compiled.value - reference.value) <= 1e-9 * reference.value:
                same += 1
            elif compiled.value < reference.value:
                lower += 1
            else:
                higher += 1
            stationarity = max(stationarity, compiled.stationarity)
        a, b = statistics.median(fast) * 1e3, statistics.median(slow) * 1e3
        print(f"| {count} {model.upper()} | {a:.2f} | {b:.2f} | {a / b:.3f} | {same} | {lower} | {higher} | {stationarity:.1e} |")
    _example1(True)  # warm both paths' imports
    for compiled in (True, False, True, False):
        seconds, value = _example1(compiled)
        print(f"Example 1 whole, warm, {'compiled' if compiled else 'reference'} L2 path: {seconds:.2f} s, g1 {value:.6f}")


if __name__ == "__main__":
    main()
