"""One tolerances object, passed down to every numerical routine."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tolerances:
    """Numerical tolerances, documented per field.

    Attributes
    ----------
    unit_normal : float
        Allowed deviation of ``|n|`` from 1 for a user-given normal.
    rank : float
        Relative singular-value threshold below which the grasp map is rank deficient.
    certificate : float
        Slack allowed by ``verify`` on residuals, relative to the force scale.
    distinct : float
        Two grasps are the same when every contact (after the best permutation of
        identical fingers) moved by less than this fraction of the object's size.
    line_search_shrink : float
        Backtracking factor of the monotone line search.
    armijo : float
        Sufficient-decrease constant of the line search.
    surface_distance : float
        How far a given contact may be from the object's surface, relative to the object's size
        (``evaluate`` and ``verify``; result files keep 12 significant digits, about 1e-12).
    surface_normal_degrees : float
        Largest angle, in degrees, between a given normal and the surface's normal there.
    strict : bool
        Strict mode (switched on by the tests): inner-solver warnings become errors.
    """

    unit_normal: float = 1e-6
    rank: float = 1e-10
    certificate: float = 1e-7
    distinct: float = 1e-3
    line_search_shrink: float = 0.5
    armijo: float = 1e-4
    surface_distance: float = 1e-6
    surface_normal_degrees: float = 0.01
    strict: bool = False


DEFAULT = Tolerances()
