"""Examples 4 and 5: cost per start, and many starts at once on a process pool.

    python benchmarks/bench_examples.py [--starts 1000] [--workers 2]

Prints a table. Side by side in the same run: the paper's start alone, random starts one by one,
and the same starts on a pool of workers (the ratio shows the parallel speed-up). Targets
(issue 2): under 5 ms per start (the paper reports 0.047 s), 1,000 starts under 2 s on 2 cores.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from graspplan.flow import FlowSettings, gradient_flow
from graspplan.multistart import run_starts, start_samples
from graspplan.problem import build_problem, initial_sample
from graspplan.spec import load_job

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ["configs/example4_antipodal.yaml", "configs/example5_symmetric.yaml"]


def _time(function, repeat=1):
    began = time.perf_counter()
    for _ in range(repeat):
        value = function()
    return (time.perf_counter() - began) / repeat, value


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--starts", type=int, default=1000)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    print(f"{'example':<22}{'paper start':>14}{'per start (1 proc)':>20}{'starts':>8}"
          f"{'1 proc total':>14}{f'{args.workers} procs total':>16}{'speed-up':>10}")
    for config in CONFIGS:
        job = load_job(ROOT / config)
        problem = build_problem(job, config)
        settings = FlowSettings(job.search.max_iterations, job.search.tolerance)
        first = initial_sample(job, problem.surface)
        paper, _ = _time(lambda: gradient_flow(problem, first, settings, record=False), repeat=50)
        samples = start_samples(problem, args.starts, seed=0)
        serial, results = _time(lambda: run_starts(problem, samples, settings, record=False, workers=1))
        parallel, _ = _time(lambda: run_starts(problem, samples, settings, record=False, workers=args.workers))
        failed = sum(not r.ok for r in results)
        print(f"{Path(config).stem:<22}{paper * 1e3:>11.2f} ms{serial / args.starts * 1e3:>17.2f} ms"
              f"{args.starts:>8}{serial:>12.2f} s{parallel:>14.2f} s{serial / parallel:>9.2f}x"
              + (f"  ({failed} failed)" if failed else ""))


if __name__ == "__main__":
    main()
