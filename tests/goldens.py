"""Golden result files: a tolerant comparison (which configs they come from, and how a document is
made: :mod:`scripts.goldens`)."""

from __future__ import annotations

import json
import math
from pathlib import Path

from graspplan.evaluate import evaluate_job
from graspplan.result import clean
from graspplan.quality.epsilon.bracket import WIDTH
from graspplan.spec import load_job


#: integer keys that count iterations: compared within ITERATION_BAND, not exactly (another
#: machine's floating point can move an Armijo decision and so a flow's length by a few steps)
COUNTS = {"iterations", "phase_one_iterations"}
#: keys of position-like numbers (first order in where a flow stops): GEOMETRY_RTOL, with an absolute
#: floor of GEOMETRY_RTOL times the object's size
GEOMETRY = {"point", "normal", "coords", "points", "internal_force", "direction"}
#: per-iteration histories (in ``runs``): length within the band, first and last entries compared
HISTORY = {"value", "points", "coords"}
#: keys whose value is not compared (the key must still be there): graspplan's version, which a
#: release changes without changing a result
UNCOMPARED = {"graspplan_version"}
#: the stationarity of a flow that did not converge (search.hint): a reading of the gradient where
#: the flow stopped, first order in that point and, at a kink, not continuous there; compared to
#: within a factor of two (the verdict and the reading beside it are compared exactly)
READING = {"stationarity"}
READING_RTOL = 0.5
VALUE_RTOL = 1e-6  # quality.value: what the search optimises (second order at an optimum)
OTHER_RTOL = 1e-5  # every other number of the search (iterates, histories, stats)
WIDE = 1e-2  # the most a golden focused L1 bracket wider than WIDTH loosens its own comparison
#: the numbers a grasp's contacts determine (``metrics``, ``bounds``, ``certificate``): first order in
#: where the flow stopped, which may move by GEOMETRY_RTOL, times a metric's sensitivity (up to
#: about 100 for the small simplified values at a g1 optimum). The metric code itself is held to
#: OTHER_RTOL at fixed contacts by :func:`metric_differences` (the golden's own contacts).
AT_CONTACTS = {"metrics", "bounds", "certificate"}
FIRST_ORDER_RTOL = 1e-3
GEOMETRY_RTOL = 1e-5
ABSOLUTE = 1e-9  # values that converge to zero are compared absolutely


def metric_differences(config: Path, golden_path: Path) -> list:
    """Where ``graspplan evaluate`` of the golden's own contacts differs from the golden's metrics,
    brackets and certificates (to OTHER_RTOL): the metric code at fixed points, apart from where
    the search stopped."""
    job = load_job(config)
    expected = json.loads(golden_path.read_text())
    actual = json.loads(json.dumps(clean(evaluate_job(job, golden_path, str(config), config.parent))))
    size = float(expected.get("frame", {}).get("size", 1.0))
    found = []
    for g, (a, e) in enumerate(zip(actual["grasps"], expected["grasps"])):
        for section in sorted(AT_CONTACTS):
            mine, theirs = a.get(section), e.get(section)
            if section == "bounds" and isinstance(mine, dict) and isinstance(theirs, dict):
                # where the inner polytope degenerates (Qhull on Example 4's nearly flat wrench set)
                # the bracket falls back to [0, upper] (max_normal_force [lower, None]): weaker, not
                # wrong, and it flips with the 12th digit of the contacts; compare the others
                mine, theirs = dict(mine), dict(theirs)
                for name in list(theirs):
                    if _fell_back(mine.get(name), name) or _fell_back(theirs.get(name), name):
                        mine.pop(name, None), theirs.pop(name, None)
            if isinstance(mine, dict) and isinstance(theirs, dict) and section in ("bounds", "metrics"):
                # a bracket stops once its width is at most WIDTH, and how it gets there is a
                # discrete choice (the support-point placement; the focused L1 polygons' facet
                # angles and refinements): on a grasp with many nearly equal worst directions
                # (Examples 1, 4 and 5) a change in the 12th digit of the contacts moves its lower
                # end within that width. A support-point bracketed metric's value is its bracket's
                # upper end, h at the lowest worst direction the probes found: where a dozen minima
                # lie within 0.7 % (Example 1's grasp), which one they find moves the same way.
                # Those are held to WIDTH; a focused L1 bracket that stayed wider than WIDTH to its
                # own relative width, at most WIDE (Example 5's symmetric grasps, 2e-3 to 5e-3 after
                # every stage: which stage's polytope gives the lower end, and whether Qhull builds
                # it, changes with the 12th digit of the contacts); the focused L1 values (h at the
                # search's d*) to OTHER_RTOL
                mine, theirs = dict(mine), dict(theirs)
                models = {contact.get("model") for contact in e.get("contacts", [])}
                bracketed = e.get("bounds") or {}
                loose = [n for n in theirs if n in bracketed and (section == "bounds" or _support_point_bracket(n, models))]
                for name in loose:
                    own = 0.0 if _support_point_bracket(name, models) else min(WIDE, _relative_width(bracketed.get(name)))
                    tolerance = max(WIDTH, own)
                    found += _compare(mine.pop(name, None), theirs.pop(name), f".grasps[{g}].{section}.{name}", size, tolerance)
            found += _compare(mine, theirs, f".grasps[{g}].{section}", size, OTHER_RTOL)
    if len(actual["grasps"]) != len(expected["grasps"]):
        found.append(f".grasps: {len(actual['grasps'])} evaluated, golden {len(expected['grasps'])}")
    return found


def _support_point_bracket(name: str, models: set) -> bool:
    """Whether the bracket of metric ``name`` comes from the support-point placement (every budget
    but L1 with only FPC / PCWF contacts, whose focused polygons move smoothly with the contacts)."""
    return name not in ("epsilon_l1", "max_normal_force") or not models <= {"fpc", "pcwf"}


def _relative_width(interval) -> float:
    """``(upper - lower) / upper`` of a golden bracket ``[lower, upper]`` (0 where it is not two
    positive finite numbers: an unbounded upper end, a fallback)."""
    if not isinstance(interval, list) or len(interval) != 2 or not all(isinstance(v, (int, float)) for v in interval):
        return 0.0
    lower, upper = interval
    return (upper - lower) / upper if math.isfinite(upper) and upper > 0 and math.isfinite(lower) else 0.0


def _fell_back(interval, name: str) -> bool:
    """A bracket whose inner polytope failed: lower end 0 (or, for 1 / epsilon, upper end None)."""
    if not isinstance(interval, list) or len(interval) != 2:
        return False
    return interval[1] is None if name == "max_normal_force" else interval[0] == 0.0


def within_band(actual: int, expected: int) -> bool:
    """Iteration counts agree when they differ by at most 3 or a quarter of the expected count."""
    return abs(actual - expected) <= max(3, 0.25 * expected)


def differences(actual, expected, path="", size=1.0):
    """Every place where a result document differs from its golden one (a list of strings).

    Keys, lengths, strings, booleans and the other integers must be equal; ``quality.value`` agrees
    to ``VALUE_RTOL``, position-like numbers (``GEOMETRY``) to ``GEOMETRY_RTOL`` relative or
    ``GEOMETRY_RTOL * size`` absolute, other floats to ``OTHER_RTOL`` (absolute ``ABSOLUTE`` near 0);
    iteration counts within :func:`within_band`; a history in ``runs`` by its length (within the band),
    its first entry (the start) and its last (where the flow stopped).
    """
    if not path and isinstance(expected, dict):
        size = float(expected.get("frame", {}).get("size", size))
    return _compare(actual, expected, path, size, OTHER_RTOL)


def _compare(actual, expected, path, size, rtol, absolute=ABSOLUTE):
    key = path.rsplit(".", 1)[-1].split("[", 1)[0]
    if isinstance(expected, dict):
        if not isinstance(actual, dict) or list(actual) != list(expected):
            return [f"{path}: keys {list(actual) if isinstance(actual, dict) else type(actual).__name__} != {list(expected)}"]
        found = []
        for name in expected:
            if name in UNCOMPARED:
                continue
            child = f"{path}.{name}"
            tolerance = VALUE_RTOL if child.endswith(".quality.value") else rtol
            if name in AT_CONTACTS and ".grasps[" in child and rtol == OTHER_RTOL:
                tolerance = FIRST_ORDER_RTOL
            found += _compare(actual[name], expected[name], child, size, tolerance, absolute)
        return found
    if isinstance(expected, list):
        if not isinstance(actual, list):
            return [f"{path}: {type(actual).__name__} != list"]
        if key in HISTORY and ".runs[" in path:
            if not expected or not actual or not within_band(len(actual) - 1, len(expected) - 1):
                return [f"{path}: {len(actual)} iterates, golden {len(expected)}"]
            found = _compare(actual[0], expected[0], f"{path}[0]", size, rtol, absolute)
            return found + _compare(actual[-1], expected[-1], f"{path}[-1]", size, rtol, absolute)
        if len(actual) != len(expected):
            return [f"{path}: length {len(actual)} != {len(expected)}"]
        found = []
        for i, (a, e) in enumerate(zip(actual, expected)):
            found += _compare(a, e, f"{path}[{i}]", size, rtol, absolute)
        return found
    if key in GEOMETRY:
        rtol, absolute = GEOMETRY_RTOL, GEOMETRY_RTOL * size
    if key in READING:
        rtol = READING_RTOL
    if isinstance(expected, float) and isinstance(actual, (int, float)) and not isinstance(actual, bool):
        if not math.isclose(actual, expected, rel_tol=rtol, abs_tol=absolute):
            return [f"{path}: {actual} != {expected}"]
        return []
    if key in COUNTS and isinstance(expected, int) and isinstance(actual, int) and not isinstance(actual, bool):
        return [] if within_band(actual, expected) else [f"{path}: {actual} iterations, golden {expected} (outside the band)"]
    if actual != expected or type(actual) is not type(expected):
        return [f"{path}: {actual!r} != {expected!r}"]
    return []
