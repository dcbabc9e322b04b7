"""``verify``'s checks of a result's ``global`` section (docs/global.md), plain arithmetic only.

What can be re-checked cheaply: the section's own consistency (numbers, ``lower <= upper``,
``gap = upper - lower``, ``proven`` only with the gap met) and that the best grasp, whose value
verify has recomputed from its contacts, attains the stated ``upper`` (the incumbent is in the
file), and on the sample of pruned boxes the result keeps (``global.pruned``): the bound
arithmetic recomputed (plain numpy interval arithmetic, :mod:`graspplan.global_search.bounds`)
and the closed form sampled in each box. The lower bound as a whole rests on every box, which a
result does not keep: it is listed as not checked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .contacts import ContactModel, ContactSet
from .global_search.bounds import BoxBounds
from .global_search.domain import reduced_domain
from .global_search.radius import RADIUS, Objective, RadiusBounds, attained
from .quality.simplified import SimplifiedAnalyticCenter, SimplifiedMaxTransfer
from .surfaces import Ellipsoid, Sphere, Superquadric

#: keys a ``global`` section must have (CONTRACT.md)
REQUIRED = ("lower", "upper", "gap", "proven", "boxes", "seconds")
#: relative agreement of the stated upper bound and the best grasp's value (12 digits are written)
MATCH = 1e-9


def _number(section: dict, key: str):
    value = section.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"global.{key} = {value!r} is not a finite number")
    return float(value)


def check_global(data: dict) -> str:
    """``""`` when the result's ``global`` section holds, else the first failure."""
    section = data.get("global")
    if not isinstance(section, dict):
        return "global must be a mapping"
    missing = [key for key in REQUIRED if key not in section]
    if missing:
        return f"global.{missing[0]}: required key is missing"
    if not isinstance(section["proven"], bool):
        return f"global.proven = {section['proven']!r} is not a boolean"
    name = (data.get("job") or {}).get("quality") if isinstance(data.get("job"), dict) else None
    try:
        if name == "max_normal_force" and section.get("upper") is None and section.get("gap") is None:
            # g2 = 1 / 0: no grasp found is force closure, so the upper bound is infinite (null)
            if section["proven"]:
                return "global.proven is true but global.upper is null (infinite)"
            lower, upper, gap = _number(section, "lower"), math.inf, math.inf
        else:
            lower, upper, gap = (_number(section, key) for key in ("lower", "upper", "gap"))
        boxes = _number(section, "boxes")
        target = _number(section, "target_gap") if "target_gap" in section else None
    except ValueError as error:
        return str(error)
    if not math.isfinite(upper):
        return "" if attained(name, data.get("grasps") or []) == math.inf else "global.upper is null but a grasp is force closure"
    scale = max(1.0, abs(upper))
    if boxes < 0 or boxes != int(boxes):
        return f"global.boxes = {section['boxes']!r} is not a count"
    if lower > upper + MATCH * scale:
        return f"global.lower = {lower!r} is above global.upper = {upper!r}"
    if abs(gap - (upper - lower)) > MATCH * scale:
        return f"global.gap = {gap!r} but upper - lower = {upper - lower!r}"
    if section["proven"]:
        if target is None:
            return "global.proven is true but global.target_gap is missing"
        if gap > target * scale * (1 + MATCH):
            return f"global.proven is true but global.gap = {gap!r} exceeds the target {target!r}"
    grasps = data.get("grasps") or []
    if not grasps:
        return "global: the result has no grasp attaining global.upper"
    quality = grasps[0].get("quality") if isinstance(grasps[0], dict) else None
    value = quality.get("value") if isinstance(quality, dict) else None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return "global: the best grasp has no quality value"
    # the incumbent is the best grasp: the upper end of a minimum's bounds, the lower of a maximum's
    stated, key = (upper, "upper") if quality.get("sense") == "minimise" else (lower, "lower")
    if name in RADIUS:
        # its value is the best certified bracket end among the grasps (docs/global.md)
        best = attained(name, grasps)
        expected = -best if name == "epsilon_l1" else best
        if abs(expected - stated) > MATCH * scale:
            return f"global.{key} = {stated!r} but the grasps' best certified bracket end is {expected!r}"
        return ""
    if abs(float(value) - stated) > MATCH * scale:
        return f"global.{key} = {stated!r} but the best grasp's value is {value!r}"
    return ""


# -- the pruned boxes a result keeps ---------------------------------------------------------------
#: points sampled in each kept box (besides its corners and centre), with a fixed seed
SAMPLES = 32


class _ClosedForm:
    """What :class:`graspplan.global_search.bounds.BoxBounds` needs of a problem, built from the
    result's job with the closed-form quality alone (no registry, no solver)."""

    def __init__(self, surface, quality, template):
        self.surface, self.quality, self.template = surface, quality, template

    def contacts(self, sample):
        t = self.template
        return ContactSet.trusted(sample.points, sample.normals, t.models, t.mu, t.torsion_mu, t.torque_scale)

    def evaluate(self, sample, gradient=False):
        return self.quality.evaluate(self.contacts(sample), gradient=False)


@dataclass(frozen=True)
class _Template:
    models: tuple
    mu: np.ndarray
    torsion_mu: np.ndarray
    torque_scale: float


def _surface_of(spec: dict):
    if "sphere" in spec:
        return Sphere(spec["sphere"]["radius"])
    if "ellipsoid" in spec:
        return Ellipsoid(spec["ellipsoid"]["radii"])
    if "superquadric" in spec:
        return Superquadric(spec["superquadric"]["radii"], spec["superquadric"]["exponents"])
    raise ValueError("the object is not a parametric surface")


def _problem_of(data: dict):
    """``(problem, domain)`` of the simplified functions, or ``(RadiusBounds, domain)``."""
    job, frame = data.get("job") or {}, data.get("frame") or {}
    contacts = job["contacts"]
    k = int(contacts["count"])
    template = _Template(
        (ContactModel(contacts["model"]),) * k,
        np.full(k, float(contacts.get("mu") or 0.0)),
        np.full(k, float(contacts.get("torsion_mu") or 0.0)),
        float(frame.get("torque_scale", job.get("torque_scale"))),
    )
    surface = _surface_of(job["object"])
    domain = reduced_domain(surface, k)
    if job["quality"] in RADIUS:
        return RadiusBounds(template, domain), domain
    qualities = {"simplified_analytic_center": SimplifiedAnalyticCenter, "simplified_max_transfer": SimplifiedMaxTransfer}
    quality = qualities[job["quality"]]()
    return _ClosedForm(surface, quality, template), domain


def check_pruned(data: dict) -> str:
    """Re-check the kept pruned boxes: each box's stated bound is at least the certified
    ``global.lower``, the bound arithmetic recomputed on the box gives at least the stated bound,
    and the closed form at the box's corners, centre and sampled points is never below it."""
    section = data["global"]
    kept = section.get("pruned", [])
    if not isinstance(kept, list):
        return "global.pruned must be a list"
    if not kept:
        return ""
    try:
        problem, domain = _problem_of(data)
    except (KeyError, TypeError, ValueError) as error:
        return f"global.pruned: the job cannot be rebuilt ({type(error).__name__}: {error})"
    if isinstance(problem, RadiusBounds):
        return _check_radius_boxes(data, kept, problem, domain)
    d = domain.dimension
    lower_all = float(section["lower"])
    rng = np.random.default_rng(0)
    bounds = BoxBounds(problem, domain)
    for index, entry in enumerate(kept):
        where = f"global.pruned[{index}]"
        try:
            lo, hi = _box(entry, domain)
            stated = float(entry["lower"])
        except (KeyError, TypeError, ValueError):
            return f"{where}: needs lo and hi of {d} numbers and a lower bound"
        except _NotABox as error:
            return f"{where}: {error}"
        if not math.isfinite(stated):
            return f"{where}: not finite"
        scale = max(1.0, abs(stated))
        if stated < lower_all - MATCH * scale:
            return f"{where}: its bound {stated!r} is below global.lower = {lower_all!r}"
        centre = domain.samples(0.5 * (lo + hi)[None])
        recomputed = float(bounds.lower(lo[None], hi[None], centre)[0])
        if recomputed < stated - MATCH * scale:
            return f"{where}: the bound arithmetic gives {recomputed!r}, below the stated {stated!r}"
        values = bounds.values(domain.samples(_sampled(rng, lo, hi)))
        if values.min() < stated - MATCH * scale:
            return f"{where}: the quality is {values.min()!r} inside the box, below its bound {stated!r}"
    return ""


class _NotABox(Exception):
    """A kept box that is not finite or not inside the search domain (its message says which)."""


def _box(entry: dict, domain) -> tuple:
    """``(lo, hi)`` of a kept box: KeyError, TypeError or ValueError when they are not d numbers
    each, :class:`_NotABox` when they are not finite or not a box of the search domain."""
    d = domain.dimension
    lo = np.asarray(entry["lo"], dtype=float).reshape(d)
    hi = np.asarray(entry["hi"], dtype=float).reshape(d)
    if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
        raise _NotABox("not finite")
    # (the result writes 12 significant digits: a box may stick out of the domain by 1e-11)
    if (lo > hi).any() or (lo < domain.lower - 1e-9).any() or (hi > domain.upper + 1e-9).any():
        raise _NotABox("not a box of the search domain")
    return lo, hi


def _sampled(rng, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """8 random corners, ``SAMPLES`` random points and the centre of the box ``[lo, hi]``."""
    d = len(lo)
    if not d:
        return np.zeros((1, 0))
    corners = np.where(rng.random((8, d)) < 0.5, lo, hi)
    inside = lo + rng.random((SAMPLES, d)) * (hi - lo)
    return np.concatenate([corners, inside, 0.5 * (lo + hi)[None]])


def _check_radius_boxes(data: dict, kept: list, bounds: RadiusBounds, domain) -> str:
    """The kept boxes of ``epsilon_l1`` and ``max_normal_force``, each with ``radius`` (a bound U
    of r over the box) and the ``directions`` D that gave it: U respects the section's bounds
    (``U <= global.upper`` for the maximised epsilon, ``1 / U >= global.lower`` for g2), the
    interval arithmetic recomputed with D gives at most U, and at the box's corners, centre and
    sampled points the closed form ``min_{d in D} h_x(d) / |d|`` (through the grasp map) is at
    most U."""
    section = data["global"]
    objective = Objective(data["job"]["quality"])
    d = domain.dimension
    rng = np.random.default_rng(0)
    for index, entry in enumerate(kept):
        where = f"global.pruned[{index}]"
        try:
            lo, hi = _box(entry, domain)
            stated = float(entry["radius"])
            D = np.asarray(entry["directions"], dtype=float).reshape(-1, 6)
        except (KeyError, TypeError, ValueError):
            return f"{where}: needs lo and hi of {d} numbers, a radius bound and directions of 6 numbers each"
        except _NotABox as error:
            return f"{where}: {error}"
        if not (np.isfinite(D).all() and math.isfinite(stated)):
            return f"{where}: not finite"
        if not len(D) or not (np.abs(D).max(axis=1) > 0).all() or stated < 0:
            return f"{where}: needs nonzero directions and a radius bound >= 0"
        slack = MATCH * max(1.0, stated)
        if objective.inverse:
            limit, g2 = float(section["lower"]), float(objective.lower_of([stated])[0])
            if g2 < limit - MATCH * max(1.0, abs(limit)):
                return f"{where}: its bound 1 / {stated!r} is below global.lower = {limit!r}"
        elif stated > float(section["upper"]) + slack:
            return f"{where}: its bound {stated!r} is above global.upper = {section['upper']!r}"
        radius = float(bounds.upper(lo[None], hi[None], [D])[0][0])
        if radius > stated + slack:
            return f"{where}: the bound arithmetic with its directions gives r <= {radius!r}, above the stated {stated!r}"
        h = float(bounds.support(domain.samples(_sampled(rng, lo, hi)), D).min(axis=1).max())
        if h > stated + slack:
            return f"{where}: min over its directions of h(d) / |d| is {h!r} inside the box, above its bound {stated!r}"
    return ""
