"""The paper's Examples 1-3 whole, one start each: a fresh process, and two runs in one process, against a baseline.

    python benchmarks/bench_paper_examples.py [--baseline main] [--repeat 3] [--markdown FILE]

Each measurement runs ``python benchmarks/bench_paper_examples.py --probe MODE CONFIG`` in a new
process with ``PYTHONPATH`` set to the tree under test: this checkout, and the baseline
(``--baseline REF``, extracted once with ``git archive`` as ``bench_speed.py`` does; ``none``
skips it). The trees run alternately, ``--repeat`` times each; the table shows the median of each.

- ``fresh``: what ``graspplan optimize CONFIG -o FILE`` does, without the command line's own
  imports (typer, rich; the same for both trees): read the job, the compile notice's cache check,
  the job, the JSON written atomically. Columns: ``stats.seconds`` (the whole job, certification
  included: what the issue's goal of under 1 s is about) and the job's CPU time (on a shared
  machine the better guide to an idle core: one process, one thread), the process's wall time and
  its CPU time (interpreter start, imports, job and writing: moving cost into imports shows here).
- ``twice``: ``run_job`` called twice in one process: the first call's ``stats.seconds`` (numba's
  cached kernels loaded and type-resolved, modules imported on first use; with the kernels built
  ahead, graspplan.native, no numba at all) and the second's (the work alone).

Before the timings each tree runs its compile ahead (``compile_kernels``, as the command line does
on a cold cache) and each example once.

The values of the reported grasps are printed beside, so a speed-up that changed a result shows.
``fresh: fastest`` is the fastest ``fresh`` run's ``stats.seconds``: on a shared host another
tenant only ever adds time, so the fastest run is the nearest to an idle core (this machine's
speed has moved by a factor of two within an hour, and a short pure-Python loop timed beside
each probe did not follow it, so no calibration is offered). Not part of the test command.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ("configs/example1_max_transfer.yaml", "configs/example2_max_normal_force.yaml", "configs/example3_min_analytic_center.yaml")


# -- the probe (runs inside the tree under test) -------------------------------------------------
def _probe(mode: str, config: str) -> dict:
    if mode == "compile":  # what the command line does before a job on a cold cache
        from graspplan.quality.compiling import compile_kernels

        return {"compiled": compile_kernels()}
    began = time.perf_counter()
    from graspplan.jobs import compile_notice, kind_of, runner_for
    from graspplan.result import to_json, write_atomic
    from graspplan.spec import load_job

    path = Path(config).resolve()
    job = load_job(path)
    runner = runner_for(kind_of(job), str(path))
    compile_notice(job)  # the command line's cache check (reads numba's cache indexes)
    cpu = time.process_time()
    first = runner(job, str(path), path.parent)
    out = {"stats_seconds": first.document["stats"]["seconds"], "job_cpu": time.process_time() - cpu,
           "value": first.document["grasps"][0]["quality"]["value"]}
    if mode == "fresh":
        with tempfile.TemporaryDirectory() as folder:
            write_atomic(Path(folder) / "result.json", to_json(first.document))
        out["in_process"] = time.perf_counter() - began
    else:
        cpu = time.process_time()
        second = runner(job, str(path), path.parent)
        out["second_seconds"], out["second_cpu"] = second.document["stats"]["seconds"], time.process_time() - cpu
    return out


# -- the driver ----------------------------------------------------------------------------------
def _run(tree: Path, mode: str, config: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree))
    env.pop("GRASPPLAN_STRICT", None)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    began = time.perf_counter()
    done = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--probe", mode, str(tree / config)],
                          env=env, cwd=tree, capture_output=True, text=True)  # fmt: skip
    wall = time.perf_counter() - began
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"probe {mode} {config} on {tree} failed:\n{done.stderr[-2000:]}")
    out = json.loads(done.stdout.strip().splitlines()[-1])
    out["wall"] = wall
    out["cpu"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return out


def _median(runs: list[dict], key: str) -> float:
    return statistics.median(r[key] for r in runs)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="main", help="git ref of the baseline, or 'none'")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--markdown", type=Path)
    parser.add_argument("--probe", nargs=2, metavar=("MODE", "CONFIG"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.probe:
        print(json.dumps(_probe(*args.probe)))
        return
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_speed import trees_under_test

    trees = trees_under_test(args.baseline)
    load = " / ".join(f"{v:.1f}" for v in os.getloadavg())
    for tree in trees.values():  # each tree's compile ahead (numba's cache, and the modules built
        _run(tree, "compile", CONFIGS[0])  # ahead where the tree has them) and a first run outside the timings
        for config in CONFIGS:
            _run(tree, "fresh", config)
    header = ["example", "tree", "fresh: stats.seconds", "fresh: fastest", "fresh: job CPU s", "fresh: process wall s",
              "fresh: process CPU s", "in process: 1st s (CPU)", "in process: 2nd s (CPU)", "value"]  # fmt: skip
    rows = []
    for config in CONFIGS:
        runs = {name: {"fresh": [], "twice": []} for name in trees}
        for _ in range(args.repeat):
            for name, tree in trees.items():
                runs[name]["fresh"].append(_run(tree, "fresh", config))
                runs[name]["twice"].append(_run(tree, "twice", config))
        for name in trees:
            fresh, twice = runs[name]["fresh"], runs[name]["twice"]
            rows.append([Path(config).stem, name, f"{_median(fresh, 'stats_seconds'):.2f}", f"{min(r['stats_seconds'] for r in fresh):.2f}",
                         f"{_median(fresh, 'job_cpu'):.2f}", f"{_median(fresh, 'wall'):.2f}", f"{_median(fresh, 'cpu'):.2f}",
                         f"{_median(twice, 'stats_seconds'):.2f} ({_median(twice, 'job_cpu'):.2f})",
                         f"{_median(twice, 'second_seconds'):.2f} ({_median(twice, 'second_cpu'):.2f})", f"{fresh[0]['value']:.12g}"])  # fmt: skip
            print("| " + " | ".join(rows[-1]) + " |", flush=True)
    lines = [f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; load average "
             f"{load} at the start, {' / '.join(f'{v:.1f}' for v in os.getloadavg())} at the end; median of "
             f"{args.repeat} alternating runs per tree; baseline: {args.baseline}.", "",
             "| " + " | ".join(header) + " |", "|" + "|".join("---" if i < 2 else "---:" for i in range(len(header))) + "|"]  # fmt: skip
    text = "\n".join(lines + ["| " + " | ".join(row) + " |" for row in rows]) + "\n"
    print("\n" + text)
    if args.markdown:
        args.markdown.write_text(text)


if __name__ == "__main__":
    main()
