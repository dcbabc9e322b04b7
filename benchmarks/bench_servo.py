"""Speed of the contact-point servo loop (paper Sec. VII): compiled (numba) vs the numpy reference.

    python benchmarks/bench_servo.py [--duration 10] [--repeats 5] [--no-cold]

The three-finger experiment (configs/servo_three_fingers.yaml: ball R = 122 mm, dt = 1 ms, every
10th step recorded), simulated for ``--duration`` seconds (default the config's 10 s, 10,000
steps) with each integrator, in the same process:

- compiled: :func:`graspplan.servo.engine.integrate_compiled`, the whole time loop in numba,
  best of ``--repeats`` runs (after a first call that loads or compiles the kernels);
- numpy reference: :func:`graspplan.servo.simulate.integrate` (closed-form sphere geometry),
  one run.

Per simulated step: wall time and the process's CPU time (on a shared machine the wall time also
measures the wait for a core). Real-time factor = simulated time / wall time. The largest
difference between the two runs' recorded series is printed too. The one-time cost of the first
call is reported separately: in this process (loading numba's on-disk cache, or compiling when
there is none) and, unless ``--no-cold``, a cold compile in a subprocess with an empty cache.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from graspplan.servo.engine import integrate_compiled
from graspplan.servo.motion import ObjectMotion
from graspplan.servo.run import build_motion, build_system
from graspplan.servo.simulate import initial_state, integrate
from graspplan.spec import load_job

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "servo_three_fingers.yaml"
FIELDS = ("g3", "object_coords", "finger_coords", "angle", "finger_velocity", "contact", "residuals")


def _setup(duration=None):
    job = load_job(CONFIG)
    spec = job.servo
    system = build_system(job, str(CONFIG))
    motion = build_motion(spec)
    if duration is not None:
        motion = ObjectMotion.from_twist(spec.motion.twist, duration)
    return system, motion, spec


def _state(system, motion, spec):
    fingers = spec.fingers
    coords = [f.object for f in fingers], [f.finger for f in fingers], [f.angle for f in fingers]
    return initial_state(system, motion, *coords, np.zeros(len(fingers)))


def _timed(function):
    start, start_cpu = time.perf_counter(), time.process_time()
    value = function()
    return time.perf_counter() - start, time.process_time() - start_cpu, value


def first_call() -> float:
    """Wall time of the first compiled call in this process (a 10-step run)."""
    system, motion, spec = _setup(10 * 0.001)
    wall, _, _ = _timed(lambda: integrate_compiled(system, motion, _state(system, motion, spec), spec.time_step))
    return wall


def cold_compile() -> float:
    """The first call's wall time in a fresh interpreter with an empty numba cache (compiling)."""
    with tempfile.TemporaryDirectory() as folder:
        environment = dict(os.environ, NUMBA_CACHE_DIR=folder)
        code = "import bench_servo; print(bench_servo.first_call())"
        output = subprocess.run(
            [sys.executable, "-c", code], env=environment, cwd=Path(__file__).parent, check=True,
            capture_output=True, text=True,
        ).stdout
    return float(output.split()[-1])


def measure(duration, repeats):
    system, motion, spec = _setup(duration)
    steps = round(motion.duration / spec.time_step)
    rows = []
    for method in ("adams_bashforth", "heun"):
        def run(function):
            return function(system, motion, _state(system, motion, spec), spec.time_step, spec.record_every,
                            method=method)

        compiled = [_timed(lambda: run(integrate_compiled)) for _ in range(repeats)]
        wall = min(c[0] for c in compiled)
        cpu = min(c[1] for c in compiled)
        reference_wall, reference_cpu, reference = _timed(lambda: run(integrate))
        fast = compiled[0][2]
        n = reference.size
        difference = max(np.abs(getattr(fast, name)[:n] - getattr(reference, name)[:n]).max() for name in FIELDS)
        rows.append((method, steps, (wall, cpu), (reference_wall, reference_cpu), difference))
    return rows, motion.duration


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=None, help="simulated seconds (default: the config's 10 s)")
    parser.add_argument("--repeats", type=int, default=5, help="compiled runs (best of)")
    parser.add_argument("--no-cold", action="store_true", help="skip the cold compile in a subprocess")
    args = parser.parse_args()
    cold = None if args.no_cold else cold_compile()
    warm = first_call()
    rows, duration = measure(args.duration, args.repeats)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"servo loop, 3 fingers ({CONFIG.name}), {duration:g} s simulated at dt = 1 ms; "
          f"{os.cpu_count()} cores, load {load:.2f}")
    print("per simulated step: wall (CPU of this process); x real = simulated time / wall time")
    print(f"{'integrator':16s} {'steps':>6s} {'compiled (best of ' + str(args.repeats) + ')':>30s} "
          f"{'numpy reference':>30s} {'speed-up':>9s} {'max diff':>9s}")
    for method, steps, (wall, cpu), (ref_wall, ref_cpu), difference in rows:
        compiled = f"{wall / steps * 1e6:7.2f} us ({cpu / steps * 1e6:7.2f}) {duration / wall:7.0f}x"
        reference = f"{ref_wall / steps * 1e6:7.1f} us ({ref_cpu / steps * 1e6:7.1f}) {duration / ref_wall:7.2f}x"
        print(f"{method:16s} {steps:6d} {compiled:>30s} {reference:>30s} {ref_wall / wall:8.0f}x {difference:9.1e}")
    print(f"first compiled call in this process (numba cache load, or compile): {warm:.2f} s")
    if cold is not None:
        print(f"cold first call, empty numba cache (compile): {cold:.2f} s")


if __name__ == "__main__":
    main()
