"""The sphere cover's bracket of the L1 radius (the kernel: :mod:`graspplan.quality.epsilon.cover_kernels`).

:func:`cover_bracket` proves ``r >= upper (1 - COVER_SHARE target)`` over the whole sphere; the
bracket (:mod:`graspplan.quality.epsilon.bracket`) takes it for four or more point contacts, for
soft fingers' L1, and for three point contacts where Qhull or the last resort would build the
polytope (docs/quality.md, "the sphere cover").
"""

from __future__ import annotations

import numpy as np

from ... import native
from ...kernel_codes import BUDGET, CERTIFIED
from .support_function import SupportFunction
from .worst_direction import WorstDirection, as_worst, kernel_data, refine


#: the sphere cover (:mod:`graspplan.quality.epsilon.cover_kernels`) brackets L1 for this many
#: FPC / PCWF contacts or more (three take the enumerated hulls, faster still), its lower end
#: ``upper (1 - COVER_SHARE * target)``; ``COVER`` off, or a support function on the reference
#: path: Qhull's polytopes as before (the tests compare both)
COVER_CONTACTS = 4
COVER_SHARE = 0.9
COVER = True
#: boxes the cover examines at most (then Qhull's path takes over), support points it may add,
#: and its attempts (each after a search from a direction where it found h below its lower end)
COVER_BOXES, COVER_POINTS, COVER_ATTEMPTS = 20000, 400, 3


def covers(support: SupportFunction) -> bool:
    """Whether the sphere cover may bracket: it is compiled (numba), so not on the reference path
    (``support.compiled`` off: a job that runs no kernels never loads numba)."""
    return COVER and support.compiled


def certify(support: SupportFunction, initial: np.ndarray, level: float):
    """:func:`cover_kernels.certify` of ``h >= level`` from the points ``initial`` of K, with room
    for ``COVER_POINTS`` more: ``(status, boxes, programs, points, direction)``."""
    points = np.zeros((len(initial) + COVER_POINTS, 6))
    points[: len(initial)] = initial
    return native.kernel("certify")(points, len(initial), support.a, support.M, kernel_data(support).rows, level, COVER_BOXES)


def cover_bracket(support: SupportFunction, worst: WorstDirection, target: float, first_stage) -> tuple:
    """Prove ``h >= upper (1 - COVER_SHARE target)`` on the whole sphere (L1 with four or more FPC /
    PCWF contacts, or with soft fingers) by branch and bound (:func:`cover_kernels.certify`), from
    the points ``first_stage(worst)`` of K (the bracket's first focused polygons) and the exact
    support points it adds. Where it meets a direction whose h is below that end (a basin the
    worst-direction search missed), or one it cannot prove, the local search from there runs and
    a lower minimum restarts it. Returns ``((lower, points, attempts) or None, worst)``, ``worst``
    the lowest worst direction it met; None where it gives up (the box budget, or nothing lower
    found), and Qhull's polytopes then bracket as before. benchmarks/bench_bracket_qhull.py
    measures both."""
    for attempt in range(1, COVER_ATTEMPTS + 1):
        upper = worst.value
        lower = upper * (1.0 - COVER_SHARE * target)
        status, _, _, count, direction = certify(support, first_stage(worst), lower)
        if status == CERTIFIED:
            return (lower, int(count), attempt), worst
        if status == BUDGET:
            return None, worst
        value, found, force, steps = refine(support, direction)
        if not value < upper * (1.0 - 1e-12):
            return None, worst
        worst = as_worst(support, value, found, force, worst.steps + steps)
    return None, worst
