"""Best-first branch and bound: the one driver behind every certified global minimum in graspplan.

A caller supplies regions (sphere patches for the epsilon bracket, boxes of surface coordinates
for the global grasp search) and two functions:

* ``bound(region) -> Bound``: a *certified* lower bound of the function over the region, and
  optionally a point of the region with its exact value (an upper bound of the minimum);
* ``split(region) -> sequence of regions`` whose union covers the region.

The driver keeps the open regions in a heap ordered by lower bound, the best point seen (the
incumbent, an upper bound), and prunes a region whose lower bound cannot beat the incumbent by
more than the gap. It stops when

    upper - lower <= max(absolute_gap, relative_gap * |upper|)

(``proven``), or when the node or time budget runs out (not proven; the bounds reached are still
valid). ``lower`` is the least lower bound over the regions still open (or the incumbent when none
is), so ``lower <= min f <= upper`` holds whenever the caller's bounds are valid: the driver adds no
claim of its own. Maximisation is minimisation of ``-f``; callers negate.

A caller whose bound is cheaper per region in batches (vectorised interval arithmetic) passes
``bound_many(regions) -> list of Bound`` and ``batch``: up to ``batch`` regions are taken from the
heap at once (each still tested for pruning), all are split, and their children are bounded in
one call. Every region is still bounded and pruned by the same rules, so the bounds stay valid;
only the order of work changes.

Ties in the heap are broken by insertion order, so a run is deterministic for given inputs and a
node budget (a time limit makes the stopping point depend on the machine: ``Outcome.stopped``
says which budget ended the run).
"""

from __future__ import annotations

import heapq
import math
import random
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence


@dataclass(frozen=True)
class Bound:
    """What ``bound(region)`` returns.

    Attributes
    ----------
    lower : float
        A certified lower bound of the function over the region (``-inf`` when none is known).
    value : float
        The function's exact value at ``point`` (``inf`` when no point was evaluated).
    point : object
        A point of the region, or None.
    """

    lower: float
    value: float = math.inf
    point: Any = None


@dataclass(frozen=True)
class Pruned:
    """A region closed without splitting, with the bound that closed it (for re-checking)."""

    region: Any
    lower: float


@dataclass
class Outcome:
    """The bounds a run reached.

    ``proven`` is true only when the gap was met; ``stopped`` is ``"gap"``, ``"nodes"``,
    ``"time"`` or ``"exhausted"`` (no open region left: the incumbent is the minimum up to the
    pruning tolerance, which is the gap).
    """

    lower: float
    upper: float
    point: Any
    proven: bool
    stopped: str
    nodes: int
    open: int
    seconds: float
    pruned: list = field(default_factory=list)
    #: the least lower bound over every region, closed or open, without the incumbent (``inf``
    #: when none was bounded): ``lower = min(upper, bound)``
    bound: float = math.inf

    @property
    def gap(self) -> float:
        return self.upper - self.lower


def _tolerance(upper: float, absolute_gap: float, relative_gap: float) -> float:
    if not math.isfinite(upper):
        return absolute_gap
    return max(absolute_gap, relative_gap * abs(upper))


def minimise(
    regions: Sequence,
    bound: Callable[[Any], Bound],
    split: Callable[[Any], Sequence],
    *,
    absolute_gap: float = 0.0,
    relative_gap: float = 1e-3,
    max_nodes: int = 100_000,
    time_limit: float = math.inf,
    incumbent: tuple[float, Any] | None = None,
    keep_pruned: bool = False,
    clock: Callable[[], float] = time.perf_counter,
    bound_many: Callable[[Sequence], Sequence[Bound]] | None = None,
    batch: int = 1,
    pruned_limit: int | None = None,
) -> Outcome:
    """Certified bounds on ``min f`` over the union of ``regions``.

    Parameters
    ----------
    regions : the initial regions (their union is the domain).
    bound, split : see the module docstring.
    absolute_gap, relative_gap : the stopping and pruning tolerance.
    max_nodes : how many regions may be bounded in all.
    time_limit : seconds.
    incumbent : a known ``(value, point)``, e.g. from a local search, to prune with from the start.
    keep_pruned : keep every pruned region with its bound in ``Outcome.pruned``.
    bound_many, batch : bound regions in batches (module docstring); ``bound`` may then be None.
    pruned_limit : with ``keep_pruned``, keep at most this many pruned regions, a uniform sample
        of them (reservoir sampling with a fixed seed: the same run keeps the same ones).
    """
    if batch < 1:
        raise ValueError("batch must be >= 1")
    if bound_many is None:
        bound_many = lambda many: [bound(region) for region in many]  # noqa: E731
    if not (absolute_gap >= 0 and relative_gap >= 0):
        raise ValueError("gaps must be >= 0")
    start = clock()
    upper, point = (math.inf, None) if incumbent is None else (float(incumbent[0]), incumbent[1])
    heap: list = []
    counter = 0
    nodes = 0
    pruned: list = []
    closed_lower = math.inf  # least lower bound among the regions pruned so far
    closed = 0
    sampler = random.Random(0)

    def consider(many) -> None:
        nonlocal upper, point, counter, nodes
        many = list(many)
        if not many:
            return
        results = bound_many(many)
        for region, result in zip(many, results):
            nodes += 1
            if math.isnan(result.lower) or math.isnan(result.value):
                raise ValueError("bound returned NaN")
            if result.value < upper:
                upper, point = float(result.value), result.point
            heapq.heappush(heap, (float(result.lower), counter, region))
            counter += 1

    def close(lower: float, region) -> None:
        nonlocal closed_lower, closed
        closed_lower = min(closed_lower, lower)
        closed += 1
        if not keep_pruned:
            return
        if pruned_limit is None or len(pruned) < pruned_limit:
            pruned.append(Pruned(region, lower))
        else:
            slot = sampler.randrange(closed)
            if slot < pruned_limit:
                pruned[slot] = Pruned(region, lower)

    consider(regions)
    stopped = "exhausted"
    while heap:
        tolerance = _tolerance(upper, absolute_gap, relative_gap)
        if upper - min(heap[0][0], closed_lower) <= tolerance:
            stopped = "gap"
            break
        taken = []
        while heap and len(taken) < batch:
            lower, order, region = heapq.heappop(heap)
            if lower >= upper - tolerance:  # cannot beat the incumbent by more than the gap
                close(lower, region)
                continue
            taken.append((lower, order, region))
        if not taken:
            continue
        if nodes >= max_nodes or clock() - start >= time_limit:
            for entry in taken:
                heapq.heappush(heap, entry)
            stopped = "nodes" if nodes >= max_nodes else "time"
            break
        consider([child for _, _, region in taken for child in split(region)])
    # what is left in the heap and cannot beat the incumbent is closed, the rest is open
    tolerance = _tolerance(upper, absolute_gap, relative_gap)
    still_open = [entry for entry in heap if entry[0] < upper - tolerance]
    for entry in heap:
        if entry[0] >= upper - tolerance:
            close(entry[0], entry[2])
    bound = min([closed_lower] + [entry[0] for entry in still_open])
    lower = min(upper, bound)
    proven = math.isfinite(upper) and upper - lower <= tolerance
    if proven:
        stopped = "gap"
    return Outcome(
        lower=float(lower),
        upper=float(upper),
        point=point,
        proven=bool(proven),
        stopped=stopped,
        nodes=nodes,
        open=len(still_open),
        seconds=clock() - start,
        pruned=pruned,
        bound=float(bound),
    )
