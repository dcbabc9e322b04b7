"""Phase one into force closure: the plain fc_margin flow against the floored margin with the
gradient-sampling fallback, side by side on the same starts in one run.

    python benchmarks/bench_phase_one.py [--full] [--workers 2]

Jobs (their own starts and iteration caps): 64 starts of configs/example2_max_normal_force.yaml
(ellipsoid, PCWF mu 1.5) and 32 starts of ``max_normal_force`` on configs/mesh_gearwheel.yaml (the
remeshed gear, PCWF mu 0.5). For each variant the table gives how many starts needed phase one, how
many did not reach the target (by stop reason), phase one's iterations and wall time (one process).
``--full`` also runs every start's main flow (``run_starts``) for both variants and prints the failed
starts and the wall time of the whole multi-start search (slow: the exact epsilon dominates).

Variants:
- ``before``: phase one follows plain ``fc_margin``, no sampling fallback (the rule up to this change);
- ``after``: the floored margin ``PHASE_ONE_FLOOR`` with the gradient-sampling fallback (the default).
"""

from __future__ import annotations

import argparse
import collections
import time
from dataclasses import replace
from pathlib import Path

from graspplan import quality as registry
from graspplan.flow import FlowSettings
from graspplan.multistart import StartResult, flow_into_closure, needs_phase_one, phase_one, run_start, run_starts, start_samples
from graspplan.problem import Problem, build_problem, initial_sample
from graspplan.spec import load_job

ROOT = Path(__file__).resolve().parents[1]
JOBS = (
    ("example 2", ROOT / "configs" / "example2_max_normal_force.yaml", None, 64),
    ("gear", ROOT / "configs" / "mesh_gearwheel.yaml", "max_normal_force", 32),
)


def phase_one_before(problem, sample, settings, record=True):
    """The previous phase one: plain ``fc_margin``, no gradient-sampling fallback."""
    needed, error = needs_phase_one(problem, sample)
    if not needed:
        return None, error
    plain = Problem(problem.surface, registry.get("fc_margin"), problem.template, problem.compiled)
    return flow_into_closure(plain, sample, replace(settings, sampling=False), record)


PHASE_ONE = {"before": phase_one_before, "after": phase_one}


def run_start_before(problem, index, sample, settings, record=True):
    """``run_start`` with the previous phase one (plain fc_margin, no sampling fallback)."""
    first, error = phase_one_before(problem, sample, settings, record)
    if error:
        return StartResult(index, None, first, f"start {index}: {error}")
    return run_start(problem, index, sample if first is None else first.sample, settings, record)


VARIANTS = {"before": run_start_before, "after": run_start}


def setup(config: Path, quality: str | None, starts: int):
    job = load_job(config)
    problem = build_problem(job, str(config), config.parent)
    if quality is not None:
        problem = Problem(problem.surface, registry.get(quality), problem.template)
    settings = FlowSettings(job.search.max_iterations, job.search.tolerance)
    samples = start_samples(problem, starts, job.search.seed, initial_sample(job, problem.surface))
    return problem, settings, samples


def phase_one_row(problem, settings, samples, variant: str):
    began = time.perf_counter()
    needed, iterations, reasons = 0, 0, collections.Counter()
    for sample in samples:
        flow, error = PHASE_ONE[variant](problem, sample, settings, record=False)
        if flow is not None:
            needed += 1
            iterations += flow.iterations
        if error:
            reasons[flow.reason.value if flow is not None else "evaluation"] += 1
    return needed, sum(reasons.values()), dict(reasons), iterations, time.perf_counter() - began


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="also run the main flows (slow)")
    parser.add_argument("--workers", type=int, default=1, help="processes for --full")
    args = parser.parse_args(argv)
    print(f"{'job':<11}{'variant':<8}{'starts':>7}{'phase one':>10}{'failed':>8}{'iterations':>12}{'seconds':>9}  failures by stop reason")
    prepared = {}
    for name, config, quality, starts in JOBS:
        problem, settings, samples = prepared[name] = setup(config, quality, starts)
        for variant in VARIANTS:
            needed, failed, reasons, iterations, seconds = phase_one_row(problem, settings, samples, variant)
            print(f"{name:<11}{variant:<8}{starts:>7}{needed:>10}{failed:>8}{iterations:>12}{seconds:>9.2f}  {reasons}")
    if not args.full:
        return
    print(f"\nwhole multi-start search ({args.workers} process(es))")
    print(f"{'job':<11}{'variant':<8}{'starts':>7}{'failed':>8}{'seconds':>9}")
    for name, _, _, starts in JOBS:
        problem, settings, samples = prepared[name]
        for variant, runner in VARIANTS.items():
            began = time.perf_counter()
            results = run_starts(problem, samples, settings, record=False, workers=args.workers, runner=runner)
            failed = sum(not r.ok for r in results)
            print(f"{name:<11}{variant:<8}{starts:>7}{failed:>8}{time.perf_counter() - began:>9.1f}")


if __name__ == "__main__":
    main()
