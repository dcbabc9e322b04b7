"""fc_margin, g3 and certificates: cost per contact set for 3, 4, 7, 16 contacts; Example 3 from the
paper's start.

    python benchmarks/bench_margin.py [--repeat 30]

Prints a table: median wall time per call (and CPU time, which is what a loaded machine does not
inflate) of fc_margin (value and gradient: one Clarabel SOCP), g3 = min_analytic_center (value and
gradient: the margin SOCP, the batched dual ascent over 25 seeds, the primal Newton polish) and
certify (one SOCP plus the numpy certificate); side by side, the simplified g3 (Problem 5, a closed
form) as the baseline of the same run. Then Example 3 of the paper from its start (phase one and
g3's flow, one start). Target (issue 3): Example 3 under 2 s.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from graspplan import quality
from graspplan.certificates import certify
from graspplan.contacts import ContactSet
from graspplan.optimize import run_job
from graspplan.quality.margin import solve_margin
from graspplan.spec import load_job
from timing import median_times

ROOT = Path(__file__).resolve().parents[1]


def _force_closure_set(rng, k, model="pcwf"):
    radii = np.array([1.0, 1.5, 2.0])
    while True:
        direction = rng.normal(size=(k, 3))
        direction /= np.linalg.norm(direction, axis=1, keepdims=True)
        points = direction * radii
        normals = points / radii**2
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        contacts = ContactSet.uniform(points, normals, model, 0.5, 0.2, 2.0)
        if solve_margin(contacts).value > 1e-2:
            return contacts


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=30)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    functions = {
        "fc_margin": quality.get("fc_margin"),
        "min_analytic_center": quality.get("min_analytic_center"),
        "simplified_analytic_center": quality.get("simplified_analytic_center"),
    }
    print(f"{'model':<6}{'k':>3}" + "".join(f"{name + ' ms':>30}" for name in [*functions, "certify"]))
    print(f"{'':<9}" + "".join(f"{'wall / cpu':>30}" for _ in range(len(functions) + 1)))
    for model in ("pcwf", "sfce"):
        for k in (3, 4, 7, 16):
            contacts = _force_closure_set(rng, k, model)
            cells = []
            for function in functions.values():
                wall, cpu = median_times(lambda: function.evaluate(contacts), args.repeat)
                cells.append(f"{wall * 1e3:>20.3f} / {cpu * 1e3:>7.3f}")
            wall, cpu = median_times(lambda: certify(contacts), args.repeat)
            cells.append(f"{wall * 1e3:>20.3f} / {cpu * 1e3:>7.3f}")
            print(f"{model:<6}{k:>3}" + "".join(cells))
    config = ROOT / "configs" / "example3_min_analytic_center.yaml"
    job = load_job(config)
    run_job(job, str(config), config.parent)  # warm-up (imports, caches)
    wall, cpu = median_times(lambda: run_job(job, str(config), config.parent), 3)
    document = run_job(job, str(config), config.parent).document
    grasp = document["grasps"][0]
    print(
        f"\nExample 3 from the paper's start: {wall:.2f} s wall, {cpu:.2f} s cpu "
        f"({grasp['search']['phase_one_iterations']} phase-one + "
        f"{grasp['search']['iterations'] - grasp['search']['phase_one_iterations']} g3 iterations, "
        f"g3 = {grasp['quality']['value']:.6f}; paper: 800 iterations in about 2 h)"
    )


if __name__ == "__main__":
    main()
