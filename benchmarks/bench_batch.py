"""Batch throughput: 16 jobs on a local pool of 2 workers against 1 worker, side by side in one run.

Run: ``python benchmarks/bench_batch.py [--jobs 16] [--repeat 2] [--dask]``. Each configuration runs
the same jobs (``--force``, fresh output folder) ``--repeat`` times, alternating; the table shows the
best wall time of each and the throughput ratio against 1 worker. ``--dask`` adds a local Dask
cluster of 2 workers (its start-up included).
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from pathlib import Path

import yaml

from graspplan.batch import Engine, run_batch


def write_jobs(folder: Path, count: int) -> list[Path]:
    """``count`` small optimisation jobs of about the same cost (4 starts of up to 100 iterations)."""
    folder.mkdir(parents=True, exist_ok=True)
    files = []
    for index in range(count):
        job = {
            "name": f"bench-{index:02d}",
            "object": {"ellipsoid": {"radii": [1.0, 1.5, 2.0 + 0.05 * index]}},
            "contacts": {"count": 3, "model": "pcwf", "mu": 0.5},
            "quality": "simplified_analytic_center",
            "search": {"starts": 4, "seed": index, "max_iterations": 100},
            "output": {"keep": 2},
        }
        path = folder / f"bench{index:02d}.yaml"
        path.write_text(yaml.safe_dump(job, sort_keys=False))
        files.append(path)
    return files


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=16)
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--dask", action="store_true", help="also time a local Dask cluster of 2 workers")
    options = parser.parse_args()
    configurations = {"pool, 1 worker": Engine(workers=1), "pool, 2 workers": Engine(workers=2)}
    if options.dask:
        configurations["dask local, 2 workers"] = Engine(workers=2, dask_local=True)
    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(scratch)
        files = write_jobs(scratch / "jobs", options.jobs)
        best = {name: (float("inf"), 0.0) for name in configurations}
        load = os.getloadavg()[0]
        for round_ in range(options.repeat):
            for name, engine in configurations.items():
                cpu = _children_cpu()
                began = time.perf_counter()
                report = run_batch(files, scratch / f"out-{round_}-{name.replace(' ', '').replace(',', '-')}", engine, force=True)
                seconds = time.perf_counter() - began
                assert report.count("done") == len(files), [r.error for r in report.failed]
                if seconds < best[name][0]:
                    best[name] = (seconds, _children_cpu() - cpu)
    baseline = best["pool, 1 worker"][0]
    print(f"{options.jobs} jobs, best of {options.repeat}; load average {load:.1f} before, {os.getloadavg()[0]:.1f} after, {os.cpu_count()} cores")
    print(f"{'engine':<24} {'seconds':>8} {'jobs/s':>8} {'speed-up':>9} {'worker CPU s':>13}")
    for name, (seconds, cpu) in best.items():
        print(f"{name:<24} {seconds:8.2f} {options.jobs / seconds:8.2f} {baseline / seconds:8.2f}x {cpu:13.2f}")


def _children_cpu() -> float:
    """CPU seconds of this process's finished child processes (the pool's workers; not Dask's nannies)."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


if __name__ == "__main__":
    main()
