"""Speed of the contact-point servo loop (paper Sec. VII), three fingers, against real time.

    python benchmarks/bench_servo.py [--steps N]

Times, for the three-finger experiment (configs/servo_three_fingers.yaml):
- the control step: one evaluation of the servo law eq. (22) (g3 and its gradient, the rolling
  inversion, the finger velocities) -- what a 1 kHz controller runs each millisecond;
- the simulated step: a whole Heun step of the simulation (two evaluations of the law, two of
  Montana's forward equations, the state update);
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

from graspplan.servo.run import build_motion, build_system
from graspplan.servo.simulate import initial_state, integrate
from graspplan.spec import load_job

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "servo_three_fingers.yaml"


def _state(system, motion, spec):
    fingers = spec.fingers
    return initial_state(
        system, motion, [f.object for f in fingers], [f.finger for f in fingers], [f.angle for f in fingers], np.zeros(len(fingers))
    )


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

        def simulate():
            integrate(system, motion_short, _state(system, motion_short, spec), spec.time_step, record_every=steps)
            return steps

        from graspplan.servo.motion import ObjectMotion

        motion_short = ObjectMotion.from_twist(spec.motion.twist, steps * spec.time_step)
        rows.append((label, _best(control), _best(simulate)))
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1000, help="steps per timing (best of 5)")
    args = parser.parse_args()
    rows = measure(args.steps)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"servo loop, 3 fingers, {args.steps} steps per timing, best of 5; {os.cpu_count()} cores, load {load:.2f}")
    print("times per step: wall (CPU of this process); real-time factor = 1 ms / wall time")
    print(f"{'path':24s} {'control step (eq. 22)':>26s} {'x real time':>12s} {'simulated Heun step':>26s} {'x real time':>12s}")
    for label, control, simulate in rows:
        print(
            f"{label:24s} {control[0] * 1e6:9.1f} us ({control[1] * 1e6:7.1f} us) {1e-3 / control[0]:11.1f}x"
            f" {simulate[0] * 1e6:9.1f} us ({simulate[1] * 1e6:7.1f} us) {1e-3 / simulate[0]:11.1f}x"
        )
    fast, base = rows
    print(
        f"closed form vs chart path (CPU): control {base[1][1] / fast[1][1]:.2f}x faster,"
        f" simulated {base[2][1] / fast[2][1]:.2f}x faster"
    )


if __name__ == "__main__":
    main()
