"""Multi-start gradient flows: starts, phase one, parallel runs, distinct ranked grasps.

Start i is drawn with its own generator, the i-th child of ``SeedSequence(search.seed)``; the job's
``initial`` start, when given, replaces start 0. So any single start can be replayed alone, and the
results do not depend on how many worker processes ran them.

Phase one: a function defined on force-closure grasps only (``needs_force_closure``) cannot be
followed from a start outside force closure (its value is 0 or infinite there, with no useful
gradient). Such a start first follows the flow of ``fc_margin`` (maximise) until the margin reaches
``PHASE_ONE_TARGET``, then the function's own flow.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace

import numpy as np

from .errors import SolverError, SurfaceError
from .flow import FlowResult, FlowSettings, StopReason, gradient_flow
from .problem import Problem
from .quality.margin import Floor, PhaseOneMargin
from .surfaces import SurfaceSample

#: fc_margin value (normal forces summing to 1) at which phase one hands over to the main flow.
PHASE_ONE_TARGET = 1e-3
#: price rho of normal force below the floor in phase one's floored margin (docs/method.md)
PHASE_ONE_WEIGHT = 1e3
#: phase one's floor: every contact should carry PHASE_ONE_TARGET of the unit total normal force
PHASE_ONE_FLOOR = Floor(PHASE_ONE_TARGET, PHASE_ONE_WEIGHT)


@dataclass(frozen=True, eq=False)
class StartResult:
    """One start's outcome.

    Attributes
    ----------
    start : int
        Index of the start (0 is the job's ``initial`` start when given).
    flow : FlowResult or None
        The main flow (None when the start failed before it).
    phase_one : FlowResult or None
        The phase-one flow into force closure, when one was needed.
    error : str
        Why the start failed ("" when it did not).

    The flow's warm starts travel with it (``flow.memory``), so the recheck of a chosen start
    continues from its own flow wherever it runs.
    """

    start: int
    flow: FlowResult | None
    phase_one: FlowResult | None = None
    error: str = ""

    @property
    def ok(self) -> bool:
        return self.flow is not None and self.flow.reason is not StopReason.FAILED and not self.error

    @property
    def iterations(self) -> int:
        total = self.flow.iterations if self.flow is not None else 0
        return total + (self.phase_one.iterations if self.phase_one is not None else 0)


def start_samples(problem: Problem, starts: int, seed: int, initial: SurfaceSample | None = None):
    """The ``starts`` starting contact sets: ``initial`` first (if given), then random ones."""
    children = np.random.SeedSequence(seed).spawn(starts)
    k = problem.template.count
    samples = []
    for index, child in enumerate(children):
        if index == 0 and initial is not None:
            samples.append(initial)
        else:
            samples.append(problem.surface.random(np.random.default_rng(child), k))
    return samples


def phase_one(problem: Problem, sample: SurfaceSample, settings: FlowSettings, record: bool = True):
    """Lead a start into force closure when the problem's function needs it.

    Returns ``(phase_one, error)``: the phase-one flow (None when none was needed) and why the
    start failed (``""`` when it did not). The flow follows the floored margin
    (:class:`~graspplan.quality.margin.PhaseOneMargin` with ``PHASE_ONE_FLOOR``) with the
    gradient-sampling fallback of :mod:`graspplan.flow`, and hands over when it reaches
    ``PHASE_ONE_TARGET``, which is exactly when ``fc_margin`` does.
    """
    needed, error = needs_phase_one(problem, sample)
    if not needed:
        return None, error
    margin = Problem(problem.surface, PhaseOneMargin(PHASE_ONE_FLOOR), problem.template)
    return flow_into_closure(margin, sample, replace(settings, sampling=True), record)


def needs_phase_one(problem: Problem, sample: SurfaceSample) -> tuple[bool, str]:
    """``(needed, error)``: whether a start must first be led into force closure (the problem's
    function needs it and the start is outside), and why it could not be evaluated (``""``)."""
    if not problem.quality.needs_force_closure:
        return False, ""
    try:
        feasible = problem.evaluate(sample, gradient=False).feasible
    except (SolverError, SurfaceError) as error:
        return False, str(error)
    return not feasible, ""


def flow_into_closure(margin: Problem, sample: SurfaceSample, settings: FlowSettings, record: bool = True):
    """``(flow, error)``: the flow of ``margin`` (a margin function) from ``sample`` until it
    reaches ``PHASE_ONE_TARGET``; ``error`` says why it did not (``""`` when it did)."""
    flow = gradient_flow(margin, sample, settings, target=PHASE_ONE_TARGET, record=record)
    if flow.reason is not StopReason.TARGET:
        return flow, f"phase one did not reach force closure ({flow.reason.value})"
    return flow, ""


def run_start(problem: Problem, index: int, sample: SurfaceSample, settings: FlowSettings, record: bool = True):
    """Phase one (if needed) and the main flow from one start."""
    first, error = phase_one(problem, sample, settings, record)
    if error:
        return StartResult(index, None, first, f"start {index}: {error}")
    if first is not None:
        sample = first.sample
    flow = gradient_flow(problem, sample, settings, record=record)
    error = f"start {index}: {flow.message}" if flow.reason is StopReason.FAILED else ""
    return StartResult(index, flow, first, error)


#: times a flow is continued after its end point's recheck found its value wrong
RECHECKS = 3


def rechecked(problem: Problem, result: StartResult, settings: FlowSettings, record: bool = True) -> StartResult:
    """A chosen start's flow, continued while the quality function's recheck of its end point
    (a more thorough inner search, :meth:`QualityFunction.recheck`) finds the flow's value wrong:
    for the grasps that are reported (a recheck costs a few milliseconds; a continued flow, its
    iterations)."""
    flow = result.flow
    for _ in range(RECHECKS):
        if flow is None or flow.reason is StopReason.FAILED or flow.evaluation is None:
            break
        if not problem.quality.recheck(problem.contacts(flow.sample), flow.evaluation, flow.memory):
            break
        flow = continued(flow, gradient_flow(problem, flow.sample, settings, record=record, memory=flow.memory))
    if flow is result.flow:
        return result
    error = f"start {result.start}: {flow.message}" if flow.reason is StopReason.FAILED else ""
    return StartResult(result.start, flow, result.phase_one, error)


def continued(first: FlowResult, second: FlowResult) -> FlowResult:
    """One flow made of two: the second continues from the first's end (histories joined, the
    shared iterate once)."""
    history = {}
    for key, values in second.history.items():
        if key in first.history:
            history[key] = np.concatenate([first.history[key], values[1:]])
    return FlowResult(
        second.sample, second.evaluation, first.iterations + second.iterations, second.reason, second.message, history, second.memory
    )


# -- parallel execution ------------------------------------------------------------------------
_WORKER = {}


def _init_worker(runner, subject, settings, record):
    _WORKER.update(runner=runner, subject=subject, settings=settings, record=record)


def _run_task(task):
    w = _WORKER
    index, item = task
    return index, w["runner"](w["subject"], index, item, w["settings"], w["record"])


def run_starts(
    problem, samples, settings: FlowSettings, record: bool = True, workers: int = 1, progress=None, runner=run_start
):
    """Run every start; ``workers > 1`` uses a local process pool. Results are in start order.

    Each start is one task of the pool (the processes take the next start as they finish one,
    so uneven starts keep both busy). A quality function keeps no state between calls (each
    flow owns its warm starts), so the results do not depend on the number of processes or on
    which process ran a start after which.

    Parameters
    ----------
    problem : Problem, or what ``runner`` takes
    samples : sequence
        What ``runner`` takes as its third argument, one per task: starting samples, or (for
        :func:`graspplan.pipeline.run_search`'s finishing of the chosen starts) start results.
    progress : callable, optional
        ``progress(done, finished)`` after each start (or each chunk): the number of finished starts
        and their StartResults so far.
    runner : callable
        ``runner(problem, index, sample, settings, record) -> StartResult`` (a module-level
        function): :func:`run_start`, or the fixture planner's start with its own phase one.
    """
    indexed = list(enumerate(samples))
    if workers <= 1 or len(indexed) < 2:
        results = []
        for i, sample in indexed:
            results.append(runner(problem, i, sample, settings, record))
            if progress is not None:
                progress(len(results), results)
        return results
    workers = min(workers, len(indexed))
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else None
    load = getattr(problem, "load_kernels", None)
    if method == "fork" and load is not None:
        load(indexed[0][1])  # the workers inherit the compiled kernels (Problem.load_kernels)
    context = multiprocessing.get_context(method)
    results = {}
    initargs = (runner, problem, settings, record)
    with ProcessPoolExecutor(workers, mp_context=context, initializer=_init_worker, initargs=initargs) as pool:
        for index, result in pool.map(_run_task, indexed):
            results[index] = result
            if progress is not None:
                progress(len(results), list(results.values()))
    return [results[i] for i, _ in indexed]


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


# -- distinct ranked grasps --------------------------------------------------------------------
def same_grasp(a: np.ndarray, b: np.ndarray, groups, tolerance: float) -> bool:
    """Whether contact sets ``a`` and ``b`` (k, 3) coincide up to a permutation of identical fingers.

    Within each group the best matching is found with the Hungarian method; the sets are the same
    when every matched pair is closer than ``tolerance``.
    """
    from scipy.optimize import linear_sum_assignment  # local: keeps the CLI's start-up short

    groups = np.asarray(groups)
    for group in np.unique(groups):
        members = np.flatnonzero(groups == group)
        distance = np.linalg.norm(a[members][:, None, :] - b[members][None, :, :], axis=2)
        rows, cols = linear_sum_assignment(distance**2)
        if distance[rows, cols].max() > tolerance:
            return False
    return True


def rank(problem: Problem, results, tie: float):
    """Successful starts best first. Values within ``tie * max(1, |value|)`` of the first value of
    their run of near-equal values are ties and keep start order (so the paper's ``initial`` start
    is not outranked by round-off among equally good optima)."""
    good = [r for r in results if r.ok and np.isfinite(r.flow.evaluation.value)]
    sign = problem.quality.loss_sign()
    good.sort(key=lambda r: (sign * r.flow.evaluation.value, r.start))
    ranked, cluster, head = [], [], None
    for result in good:
        loss = sign * result.flow.evaluation.value
        if head is not None and loss - head > tie * max(1.0, abs(head)):
            ranked.extend(sorted(cluster, key=lambda r: r.start))
            cluster, head = [], None
        if head is None:
            head = loss
        cluster.append(result)
    ranked.extend(sorted(cluster, key=lambda r: r.start))
    return ranked


def distinct_ranked(problem: Problem, results, keep: int, tolerance: float, tie: float = 0.0):
    """The best ``keep`` successful starts (see :func:`rank`), no two the same grasp.

    ``tolerance`` is a fraction of the object's size.
    """
    good = rank(problem, results, tie)
    chosen = []
    distance = tolerance * problem.surface.size
    for result in good:
        points = result.flow.sample.points
        if any(same_grasp(points, c.flow.sample.points, problem.template.groups, distance) for c in chosen):
            continue
        chosen.append(result)
        if len(chosen) == keep:
            break
    return chosen
