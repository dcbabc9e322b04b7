"""The ``servo:`` job section (contact-point servoing, paper Sec. VII), validated strictly.

Frozen pydantic dataclasses with ``extra="forbid"`` and strict types, like the rest of
``graspplan.spec``; a bad value is a SpecError naming its key path (``servo.fingers[1].object``).
Lengths are in the job's length unit (the configs use millimetres), times in seconds, angles in
radians.
"""

from __future__ import annotations

import math
from typing import Literal, Optional

from pydantic import model_validator
from pydantic.dataclasses import dataclass

from ..errors import SpecError
from ..limits import MAX_SERVO_STEPS
from .types import CONFIG as _CONFIG
from .types import Float, NonNegativeFloat, PositiveFloat, PositiveInt, Vector3

Pair = tuple[Float, Float]
Twist = tuple[Float, Float, Float, Float, Float, Float]

# At most this many integration steps (duration / time_step) in one run (docs/jobs.md, "Limits").
MAX_STEPS = MAX_SERVO_STEPS


@dataclass(frozen=True, config=_CONFIG)
class FingerSpec:
    """One finger's initial contact: coordinates on the object and on the fingertip, and psi."""

    object: Pair
    finger: Pair = (0.0, 0.0)
    angle: Float = 0.0


@dataclass(frozen=True, config=_CONFIG)
class PoseSpec:
    """A pose of the object in the palm frame: centre of mass and rotation vector (rad)."""

    position: Vector3 = (0.0, 0.0, 0.0)
    rotation: Vector3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True, config=_CONFIG)
class WaypointSpec:
    time: NonNegativeFloat
    position: Vector3
    rotation: Vector3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True, config=_CONFIG)
class MotionSpec:
    """The desired object motion: ``twist`` + ``duration`` (from ``start``), or ``waypoints``.

    ``twist = (v_x, v_y, v_z, omega_x, omega_y, omega_z)``: the velocity of the centre of mass
    (length / s) and the angular velocity (rad / s), palm axes, held for ``duration`` seconds.
    """

    twist: Optional[Twist] = None
    duration: Optional[PositiveFloat] = None
    start: Optional[PoseSpec] = None
    waypoints: Optional[tuple[WaypointSpec, ...]] = None

    @model_validator(mode="after")
    def _one_kind(self):
        if self.waypoints is None:
            if self.twist is None or self.duration is None:
                raise ValueError("give twist and duration, or waypoints")
            return self
        if self.twist is not None or self.duration is not None or self.start is not None:
            raise ValueError("waypoints exclude twist, duration and start (the first waypoint is the start)")
        if len(self.waypoints) < 2:
            raise ValueError("at least two waypoints are needed")
        times = [w.time for w in self.waypoints]
        if times[0] != 0.0:
            raise ValueError("the first waypoint must be at time 0")
        if any(b <= a for a, b in zip(times, times[1:])):
            raise ValueError("waypoint times must increase strictly")
        return self

    @property
    def total_time(self) -> float:
        return self.duration if self.waypoints is None else self.waypoints[-1].time


@dataclass(frozen=True, config=_CONFIG)
class ForcesSpec:
    """The force term ``C_i (x_i^d - x_i)`` of eq. (22), normal forces only.

    ``desired``: the normal force x_i^d each finger should press with (force unit, one per
    finger); ``compliance``: C_i, the finger speed along the inward normal per unit of force error
    (length / (force s)); ``stiffness``: the finger servo's stiffness against the rigid object
    (force / length), which turns the commanded normal motion into force; ``initial``: the normal
    forces at t = 0 (default 0).
    """

    desired: tuple[NonNegativeFloat, ...]
    compliance: PositiveFloat
    stiffness: PositiveFloat
    initial: Optional[tuple[NonNegativeFloat, ...]] = None


@dataclass(frozen=True, config=_CONFIG)
class ServoSpec:
    """The ``servo:`` section. Defaults: ``time_step`` 1 ms (a 1 kHz control loop), every 10th
    step recorded, two-step Adams-Bashforth integration, no force term; ``engine`` ``auto`` (the
    compiled loop where it applies, the numpy reference elsewhere; ``reference`` forces numpy)."""

    fingertip_radius: PositiveFloat
    fingers: tuple[FingerSpec, ...]
    motion: MotionSpec
    gain: PositiveFloat
    time_step: PositiveFloat = 0.001
    record_every: PositiveInt = 10
    integrator: Literal["adams_bashforth", "heun"] = "adams_bashforth"
    forces: Optional[ForcesSpec] = None
    engine: Literal["auto", "compiled", "reference"] = "auto"


def check_servo(spec: ServoSpec, count: int, file: str = "<job>") -> None:
    """Cross-field checks of a servo section for a job with ``count`` contacts; SpecError with
    the key path of the offending value."""
    k = len(spec.fingers)
    if k != count:
        raise SpecError(file, "servo.fingers", f"needs one entry per contact (contacts.count = {count}), got {k}")
    if k < 2:
        raise SpecError(file, "servo.fingers", "at least two fingers are needed")
    if spec.forces is not None:
        for key in ("desired", "initial"):
            given = getattr(spec.forces, key)
            if given is not None and len(given) != k:
                raise SpecError(file, f"servo.forces.{key}", f"needs one entry per finger ({k}), got {len(given)}")
    total = spec.motion.total_time
    if spec.time_step > total:
        raise SpecError(file, "servo.time_step", f"is longer than the motion ({total} s)")
    steps = total / spec.time_step
    if steps > MAX_STEPS:
        raise SpecError(file, "servo.time_step", f"gives {steps:.3g} steps, more than {MAX_STEPS}")
    # explicit integration of -lambda grad g3: the Hessian of |sum n_i|^2 in (u, v) is at most 4k
    # in norm, so lambda * dt * 4k <= 1/2 keeps every step inside the stable range of both methods
    # (Adams-Bashforth 2: lambda * dt * |H| < 1; Heun: < 2)
    if spec.gain * spec.time_step * 4 * k > 0.5:
        limit = 0.5 / (spec.gain * 4 * k)
        raise SpecError(file, "servo.time_step", f"must be at most {limit:.3g} s for gain {spec.gain} and {k} fingers")


def steps_of(spec: ServoSpec) -> int:
    """Number of integration steps: the motion's duration over the time step, rounded up."""
    return max(1, math.ceil(spec.motion.total_time / spec.time_step - 1e-9))
