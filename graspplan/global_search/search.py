"""The global search: branch and bound over the symmetry-reduced boxes, with flows as incumbents.

:func:`run_global` takes the problem and the best grasp the multi-start flows found (the first
incumbent), and runs :func:`graspplan.solvers.branch_bound.minimise` on the boxes of
:func:`graspplan.global_search.domain.reduced_domain` with the bounds of
:class:`graspplan.global_search.bounds.BoxBounds`. Each bounded box's centre is evaluated (an
upper bound of the minimum); when a centre beats the incumbent a gradient flow is started there
and its end point, when better, becomes the incumbent (a point of the surface, possibly outside
the box: any point's value bounds the minimum from above). The search ends when
``upper - lower <= gap * max(1, |upper|)`` (``proven``) or at the time limit (the bounds reached,
``proven: false``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import SolverError, SurfaceError
from ..flow import FlowSettings, StopReason, gradient_flow
from ..solvers.branch_bound import Bound, minimise
from ..surfaces import StarSurface
from .bounds import SUPPORTED, BoxBounds
from .domain import Domain, reduced_domain
from .radius import AXES, MAX_DIRECTIONS, RADIUS, Objective, RadiusBounds

#: most contacts the global search takes (the box dimension grows as 2k)
MAX_GLOBAL_CONTACTS = 3
#: boxes bounded per call of the vectorised bound
BATCH = 64
#: pruned boxes a result keeps (a uniform sample) for ``verify`` to re-check
KEPT = 16
#: children inherit their parent's bound directions (radius bounds; off: every box is solved, the
#: benchmark's baseline)
INHERIT = True
#: the radius functions' search stops at this fraction of the job's gap (run_global)
RADIUS_AIM = 0.5
#: brackets of centres no better than the best value seen (tried for a tighter bracket) that may fail
#: to tighten the incumbent by half the gap: this many, and one more per ``BOXES_PER_MISS`` boxes
#: bounded (a bracket costs 20-400 ms, about a hundred boxes' bounds)
MISSED_BRACKETS = 3
BOXES_PER_MISS = 100
#: largest number of boxes bounded in one run (memory: the open boxes are kept in a heap)
MAX_BOXES = 2_000_000


def unsupported(surface, quality_name: str, count: int) -> str:
    """Why the global search cannot run on this job ("" when it can)."""
    if not isinstance(surface, StarSurface):
        return f"needs a parametric surface (sphere, ellipsoid, superquadric), not a {surface.kind}"
    if quality_name not in SUPPORTED + RADIUS:
        return f"has certified box bounds for {', '.join(SUPPORTED + RADIUS)} only, not {quality_name}"
    if count > MAX_GLOBAL_CONTACTS:
        return f"takes at most {MAX_GLOBAL_CONTACTS} contacts, got {count}"
    return ""


@dataclass
class GlobalOutcome:
    """What the global search reached: ``lower <= min f <= upper`` for the minimised form ``f``
    of the job's quality (the quality itself, or ``-epsilon_l1`` when ``maximise``);
    :meth:`record` writes the bounds of the quality's own optimum."""

    lower: float
    upper: float
    proven: bool
    boxes: int
    seconds: float
    stopped: str
    open_boxes: int
    target_gap: float
    flows: int
    symmetries: tuple
    sample: object = None  # the incumbent's SurfaceSample
    flow: object = None  # the FlowResult that found it, when a flow of the search did
    pruned: list = field(default_factory=list)
    bound: float = math.inf  # the boxes' own least lower bound of f (without the incumbent)
    maximise: bool = False  # the quality is maximised (f = -quality)
    radius: bool = False  # epsilon_l1 or max_normal_force: the incumbent is a bracketed grasp
    solves: int = 0  # radius bounds: box centres solved exactly
    brackets: int = 0  # radius bounds: incumbents bracketed

    @property
    def gap(self) -> float:
        return self.upper - self.lower

    def record(self) -> dict:
        """The result's ``global`` section (with ``pruned``: the sample of pruned boxes kept)."""
        lower, upper = (-self.upper, -self.lower) if self.maximise else (self.lower, self.upper)
        section = {
            "lower": lower,
            "upper": upper,
            "gap": upper - lower if math.isfinite(upper - lower) else None,
            "proven": self.proven,
            "boxes": self.boxes,
            "seconds": round(self.seconds, 3),
            "target_gap": self.target_gap,
            "stopped": self.stopped,
            "open_boxes": self.open_boxes,
            "flows": self.flows,
            "symmetries": list(self.symmetries),
        }
        if self.radius:
            section["solves"], section["brackets"] = self.solves, self.brackets
        if self.pruned:
            section["pruned"] = [self._box(item) for item in self.pruned]
        return section

    def _box(self, item) -> dict:
        box = {"lo": item.region.lo, "hi": item.region.hi}
        if self.radius:  # the certified bound of r over the box and the directions that gave it
            box["radius"], box["directions"] = item.region.radius, item.region.directions
        else:
            box["lower"] = item.lower
        return box


class Box:
    """A box of the domain's coordinates, the coordinate its children will be split across
    (chosen when it is bounded) and, for the radius bounds, the directions of its bound (its
    children inherit them)."""

    __slots__ = ("lo", "hi", "axis", "directions", "radius")

    def __init__(self, lo, hi, directions=None):
        self.lo, self.hi, self.axis, self.directions = lo, hi, None, directions
        self.radius = None  # the radius bound of the box (from its directions), once bounded


class _Search:
    """The bound and split of the driver."""

    def __init__(self, problem, domain: Domain, incumbent: float, settings: FlowSettings, polish: bool = True,
                 bounds=None):
        self.polish = polish
        self.problem = problem
        self.domain = domain
        self.bounds = BoxBounds(problem, domain) if bounds is None else bounds
        self.best = incumbent
        self.settings = settings
        self.flows = 0
        self.best_flow = None

    def bound_many(self, boxes):
        lo = np.array([box.lo for box in boxes])
        hi = np.array([box.hi for box in boxes])
        samples = self.domain.samples(0.5 * (lo + hi))
        values = self.bounds.values(samples)
        lower, shares = self.bounds.lower_and_spread(lo, hi, samples)
        lower = np.minimum(lower, values)
        for box, axis in zip(boxes, split_axes(lo, hi, shares)):
            box.axis = int(axis)
        points = list(samples)
        best = int(np.argmin(values))
        beaten = not math.isfinite(self.best) or values[best] < self.best - 1e-12 * max(1.0, abs(self.best))
        if self.polish and beaten:
            values[best], points[best] = self._polish(samples[best], values[best])
        self.best = min(self.best, float(values[best]))
        return [Bound(float(lower[b]), float(values[b]), points[b]) for b in range(len(boxes))]

    def _polish(self, sample, value):
        """A flow from a box centre that beat the incumbent; its end when better."""
        self.flows += 1
        try:
            flow = gradient_flow(self.problem, sample, self.settings, record=True)
        except (SolverError, SurfaceError):
            return value, sample
        if flow.reason is StopReason.FAILED or flow.evaluation is None or not flow.evaluation.value < value:
            return value, sample
        self.best_flow = flow
        return float(flow.evaluation.value), flow.sample

    def split(self, box):
        lo, hi, j = box.lo, box.hi, box.axis
        middle = 0.5 * (lo[j] + hi[j])
        left_hi, right_lo = hi.copy(), lo.copy()
        left_hi[j] = middle
        right_lo[j] = middle
        inherited = box.directions if INHERIT else None
        children = [Box(lo, left_hi, inherited), Box(right_lo, hi, inherited)]
        keep = self.domain.admissible(np.array([c.lo for c in children]), np.array([c.hi for c in children]))
        return [child for child, ok in zip(children, keep) if ok]


class _RadiusSearch(_Search):
    """The bound and split for ``epsilon_l1`` and ``max_normal_force`` (:mod:`.radius`), searching
    ``f`` (``-r`` or ``1 / r``, :class:`Objective`).

    A box first takes the directions its parent's bound used; only when that bound cannot close it
    is its centre solved (the exact worst-direction search), its worst direction put first and the
    bound recomputed. The centre's exact value only says whether the centre is promising: the
    incumbent is a grasp whose radius is bracketed (its certified lower end), the best centre of a
    batch that beats the incumbent, or the end of a flow started there."""

    def __init__(self, problem, domain: Domain, incumbent: float, settings: FlowSettings, polish: bool = True,
                 gap: float = 0.0):
        super().__init__(problem, domain, incumbent, settings, polish, bounds=RadiusBounds(problem.template, domain))
        self.objective = Objective(problem.quality.name)
        self.best_exact = incumbent  # the least exact (solver's, not certified) f seen
        self.missed = 0  # brackets of centres (without a flow) that did not tighten the incumbent
        self.bounded = 0  # boxes bounded so far
        self.gap = gap
        self.solves = 0
        self.brackets = 0

    def _tolerance(self) -> float:
        return self.gap * max(1.0, abs(self.best)) if math.isfinite(self.best) else self.gap

    def _worst(self, sample):
        """``(r, direction)`` at a centre (the exact solve; ``(nan, None)`` when it fails). A local
        refinement from the parent's direction instead costs a third but, measured, ends in worse
        basins near a max-min optimum (where several worst directions tie) and bounds worse."""
        self.solves += 1
        try:
            r, _, worst, _ = self.problem.quality.solve(self.problem.contacts(sample), bounds=False)
        except SolverError:
            return math.nan, None
        direction = np.asarray(worst.direction, dtype=float)
        if not (np.all(np.isfinite(direction)) and np.any(direction)):
            return float(r), None
        return float(r), direction

    def certified(self, sample) -> float:
        """f's certified upper bound at a grasp, from its radius bracket's lower end (``inf`` when
        the bracket fails)."""
        self.brackets += 1
        try:
            _, _, _, details = self.problem.quality.solve(self.problem.contacts(sample), bounds=True)
        except SolverError:
            return math.inf
        return self.objective.upper_of(float(details["bounds"][0]))

    def _flow_end(self, sample, value: float):
        """``(point, exact f)``: the end of a flow from a promising centre when its (exact) f is
        below the centre's ``value``, else the centre."""
        self.flows += 1
        try:
            flow = gradient_flow(self.problem, sample, self.settings, record=True)
        except (SolverError, SurfaceError):
            return sample, value
        if flow.reason is StopReason.FAILED or flow.evaluation is None:
            return sample, value
        end = self.problem.quality.loss_sign() * flow.evaluation.value
        if not end < value:
            return sample, value
        self.best_flow = flow
        return flow.sample, float(end)

    def bound_many(self, boxes):
        lo = np.array([box.lo for box in boxes])
        hi = np.array([box.hi for box in boxes])
        samples = self.domain.samples(0.5 * (lo + hi))
        B = len(boxes)
        upper = np.full(B, np.inf)
        shares = np.full((B, self.domain.dimension), np.inf)
        inherited = [b for b, box in enumerate(boxes) if box.directions is not None]
        if inherited:
            upper[inherited], shares[inherited] = self.bounds.upper(lo[inherited], hi[inherited], [boxes[b].directions for b in inherited])
        lower = self.objective.lower_of(upper)
        tolerance = self._tolerance()
        needy = [b for b in range(B) if boxes[b].directions is None or not lower[b] >= self.best - tolerance]
        values = np.full(B, np.inf)  # f at the solved centres (exact solves: for choosing, not certified)
        for b in needy:
            r, direction = self._worst(samples[b])
            if math.isfinite(r):
                values[b] = self.objective.of(r)
            old = boxes[b].directions
            if direction is not None:  # the centre's worst direction first, then the parent's
                boxes[b].directions = direction[None] if old is None else np.concatenate([direction[None], old])[:MAX_DIRECTIONS]
            elif old is None:
                boxes[b].directions = AXES  # any directions bound r; these when the solve failed
        if needy:
            # a box's bound is the one its kept directions give (what verify recomputes)
            upper[needy], shares[needy] = self.bounds.upper(lo[needy], hi[needy], [boxes[b].directions for b in needy])
        lower = self.objective.lower_of(upper)
        for box, axis, radius in zip(boxes, split_axes(lo, hi, shares), upper):
            box.axis, box.radius = int(axis), float(radius)
        results = [Bound(float(lower[b])) for b in range(B)]
        best = int(np.argmin(values))
        # promising: the centre's exact value beats the best exact value seen (the certified
        # incumbent's f is above its exact one by its bracket's width: comparing with it would
        # start a flow at nearly every centre near the optimum)
        margin = 1e-9 * max(1.0, abs(self.best_exact)) if math.isfinite(self.best_exact) else 0.0
        better = math.isfinite(values[best]) and values[best] < self.best_exact - margin
        # a centre no better than the best exact value may still have a tighter bracket than the
        # incumbent's: bracket it (no flow) when it could lower the certified value by half the gap
        self.bounded += B
        tighter = (math.isfinite(values[best]) and values[best] < self.best - 0.5 * tolerance
                   and self.missed < MISSED_BRACKETS + self.bounded // BOXES_PER_MISS)
        if better or tighter:
            sample, exact = samples[best], values[best]
            if better and self.polish:
                sample, exact = self._flow_end(sample, exact)
            self.best_exact = min(self.best_exact, exact)
            value = self.certified(sample)
            if not better:  # count the brackets of centres that did not tighten the incumbent
                self.missed += not value < self.best - 0.5 * tolerance
            if value < self.best:
                self.best = value
                results[best] = Bound(float(lower[best]), value, sample)
        return results


def split_axes(lo, hi, shares) -> np.ndarray:
    """Per box, the coordinate to split: the largest share of the mean-value deficit, or the
    widest coordinate where a share is unbounded (the natural bound is then the one that counts)."""
    width = hi - lo
    finite = np.isfinite(shares).all(axis=1) & (shares.max(axis=1, initial=0.0) > 0)
    by_share = np.argmax(np.where(np.isfinite(shares), shares, 0.0), axis=1) if shares.shape[1] else np.zeros(len(lo), int)
    by_width = np.argmax(width, axis=1) if width.shape[1] else np.zeros(len(lo), int)
    return np.where(finite, by_share, by_width)


def grid_pieces(dimension: int) -> int:
    """Pieces per coordinate of the first grid: 4 up to 3 coordinates, then 2 (at most 64 boxes)."""
    return 4 if dimension <= 3 else 2


def first_boxes(domain: Domain):
    """The domain cut into a grid of :func:`grid_pieces` per coordinate, inadmissible boxes dropped."""
    d = domain.dimension
    pieces = grid_pieces(d)
    if d == 0:
        return [Box(np.zeros(0), np.zeros(0))]
    edges = [np.linspace(domain.lower[j], domain.upper[j], pieces + 1) for j in range(d)]
    index = np.stack(np.meshgrid(*[np.arange(pieces)] * d, indexing="ij"), axis=-1).reshape(-1, d)
    lo = np.stack([edges[j][index[:, j]] for j in range(d)], axis=1)
    hi = np.stack([edges[j][index[:, j] + 1] for j in range(d)], axis=1)
    keep = domain.admissible(lo, hi)
    return [Box(lo[b], hi[b]) for b in np.flatnonzero(keep)]


def run_global(problem, incumbent_value: float, incumbent_sample, gap: float, time_limit: float,
               settings: FlowSettings, kept: int = 0, max_boxes: int = MAX_BOXES, polish: bool = True) -> GlobalOutcome:
    """Branch and bound for ``min f`` from an incumbent (``incumbent_value``: f at
    ``incumbent_sample``; f is the quality, or ``-epsilon_l1`` for the maximised epsilon). For the
    radius functions the incumbent's value is replaced by its certified one (its bracket's end).

    ``kept``: how many pruned boxes to keep (a uniform sample, for ``verify``); ``polish``: start
    flows from box centres that beat the incumbent (off: the bound's own strength, for benchmarks).
    """
    began = time.perf_counter()
    domain = reduced_domain(problem.surface, problem.template.count)
    radius = problem.quality.name in RADIUS
    aim = gap
    if radius:
        # the section's attained end is the best bracket among the grasps written after the search,
        # which may differ from the incumbent's by their own width: aim at a smaller gap
        aim = RADIUS_AIM * gap
        search = _RadiusSearch(problem, domain, math.inf, settings, polish, aim)
        if incumbent_sample is not None and math.isfinite(incumbent_value):
            search.best_exact = incumbent_value
            incumbent_value = search.certified(incumbent_sample)  # the bracket's end, not the flow's value
            search.best = incumbent_value
    else:
        search = _Search(problem, domain, incumbent_value, settings, polish)
    start = None if not math.isfinite(incumbent_value) else (incumbent_value, incumbent_sample)
    outcome = minimise(
        first_boxes(domain),
        None,
        search.split,
        absolute_gap=aim,
        relative_gap=aim,
        max_nodes=max_boxes,
        time_limit=time_limit,
        incumbent=start,
        keep_pruned=kept > 0,
        pruned_limit=kept,
        bound_many=search.bound_many,
        batch=BATCH,
    )
    flow = search.best_flow
    if flow is not None and outcome.point is not flow.sample:
        flow = None
    return GlobalOutcome(
        lower=outcome.lower,
        upper=outcome.upper,
        proven=bool(outcome.proven or (radius and math.isfinite(outcome.upper)
                                       and outcome.gap <= gap * max(1.0, abs(outcome.upper)))),
        boxes=outcome.nodes,
        seconds=time.perf_counter() - began,
        stopped=outcome.stopped,
        open_boxes=outcome.open,
        target_gap=gap,
        flows=search.flows,
        symmetries=domain.symmetries,
        sample=outcome.point,
        flow=flow,
        pruned=outcome.pruned,
        bound=outcome.bound,
        maximise=problem.quality.loss_sign() < 0,
        radius=radius,
        solves=getattr(search, "solves", 0),
        brackets=getattr(search, "brackets", 0),
    )
