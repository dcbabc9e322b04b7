"""Coordinated manipulation with contact-point servoing (paper Sec. VII).

``run_servo(job) -> ServoResult`` simulates a hand moving an object along a desired trajectory
while its spherical fingertips roll the contacts down the gradient of the simplified g3
(eq. 21-22, Montana's contact kinematics). See docs/servo.md. The ``servo:`` job section is
:mod:`graspplan.spec.servo`.
"""

from __future__ import annotations

from .plots import plot_servo
from .run import build_motion, build_system, run_servo
from .simulate import SCHEMA, ServoResult

__all__ = ["SCHEMA", "ServoResult", "build_motion", "build_system", "plot_servo", "run_servo"]
