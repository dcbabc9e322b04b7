"""Speed of the contact-point servo loop (paper Sec. VII), three fingers, against real time.

    python benchmarks/bench_servo.py [--steps N]

Times, for the three-finger experiment (configs/servo_three_fingers.yaml):
- the control step: one evaluation of the servo law eq. (22) (g3 and its gradient, the rolling
  inversion, the finger velocities) -- what a 1 kHz controller runs each millisecond;
- the simulated step: a whole step of the simulation with the default two-step Adams-Bashforth
  integrator (one evaluation of the law and of Montana's forward equations, the state update),
  and with Heun's method (two of each);
each with the closed-form sphere geometry (the default) and, as the baseline in the same run, the
generic chart path (``Sphere.chart`` / ``at_coords`` / ``Surface.coordinate_gradient``).
Real-time factor = 1 ms (the control period) / time per step.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from graspplan.servo.motion import ObjectMotion
from graspplan.servo.run import build_motion, build_system
from graspplan.servo.simulate import initial_state, integrate
from graspplan.spec import load_job

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "servo_three_fingers.yaml"


def _state(system, motion, spec):
    fingers = spec.fingers
    coords = [f.object for f in fingers], [f.finger for f in fingers], [f.angle for f in fingers]
    return initial_state(system, motion, *coords, np.zeros(len(fingers)))


def _best(function, repeats=5):
    """Best of ``repeats`` (wall time, CPU time of this process) per step."""
    wall = cpu = float("inf")
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        count = function()
        wall = min(wall, (time.perf_counter() - start) / count)
        cpu = min(cpu, (time.process_time() - start_cpu) / count)
    return wall, cpu


def measure(steps: int):
    job = load_job(CONFIG)
    spec = job.servo
    motion = build_motion(spec)
    rows = []
    for label, generic in (("closed form (default)", False), ("chart path (baseline)", True)):
        system = build_system(job, str(CONFIG), generic=generic)
        state = _state(system, motion, spec)
        rotation, position = motion.pose(0.0, 0)
        velocity, angular = motion.twist(0)

        def control():
            for _ in range(steps):
                system.command(state, rotation, position, velocity, angular)
            return steps

        def simulate(method):
            def run():
                state = _state(system, motion_short, spec)
                integrate(system, motion_short, state, spec.time_step, record_every=steps, method=method)
                return steps

            return run

        motion_short = ObjectMotion.from_twist(spec.motion.twist, steps * spec.time_step)
        rows.append((label, _best(control), _best(simulate("adams_bashforth")), _best(simulate("heun"))))
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1000, help="steps per timing (best of 5)")
    args = parser.parse_args()
    rows = measure(args.steps)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"servo loop, 3 fingers, {args.steps} steps per timing, best of 5; {os.cpu_count()} cores, load {load:.2f}")
    print("times per step: wall (CPU of this process); real-time factor = 1 ms / wall time")
    columns = ("control step (eq. 22)", "simulated step, AB2", "simulated step, Heun")
    print(f"{'path':24s}" + "".join(f" {name:>24s} {'x real':>7s}" for name in columns))
    for label, *timings in rows:
        cells = "".join(f" {wall * 1e6:8.1f} us ({cpu * 1e6:7.1f} us) {1e-3 / wall:6.1f}x" for wall, cpu in timings)
        print(f"{label:24s}{cells}")
    fast, base = rows
    ratios = ", ".join(f"{name} {b[1] / f[1]:.2f}x" for name, f, b in zip(columns, fast[1:], base[1:]))
    print(f"closed form vs chart path (CPU time): {ratios} faster")


if __name__ == "__main__":
    main()
