"""Coordinated manipulation with contact-point servoing (paper Sec. VII).

``run_servo(job) -> ServoResult`` simulates a hand moving an object along a desired trajectory
while its spherical fingertips roll the contacts down the gradient of the simplified g3
(eq. 21-22, Montana's contact kinematics). See docs/servo.md.

The names are loaded on first use (PEP 562): ``graspplan.spec`` imports ``graspplan.servo.spec``
for the job's ``servo:`` section, and the simulation modules import ``graspplan.spec`` back.
"""

from __future__ import annotations

_EXPORTS = {
    "run_servo": "run",
    "build_system": "run",
    "build_motion": "run",
    "ServoResult": "simulate",
    "SCHEMA": "simulate",
    "plot_servo": "plots",
}


def __getattr__(name):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(f"{__name__}.{module}"), name)


__all__ = sorted(_EXPORTS)
