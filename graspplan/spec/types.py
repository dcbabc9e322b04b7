"""The pydantic types every job-spec section is built from, defined once.

Every section is a frozen pydantic dataclass with :data:`CONFIG` (``extra="forbid"``: an unknown
key is an error) and strict field types (no coercion of ``"1"`` to ``1``, no NaN or infinity).
Lengths and friction coefficients lie within :mod:`graspplan.limits` (docs/jobs.md, "Limits").
"""

from __future__ import annotations

from typing import Annotated

from pydantic import ConfigDict, Field

from .. import limits

#: the config of every spec dataclass: unknown keys are errors
CONFIG = ConfigDict(extra="forbid")

Int = Annotated[int, Field(strict=True)]
PositiveInt = Annotated[int, Field(strict=True, ge=1)]
NonNegativeInt = Annotated[int, Field(strict=True, ge=0)]
Float = Annotated[float, Field(strict=True, allow_inf_nan=False)]
PositiveFloat = Annotated[float, Field(strict=True, gt=0, allow_inf_nan=False)]
NonNegativeFloat = Annotated[float, Field(strict=True, ge=0, allow_inf_nan=False)]
Bool = Annotated[bool, Field(strict=True)]
Vector3 = tuple[Float, Float, Float]

#: a length of the object, within [MIN_LENGTH, MAX_LENGTH]
Length = Annotated[float, Field(strict=True, ge=limits.MIN_LENGTH, le=limits.MAX_LENGTH, allow_inf_nan=False)]
PositiveVector3 = tuple[Length, Length, Length]
#: a coordinate of the object's frame, within [-MAX_LENGTH, MAX_LENGTH]
Coordinate = Annotated[float, Field(strict=True, ge=-limits.MAX_LENGTH, le=limits.MAX_LENGTH, allow_inf_nan=False)]
CoordinateVector3 = tuple[Coordinate, Coordinate, Coordinate]
#: a friction coefficient, within [MIN_FRICTION, MAX_FRICTION]
Friction = Annotated[float, Field(strict=True, ge=limits.MIN_FRICTION, le=limits.MAX_FRICTION, allow_inf_nan=False)]
