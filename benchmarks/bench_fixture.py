"""A 7-contact fixture on a 10,000-face workpiece with 32 starts (target: under 60 s on 2 cores).

    python benchmarks/bench_fixture.py [--starts 32] [--workers 2]

The workpiece is a CSG block 100 x 60 x 40 mm with a bore, edges rounded (radius 6 mm) and
meshed to about 10,000 faces. The fixture is the minimal form-closure layout: 3-2-1 frictionless
locators and one frictionless clamp on the opposite rounded corner, with regions, a stay-out zone
around the bore, a spacing, pin accessibility (8 rays of radius 3 mm plus the axis, 30 mm), two
machining wrenches and a key point. Side by side in the same run: the same job on one process, on
a pool of workers, and on the pool without the accessibility rule (the cost of the ray tests).
Times include building the workpiece and everything reported for each layout. ``cpu s`` is the
processor time of the run (this process and its worker processes): on a shared machine the wall
time also counts other programs' load, the processor time does not.
"""

from __future__ import annotations

import argparse
import copy
import resource
import time

from graspplan.fixture.run import run_fixture_job
from graspplan.spec import parse_job


def face(direction, angle, low, high):
    return {"normal": {"direction": list(direction), "angle": angle}, "box": {"min": list(low), "max": list(high)}}


JOB = {
    "name": "bench-fixture",
    "object": {
        "csg": {
            "shape": {
                "difference": [
                    {"box": {"size": [100.0, 60.0, 40.0]}},
                    {"cylinder": {"radius": 8.0, "height": 50.0}, "translate": [20.0, 0.0, 0.0]},
                    # the chamfer x + y + z = 74 on the corner (50, 30, 20): the clamp's face
                    {"box": {"size": [60.0, 60.0, 60.0]}, "rotate": [0.0, -35.2644, 45.0],
                     "translate": [41.97, 41.97, 41.97]},
                ]
            },
            "round": 6.0,
            "max_edge": 3.1,
        }
    },
    "quality": "d_optimality",
    "torque_scale": 50.0,
    "fixture": {
        "groups": [
            {"role": "locator", "count": 3, "regions": [face((0, 0, -1), 3.0, (-42, -22, -25), (42, 22, -15))]},
            {"role": "locator", "count": 2, "regions": [face((0, -1, 0), 3.0, (-42, -35, -12), (42, -25, 12))]},
            {"role": "locator", "count": 1, "regions": [face((-1, 0, 0), 3.0, (-55, -22, -12), (-45, 22, 12))]},
            {"role": "clamp", "count": 1, "regions": [face((1, 1, 1), 3.0, (0, 0, -30), (60, 40, 30))]},
        ],
        "stay_out": [{"box": {"min": [8.0, -12.0, 15.0], "max": [32.0, 12.0, 25.0]}}],
        "spacing": 10.0,
        "access": {"length": 30.0, "radius": 3.0, "rays": 8},
        "wrenches": [
            {"name": "drill", "force": [0.0, 0.0, -400.0], "point": [-20.0, 0.0, 20.0]},
            {"name": "mill", "force": [150.0, 60.0, -200.0], "point": [0.0, 0.0, 20.0]},
        ],
        "key_points": [{"name": "bore", "point": [20.0, 0.0, 20.0]}],
    },
    "search": {"starts": 32, "seed": 0, "max_iterations": 200, "tolerance": 1e-9},
    "output": {"keep": 5},
}


def _cpu() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--starts", type=int, default=32)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    data = copy.deepcopy(JOB)
    data["search"]["starts"] = args.starts
    without_access = copy.deepcopy(data)
    del without_access["fixture"]["access"]
    runs = [
        ("1 process", data, 1),
        (f"{args.workers} processes", data, args.workers),
        (f"{args.workers} processes, no access rule", without_access, args.workers),
    ]
    print(f"{'run':<34}{'faces':>7}{'starts':>8}{'seconds':>9}{'cpu s':>8}{'s/start':>9}{'iters':>7}"
          f"{'holding':>9}{'best':>9}{'ratio':>7}")
    first = None
    for label, spec, workers in runs:
        job = parse_job(copy.deepcopy(spec), "bench_fixture.yaml")
        began, cpu = time.perf_counter(), _cpu()
        run = run_fixture_job(job, "bench_fixture.yaml", workers=workers)
        seconds, cpu = time.perf_counter() - began, _cpu() - cpu
        first = first or seconds
        stats = run.document["stats"]
        holding = stats["starts"] - stats["failed_starts"] - stats["not_holding"]
        best = run.document["grasps"][0]["quality"]["value"]
        faces = run.problem.surface.base.face_count
        print(f"{label:<34}{faces:>7}{stats['starts']:>8}{seconds:>9.2f}{cpu:>8.2f}{seconds / stats['starts']:>9.3f}"
              f"{stats['iterations']:>7}{holding:>9}{best:>9.3f}{first / seconds:>7.2f}")


if __name__ == "__main__":
    main()
