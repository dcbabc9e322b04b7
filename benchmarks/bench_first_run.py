"""First run after installation: the README's main job and a kernel job, cold and warm.

    python benchmarks/bench_first_run.py [--repeats 3]

Each command runs as a user runs it (``graspplan optimize CONFIG -o OUT``, a new process) with
numba's cache pointed at a new empty folder (cold: every kernel the job needs is compiled), then
again with that folder filled (warm: the kernels load from disk). Wall and CPU time of the whole
process (interpreter start-up, imports, the job, writing the result), best of ``--repeats`` for
the warm runs. Side by side in the same run:

- the main job, paper Example 5 (``simplified_analytic_center``): it runs no kernel, so cold and
  warm should be equal;
- paper Example 2 (``max_normal_force``): its flows run the compiled worst-direction search, so
  its cold run pays the one-time compile that its warm runs do not;
- the servo job (``configs/servo_three_fingers.yaml``, ``graspplan servo``): the compiled time loop;
- Example 2 again, the process pinned to one core: the compile ahead then runs its two kernel
  groups one after the other (where two cores are usable, ``graspplan.jobs.compile_ahead`` runs
  them in parallel processes; before the kernels were built ahead, ``graspplan.native``, a
  one-core job compiled them itself as it first called them). Example 2 is one start in one
  process, so the pin changes nothing else: the baseline in the same run.

A cold run's compile ahead includes building the modules that later processes load without
numba (``graspplan.native``); a warm run loads those.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
JOBS = (
    ("main job (Example 5)", "optimize", "configs/example5_symmetric.yaml"),
    ("Example 2 (g2, kernels)", "optimize", "configs/example2_max_normal_force.yaml"),
    ("servo, three fingers", "servo", "configs/servo_three_fingers.yaml"),
    ("Example 2, one core", "optimize", "configs/example2_max_normal_force.yaml"),
)
#: the jobs run pinned to one core (where the platform can pin a process)
ONE_CORE = {"Example 2, one core"}


def _one_core() -> None:
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})


def timed(command: str, config: str, cache: Path, out: Path, pinned: bool = False) -> tuple[float, float, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env["NUMBA_CACHE_DIR"] = str(cache)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    began = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", "from graspplan.cli.main import main; main()", command, str(ROOT / config), "-o", str(out)],
        env=env, capture_output=True, text=True, cwd=ROOT, preexec_fn=_one_core if pinned else None,
    )  # fmt: skip
    wall = time.perf_counter() - began
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"{command} {config} failed: {done.stderr.strip()}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    notice = "notice" if "compiling kernels" in done.stderr else "silent"
    return wall, cpu, notice


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(f"{'job':26s} {'cold wall':>10s} {'cold CPU':>9s} {'warm wall':>10s} {'warm CPU':>9s} {'cold/warm':>9s}  stderr (cold)")
    with tempfile.TemporaryDirectory() as folder:
        for index, (label, command, config) in enumerate(JOBS):
            cache = Path(folder) / f"cache-{index}"  # each row its own cold cache
            out = Path(folder) / f"{Path(config).stem}.json"
            pinned = label in ONE_CORE and hasattr(os, "sched_setaffinity")
            if label in ONE_CORE and not pinned:
                continue
            cold_wall, cold_cpu, notice = timed(command, config, cache, out, pinned)
            warm = [timed(command, config, cache, out, pinned) for _ in range(args.repeats)]
            warm_wall, warm_cpu, _ = min(warm)
            print(f"{label:26s} {cold_wall:9.1f}s {cold_cpu:8.1f}s {warm_wall:9.1f}s {warm_cpu:8.1f}s {cold_wall / warm_wall:9.1f}  {notice}")


if __name__ == "__main__":
    main()
