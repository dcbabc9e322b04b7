"""The certified global search (docs/global.md): time and boxes to reach gaps 1e-2 and 1e-3, side by
side with the 64-start multi-start search in the same run, and how often the starts found the
certified optimum.

    python benchmarks/bench_global.py [--time-limit 30] [--quick] [--radius]

For each case the table gives, per gap, the branch and bound **from the multi-start incumbent** (as
``method: global`` runs it), **from no incumbent** (its boxes' centres and the flows it starts
there are its only incumbents), and **from no incumbent without flows** (the box centres alone:
the bound's own strength): boxes, seconds, proven, and the ratio of its time to the 64-start
multi-start search's. ``found`` is how many of the 64 starts ended within the gap of the
certified lower bound. ``batched`` compares the vectorised bound (64 boxes a call) with one box a
call on the first case (same boxes, same bounds).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from graspplan.flow import FlowSettings
from graspplan.global_search import search as global_search
from graspplan.global_search.search import run_global
from graspplan.multistart import run_starts, start_samples
from graspplan.problem import build_problem
from graspplan.spec import parse_job

SPHERE = {"sphere": {"radius": 1.0}}
ELLIPSOID = {"ellipsoid": {"radii": [1.0, 1.0, 3.0]}}
SUPERQUADRIC = {"superquadric": {"radii": [1.0, 1.5, 2.0], "exponents": [0.5, 0.7]}}
CASES = (
    ("sphere, 3 pcwf, P5", SPHERE, 3, "pcwf", "simplified_analytic_center"),
    ("sphere, 3 pcwf, P4", SPHERE, 3, "pcwf", "simplified_max_transfer"),
    ("ellipsoid (1,1,3), 2 sfce, P5", ELLIPSOID, 2, "sfce", "simplified_analytic_center"),
    ("ellipsoid (1,1,3), 3 pcwf, P5", ELLIPSOID, 3, "pcwf", "simplified_analytic_center"),
    ("ellipsoid (1,1,3), 3 pcwf, P4", ELLIPSOID, 3, "pcwf", "simplified_max_transfer"),
    ("superquadric, 2 sfce, P4", SUPERQUADRIC, 2, "sfce", "simplified_max_transfer"),
    ("superquadric, 3 pcwf, P5", SUPERQUADRIC, 3, "pcwf", "simplified_analytic_center"),
)


#: epsilon_l1 (E) and max_normal_force (G2): the radius bounds (``--radius``)
RADIUS_CASES = (
    ("sphere, 2 sfce, E", SPHERE, 2, "sfce", "epsilon_l1"),
    ("sphere, 2 sfce, G2", SPHERE, 2, "sfce", "max_normal_force"),
    ("sphere, 3 pcwf, E", SPHERE, 3, "pcwf", "epsilon_l1"),
    ("sphere, 3 pcwf, G2", SPHERE, 3, "pcwf", "max_normal_force"),
    ("ellipsoid (1,1,3), 2 sfce, E", ELLIPSOID, 2, "sfce", "epsilon_l1"),
    ("ellipsoid (1,1,3), 2 sfce, G2", ELLIPSOID, 2, "sfce", "max_normal_force"),
    ("superquadric, 2 sfce, E", SUPERQUADRIC, 2, "sfce", "epsilon_l1"),
    ("superquadric, 2 sfce, G2", SUPERQUADRIC, 2, "sfce", "max_normal_force"),
)


def problem_of(obj, count, model, quality):
    contacts = {"count": count, "model": model, "mu": 0.5}
    if model == "sfce":
        contacts["torsion_mu"] = 0.1
    return build_problem(parse_job({"object": obj, "contacts": contacts, "quality": quality}))


def radius_main(time_limit: float, quick: bool) -> None:
    """The radius functions: per case and gap, from the 64-start incumbent and from none (box
    centres, the flows started there and their brackets), with the bounds the run reached in the
    quality's own sense; then, on the sphere with three fingers, the bound's directions inherited
    from the parent (lazy: a child is solved only when they do not close it) against every box
    solved."""
    settings = FlowSettings()
    cases = RADIUS_CASES[:2] if quick else RADIUS_CASES
    print("| case | gap | from | boxes | centre solves | brackets | seconds | proven (bounds reached) | found (of 64) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for label, obj, count, model, quality in cases:
        problem = problem_of(obj, count, model, quality)
        sign = problem.quality.loss_sign()
        began = time.perf_counter()
        results = run_starts(problem, start_samples(problem, 64, 0), settings, record=False)
        multistart = time.perf_counter() - began
        good = [r for r in results if r.ok and math.isfinite(r.flow.evaluation.value)]
        losses = np.array([sign * r.flow.evaluation.value for r in good])
        best = min(good, key=lambda r: sign * r.flow.evaluation.value)
        for gap in (1e-2, 1e-3):
            for start, value, sample in (("64 starts", sign * best.flow.evaluation.value, best.flow.sample), ("none", math.inf, None)):
                outcome = run_global(problem, value, sample, gap, time_limit, settings)
                record = outcome.record()
                tolerance = gap * max(1.0, abs(outcome.upper))
                found = int((losses <= outcome.lower + tolerance).sum()) if outcome.proven else "-"
                reached = f"{outcome.proven} ([{record['lower']:.6g}, {record['upper']:.6g}], gap {outcome.gap:.2g})"
                print(f"| {label} | {gap:g} | {start} | {outcome.boxes} | {outcome.solves} | {outcome.brackets} | "
                      f"{outcome.seconds:.2f} | {reached} | {found} |", flush=True)
        print(f"| {label} | | 64-start multi-start: {multistart:.1f} s | | | | | | |", flush=True)
    label, obj, count, model, quality = RADIUS_CASES[2]
    problem = problem_of(obj, count, model, quality)
    a = 2 * math.pi / 3  # the symmetric grasp: three fingers 120 degrees apart on a great circle
    sample = problem.surface.project(np.array([[1.0, 0, 0], [math.cos(a), 0, math.sin(a)], [math.cos(2 * a), 0, math.sin(2 * a)]]))
    value = -problem.quality.solve(problem.contacts(sample))[0]
    for inherit in (True, False):
        saved, global_search.INHERIT = global_search.INHERIT, inherit
        try:
            outcome = run_global(problem, value, sample, 5e-2, time_limit, settings, polish=False)
        finally:
            global_search.INHERIT = saved
        print(f"\n{label}, from the symmetric grasp, gap 5e-2, no flows, directions "
              f"{'inherited' if inherit else 'not inherited'}: {outcome.boxes} boxes, {outcome.solves} centre solves, "
              f"{outcome.seconds:.2f} s, proven {outcome.proven}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--time-limit", type=float, default=30.0)
    parser.add_argument("--quick", action="store_true", help="the first two cases only")
    parser.add_argument("--radius", action="store_true", help="epsilon_l1 and max_normal_force (the radius bounds)")
    args = parser.parse_args()
    if args.radius:
        radius_main(args.time_limit, args.quick)
        return
    settings = FlowSettings()
    cases = CASES[:2] if args.quick else CASES
    print("| case | gap | from | boxes | seconds | proven | time / multi-start | found (of 64) |")
    print("|---|---|---|---|---|---|---|---|")
    for label, obj, count, model, quality in cases:
        problem = problem_of(obj, count, model, quality)
        began = time.perf_counter()
        results = run_starts(problem, start_samples(problem, 64, 0), settings, record=False)
        multistart = time.perf_counter() - began
        good = [r for r in results if r.ok and math.isfinite(r.flow.evaluation.value)]
        values = np.array([r.flow.evaluation.value for r in good])
        best = min(good, key=lambda r: r.flow.evaluation.value)
        for gap in (1e-2, 1e-3):
            variants = (
                ("64 starts", best.flow.evaluation.value, best.flow.sample, True),
                ("none", math.inf, None, True),
                ("none, no flows", math.inf, None, False),
            )
            for start, value, sample, polish in variants:
                outcome = run_global(problem, value, sample, gap, args.time_limit, settings, polish=polish)
                tolerance = gap * max(1.0, abs(outcome.upper))
                found = int((values <= outcome.lower + tolerance).sum()) if outcome.proven else "-"
                print(f"| {label} | {gap:g} | {start} | {outcome.boxes} | {outcome.seconds:.2f} | {outcome.proven} "
                      f"| {outcome.seconds / multistart:.2f} (multi-start {multistart:.1f} s) | {found} |")
    label, obj, count, model, quality = CASES[1]
    problem = problem_of(obj, count, model, quality)
    timings = {}
    for batch in (global_search.BATCH, 1):
        saved, global_search.BATCH = global_search.BATCH, batch
        try:
            outcome = run_global(problem, math.inf, None, 1e-2, args.time_limit, settings, polish=False)
        finally:
            global_search.BATCH = saved
        timings[batch] = (outcome.seconds, outcome.boxes)
    (fast, boxes_fast), (slow, boxes_slow) = timings[global_search.BATCH], timings[1]
    print(f"\nbatched bound on {label}, gap 1e-2: {fast:.2f} s ({boxes_fast} boxes) against one box a call "
          f"{slow:.2f} s ({boxes_slow} boxes): {slow / fast:.1f}x")


if __name__ == "__main__":
    main()
