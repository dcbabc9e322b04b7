"""Validators for numbers read from files (pytransform3d's ``check_*`` habit: coerce and return).

Shared by ``evaluate`` (contacts files) and ``verify`` (result files), so "a finite number" and
"a finite vector of length 3" mean the same everywhere. JSON as Python reads it allows ``NaN``,
``Infinity`` and ``1e400`` (which becomes ``inf``); each of these, a bool, a string, or an integer
too large for a float, is refused with a :class:`ValueCheckError` carrying the key path.
"""

from __future__ import annotations

import math

import numpy as np


class ValueCheckError(ValueError):
    """A value is not what its key needs.

    Parameters
    ----------
    key : str
        Dotted key path of the value (``grasps[0].contacts[1].point``).
    message : str
        What is wrong, for a human.
    """

    def __init__(self, key: str, message: str):
        self.key = key
        self.message = message
        super().__init__(f"{key}: {message}" if key else message)


def _describe(value) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def check_number(value, key: str, *, positive: bool = False, nonnegative: bool = False) -> float:
    """A finite float (not a bool, not a string, not NaN or infinite).

    Parameters
    ----------
    value : object
        As read from JSON.
    key : str
        Key path for the message.
    positive, nonnegative : bool
        Also require ``> 0`` or ``>= 0``.

    Returns
    -------
    float
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueCheckError(key, f"must be a number (got {_describe(value)})")
    try:
        number = float(value)
    except OverflowError:
        raise ValueCheckError(key, "must be a finite number (got an integer too large for a float)") from None
    if not math.isfinite(number):
        raise ValueCheckError(key, f"must be a finite number (got {number!r})")
    if positive and not number > 0:
        raise ValueCheckError(key, f"must be positive (got {number!r})")
    if nonnegative and not number >= 0:
        raise ValueCheckError(key, f"must not be negative (got {number!r})")
    return number


def check_vector(value, length: int, key: str) -> np.ndarray:
    """A list of ``length`` finite numbers as a float array of shape ``(length,)``."""
    if not isinstance(value, (list, tuple)) or len(value) != length:
        raise ValueCheckError(key, f"must be a list of {length} numbers")
    return np.array([check_number(v, f"{key}[{i}]") for i, v in enumerate(value)], dtype=float)


def check_unit_vector(value, key: str, tolerance: float = 1e-6) -> np.ndarray:
    """A finite 3-vector of length 1 within ``tolerance``; returned as given (not renormalised)."""
    vector = check_vector(value, 3, key)
    length = float(np.linalg.norm(vector))
    if abs(length - 1.0) > tolerance:
        raise ValueCheckError(key, f"must be a unit vector (|n| = {length:.12g})")
    return vector


def check_list(value, key: str, *, limit: int | None = None, nonempty: bool = False) -> list:
    """A JSON list, optionally non-empty and at most ``limit`` long."""
    if not isinstance(value, list):
        raise ValueCheckError(key, "must be a list")
    if nonempty and not value:
        raise ValueCheckError(key, "must not be empty")
    if limit is not None and len(value) > limit:
        raise ValueCheckError(key, f"has {len(value)} entries, at most {limit} are accepted")
    return value
