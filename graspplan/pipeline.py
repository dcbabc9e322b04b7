"""The search every optimising job kind runs: starts, multi-start flows, distinct ranked grasps,
the chosen flows rechecked and continued, records with certified values, re-ranking, the result.

Grasp jobs (:func:`graspplan.optimize.run_job`) run it with the defaults of :class:`Kind`; fixture
jobs (:func:`graspplan.fixture.run.run_fixture_job`) pass their own start runner, roles, admission
rule (only layouts that hold the part are ranked) and the ``fixture`` section of each layout. This
module imports neither: kinds are clients of the pipeline, never the other way round.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable

from .analysis import analyse
from .errors import SolverError, SpecError, SurfaceError
from .flow import FlowSettings
from .global_search.stage import check_global, global_record, global_stage
from .multistart import StartResult, distinct_ranked, rechecked, run_start, run_starts, start_samples
from .problem import Problem
from .records import GraspRecord, SearchRecord, run_record, with_ties
from .result import contact_records, job_and_frame, result_document
from .spec import Job
from .tolerances import DEFAULT, Tolerances

#: relative difference between a flow's last value and the certified metric above which the flow's
#: value is reported beside it (``search.flow_value``) and the grasps are re-ranked
FLOW_VALUE_RTOL = 1e-6


@dataclass(frozen=True, eq=False)
class JobRun:
    """A finished optimisation: the document to write, and what made it (for plots)."""

    document: dict
    problem: Problem
    starts: list  # StartResult, in start order
    chosen: list  # StartResult, ranked


@dataclass(frozen=True, eq=False)
class Kind:
    """What a job kind brings to the search; the defaults are a grasp job's.

    Attributes
    ----------
    noun : str
        What a result is called in messages (``"grasp"``, ``"layout"``).
    runner : callable
        ``runner(subject, index, sample, settings, record) -> StartResult``, module level (it runs in
        worker processes): :func:`graspplan.multistart.run_start` or the kind's own.
    subject : object or None
        What ``runner`` takes (None: the problem).
    flow_problem : Problem or None
        The problem on which a chosen start's flow is continued after its recheck (None: the problem).
    roles : tuple of str or None
        Per contact, written into its record (fixtures: ``"locator"``, ``"clamp"``).
    admit : callable or None
        ``admit(result) -> bool`` for a successful start: whether its end point may be ranked
        (None: every one may).
    rejected : tuple of (str, str)
        ``(stats key, message)``: where ``stats`` counts the successful starts not admitted, and
        what to say when none was (``("", "")``: neither).
    sections : callable or None
        ``sections(result) -> tuple of (key, dict)``: the kind's own sections of a record.
    section : str or None
        The job's section named when no start can be drawn (None: the error is raised as it is).
    """

    noun: str = "grasp"
    runner: Callable = run_start
    subject: Any = None
    flow_problem: Problem | None = None
    roles: tuple | None = None
    admit: Callable | None = None
    rejected: tuple = ("", "")
    sections: Callable | None = None
    section: str | None = None


GRASP = Kind()


def run_search(
    job: Job,
    problem: Problem,
    initial=None,
    kind: Kind = GRASP,
    file: str = "<job>",
    workers: int = 1,
    progress=None,
    tolerances: Tolerances = DEFAULT,
    record: bool | None = None,
    began: float | None = None,
) -> JobRun:
    """Run ``job``'s search on ``problem`` from ``initial`` (a SurfaceSample, or None) and random starts.

    ``progress(done, best)``, when given, is called after each finished start (or chunk of starts)
    with the number of finished starts and the best flow value so far (None while no start has one).
    ``record`` keeps every start's iteration history in memory (for plots) even when the job's
    ``output.history`` does not write it; the document holds ``runs`` only when ``output.history``.
    ``began`` is when the job started (``time.perf_counter()``; default: now), for ``stats.seconds``.

    Raises
    ------
    SpecError
        When no start can be drawn and the kind names a ``section``.
    SolverError
        When no start produced a grasp.
    """
    began = time.perf_counter() if began is None else began
    settings = FlowSettings(job.search.max_iterations, job.search.tolerance, tolerances=tolerances)
    check_global(job, problem, file, grasp_job=kind is GRASP)
    try:
        samples = start_samples(problem, job.search.starts, job.search.seed, initial)
    except SurfaceError as error:
        if kind.section is None:
            raise
        raise SpecError(file, kind.section, f"cannot draw an admissible start: {error}") from None
    write_runs = job.output.history
    record = write_runs if record is None else (record or write_runs)
    subject = problem if kind.subject is None else kind.subject
    results = run_starts(subject, samples, settings, record, workers, _with_best(progress, problem.quality), runner=kind.runner)
    admitted = [r for r in results if r.ok and (kind.admit is None or kind.admit(r))]
    certified = None
    if job.search.method == "global":  # docs/global.md: branch and bound from the best flow
        certified, extra = global_stage(job, problem, admitted, settings, len(results))
        if extra is not None:
            results.append(extra)
            admitted.append(extra)
    chosen = distinct_ranked(problem, admitted, job.output.keep, tolerances.distinct, job.search.tolerance)
    if not chosen:
        raise SolverError(_no_result(job, kind, results, admitted))
    flow_problem = problem if kind.flow_problem is None else kind.flow_problem
    finishing = _Finishing(flow_problem, problem, job.output.bounds, kind, tolerances)
    finished = run_starts(finishing, chosen, settings, record, workers, runner=finish_start)
    chosen = [result for result, _ in finished]
    by_start = {result.start: result for result in chosen}
    results = [by_start.get(result.start, result) for result in results]  # runs and plots show the whole flow
    grasps = with_ties(rerank([grasp for _, grasp in finished], problem.quality), problem.quality.loss_sign(), job.search.tolerance)
    stats = {"starts": len(results), "failed_starts": sum(1 for r in results if not r.ok)}
    if kind.rejected[0]:
        stats[kind.rejected[0]] = sum(1 for r in results if r.ok) - len(admitted)
    stats["iterations"] = sum(r.iterations for r in results)
    stats["seconds"] = round(time.perf_counter() - began, 3)
    runs = [run_record(r) for r in results] if write_runs else None
    job_record, frame = job_and_frame(job, problem)
    document = result_document(job_record, [g.to_dict() for g in grasps], stats, frame, runs)
    if certified is not None:
        document["global"] = global_record(certified, problem.quality.name, document["grasps"])
    return JobRun(document, problem, results, chosen)


@dataclass(frozen=True, eq=False)
class _Finishing:
    """What :func:`finish_start` needs besides the chosen start (one object, so worker processes
    receive it once)."""

    flow_problem: Problem
    problem: Problem
    brackets: str
    kind: Kind
    tolerances: Tolerances


def finish_start(finishing: _Finishing, index: int, result: StartResult, settings: FlowSettings, record: bool):
    """A chosen start's recheck (and continued flow) and its certified record, ranked ``index + 1``
    before re-ranking: ``(result, record)``. Run for every chosen start on the job's worker
    processes (:func:`graspplan.multistart.run_starts`): each is independent of the others (the
    recheck continues from the flow's own warm starts, ``flow.memory``)."""
    result = rechecked(finishing.flow_problem, result, settings, record)
    return result, record_of_start(
        finishing.problem, index + 1, result, finishing.brackets, finishing.kind, finishing.tolerances, finishing.flow_problem
    )


def _with_best(progress, quality):
    """``progress(done, best)`` from run_starts' ``(done, finished)``: the best finite flow value so far."""
    if progress is None:
        return None
    sign = quality.loss_sign()

    def report(done, finished):
        values = [r.flow.evaluation.value for r in finished if r.ok and r.flow.evaluation is not None]
        values = [v for v in values if math.isfinite(v)]
        progress(done, min(values, key=lambda v: sign * v) if values else None)

    return report


def _no_result(job: Job, kind: Kind, results, admitted) -> str:
    errors = "; ".join(r.error for r in results if r.error)[:500]
    if kind.rejected[1] and any(r.ok for r in results) and not admitted:
        errors = f"{kind.rejected[1]}{'; ' + errors if errors else ''}"
    return f"no start of {job.name} produced a {kind.noun} ({errors or 'every value was infinite'})"


def stationarity(problem: Problem, sample) -> float | None:
    """The norm of the loss's surface gradient at ``sample`` times the object's size over
    ``max(1, |value|)``: what the flow's gradient test compares with ``search.tolerance``
    (:class:`graspplan.flow.StopReason`); None when it cannot be evaluated."""
    try:
        loss, gradient, _ = problem.loss(sample)
    except (SolverError, SurfaceError):
        return None
    if gradient is None or not math.isfinite(loss):
        return None
    value = math.sqrt(float((gradient * gradient).sum())) * problem.surface.size / max(1.0, abs(loss))
    return value if math.isfinite(value) else None


def record_of_start(
    problem: Problem,
    rank: int,
    result: StartResult,
    brackets: str = "epsilon_l1",
    kind: Kind = GRASP,
    tolerances: Tolerances = DEFAULT,
    flow_problem: Problem | None = None,
) -> GraspRecord:
    """The record of one ranked start: contacts, every metric with the brackets asked for, the
    certificate, how the search got there, and the kind's own sections.

    The reported value is the metric's, computed with its bracket (whose search from the inner
    polytope can find a worst direction the flow's evaluations missed); the flow's own value is
    kept where the two differ by more than the inner solves' accuracy (a missed direction, not
    rounding: the reference path's solves agree to about 1e-7). A flow that did not converge gets its
    :func:`stationarity` on ``flow_problem`` (the problem it followed; default ``problem``)."""
    sample = result.flow.sample
    surface = problem.surface
    coords = surface.coords_of(sample.points) if surface.has_coords else None
    analysis = analyse(
        problem.contacts(sample), brackets=brackets, compiled=problem.compiled, tolerances=tolerances, task=problem.task,
        quality=problem.quality.name,
    )
    evaluation = result.flow.evaluation
    value, flow_value, reason = evaluation.value, None, evaluation.reason
    name = problem.quality.name
    certified = analysis.metrics.get(name)
    if isinstance(certified, float) and math.isfinite(certified):
        if abs(certified - value) > FLOW_VALUE_RTOL * abs(value):
            flow_value = value
        value = certified
    elif analysis.force_closure is False and hasattr(problem.quality, "of_radius") and name in analysis.reasons:
        # the certificate proves r = 0: g2 is infinite, whatever rounding-level r the flow ended at
        # (a finite 1e16 would read as a value); the flow's number is kept as search.flow_value
        if value != problem.quality.outside:
            flow_value = value if math.isfinite(value) else None
        value, reason = float(problem.quality.outside), analysis.reasons[name]
    search = SearchRecord(
        result.start,
        result.iterations,
        result.flow.converged,
        result.flow.reason.value,
        None if result.phase_one is None else result.phase_one.iterations,
        flow_value,
        None if result.flow.converged else stationarity(flow_problem or problem, sample),
    )
    quality = problem.quality
    return GraspRecord(
        rank,
        quality.name,
        quality.sense.value,
        value,
        reason,
        contact_records(sample.points, sample.normals, coords, problem.template, roles=kind.roles),
        analysis.metrics,
        analysis.bounds,
        analysis.force_closure,
        analysis.certificate,
        search,
        analysis.reasons,
        () if kind.sections is None else tuple(kind.sections(result)),
    )


def reported_order(values, differs, quality) -> list | None:
    """Indices of grasps in order of their reported ``values`` (stable), or None when no value
    ``differs`` from its flow's (then the search's ranking, ties included, stands)."""
    if not any(differs):
        return None
    sign = quality.loss_sign()
    return sorted(range(len(values)), key=lambda i: sign * values[i])


def rerank(grasps: list, quality) -> list:
    """New records in order of their reported quality values, ranks renumbered, when a reported
    value differs from its flow's (:func:`reported_order`)."""
    order = reported_order([g.value for g in grasps], [g.search.flow_value is not None for g in grasps], quality)
    if order is None:
        return grasps
    return [grasps[i].with_rank(rank) for rank, i in enumerate(order, start=1)]
