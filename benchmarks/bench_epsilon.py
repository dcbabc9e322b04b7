"""Exact epsilon against the field's ConvexHull epsilon, Examples 1-2, 64 starts, cost vs contacts.

    python benchmarks/bench_epsilon.py [--grasps 10] [--starts 64] [--workers 2]

Prints tables. Side by side in the same run, on the same random force-closure grasps (ellipsoid
1 x 1.5 x 2, PCWF, mu = 0.6, torque scale 1.5): exact ``epsilon_l1`` (closed-form support function,
tangent-plane SOCP iteration) against the Ferrari-Canny L1 epsilon on m-edge inscribed pyramids
by scipy ConvexHull (m = 8, 16, 32), time per grasp and median error relative to the exact value;
"certified gap" is the median relative width of the exact value's bracket.
Targets (issue 3): exact epsilon_l1 for 3 contacts in at most half the time of the 8-edge hull,
error <= 1e-6; Example 1 from the paper's start under 1 s; 64-start max_normal_force under 10 s
on 2 cores; cost growing linearly with the number of contacts (3 to 16).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from graspplan import quality
from graspplan.contacts import ContactSet
from graspplan.flow import FlowSettings, gradient_flow
from graspplan.multistart import run_starts, start_samples
from graspplan.problem import build_problem, initial_sample
from graspplan.quality.epsilon.bracket import bracket
from graspplan.quality.epsilon.inscribed import pyramid_epsilon
from graspplan.quality.epsilon.support_function import SupportFunction
from graspplan.quality.epsilon.worst_direction import worst_direction
from graspplan.spec import load_job
from graspplan.surfaces import Ellipsoid

ROOT = Path(__file__).resolve().parents[1]


def closed_grasps(count, number, rng):
    """``number`` random force-closure grasps of ``count`` PCWF contacts."""
    surface = Ellipsoid([1.0, 1.5, 2.0])
    grasps = []
    while len(grasps) < number:
        sample = surface.random(rng, count)
        contacts = ContactSet.uniform(sample.points, sample.normals, "pcwf", mu=0.6, torque_scale=1.5)
        if worst_direction(SupportFunction(contacts, "l1")).value > 0.02:
            grasps.append(contacts)
    return grasps


def timed(function, items):
    began = time.perf_counter()
    values = [function(item) for item in items]
    return (time.perf_counter() - began) / len(items), np.array(values)


def hull_table(number, rng):
    print("exact epsilon_l1 vs ConvexHull epsilon on m-edge pyramids (per grasp)")
    print(f"{'contacts':>9}{'exact ms':>10}{'certified gap':>15}" + "".join(f"{f'hull{m} ms':>11}{f'hull{m} err':>11}" for m in (8, 16, 32)) + f"{'exact/hull8':>13}")
    function = quality.get("epsilon_l1", warm_start=False)
    for count in (3, 4, 7):
        grasps = closed_grasps(count, number, rng)
        exact_time, exact = timed(lambda c: function.evaluate(c, gradient=False).value, grasps)
        gaps = []
        for contacts in grasps:  # the bracket: how exact the exact value is, certified
            support = SupportFunction(contacts, "l1")
            interval = bracket(support, worst_direction(support))
            gaps.append((interval.upper - interval.lower) / interval.upper)
        row = f"{count:>9}{1e3 * exact_time:>10.2f}{np.median(gaps):>15.2e}"
        hull8 = None
        for m in (8, 16, 32):
            hull_time, hull = timed(lambda c: pyramid_epsilon(c, m), grasps)
            hull8 = hull_time if m == 8 else hull8
            error = float(np.median((exact - hull) / exact))
            row += f"{1e3 * hull_time:>11.2f}{error:>11.2%}"
        print(row + f"{exact_time / hull8:>13.2f}")


def contacts_table(rng):
    print("\ncost against the number of contacts (exact epsilon_l1, value and gradient)")
    print(f"{'contacts':>9}{'ms':>9}{'ms / contact':>14}")
    function = quality.get("epsilon_l1", warm_start=False)
    for count in (3, 4, 6, 8, 12, 16):
        grasps = closed_grasps(count, 5, rng)
        seconds, _ = timed(lambda c: function.evaluate(c).value, grasps)
        print(f"{count:>9}{1e3 * seconds:>9.2f}{1e3 * seconds / count:>14.3f}")


def examples_table():
    print("\nExamples 1 and 2 from the paper's start (one flow, no result file)")
    print(f"{'example':<36}{'seconds':>9}{'iterations':>12}{'start value':>13}{'end value':>12}")
    for config in ("configs/example1_max_transfer.yaml", "configs/example2_max_normal_force.yaml"):
        job = load_job(ROOT / config)
        problem = build_problem(job, config)
        start = initial_sample(job, problem.surface)
        began = time.perf_counter()
        flow = gradient_flow(problem, start, FlowSettings(max_iterations=job.search.max_iterations))
        seconds = time.perf_counter() - began
        values = flow.history["value"]
        print(f"{config:<36}{seconds:>9.2f}{flow.iterations:>12}{values[0]:>13.5g}{values[-1]:>12.5g}")


def starts_table(starts, workers):
    print(f"\n{starts}-start max_normal_force on the ellipsoid (1, 1, 3), PCWF mu = 1.5")
    job = load_job(ROOT / "configs/example2_max_normal_force.yaml")
    problem = build_problem(job, "example2")
    samples = start_samples(problem, starts, 0, initial_sample(job, problem.surface))
    settings = FlowSettings(max_iterations=job.search.max_iterations)
    print(f"{'workers':>8}{'seconds':>9}{'ok starts':>11}{'best g2':>10}")
    for count in sorted({1, workers}):
        began = time.perf_counter()
        results = run_starts(problem, samples, settings, record=False, workers=count)
        seconds = time.perf_counter() - began
        values = [r.flow.evaluation.value for r in results if r.flow is not None and r.flow.evaluation is not None]
        print(f"{count:>8}{seconds:>9.2f}{len(values):>11}{min(values):>10.4f}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grasps", type=int, default=10)
    parser.add_argument("--starts", type=int, default=64)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--skip-starts", action="store_true")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    quality.names()  # import every quality module before timing
    pyramid_epsilon(closed_grasps(3, 1, rng)[0], 8)  # warm Qhull and Clarabel
    hull_table(args.grasps, rng)
    contacts_table(rng)
    examples_table()
    if not args.skip_starts:
        starts_table(args.starts, args.workers)


if __name__ == "__main__":
    main()
