"""``graspplan optimize``: a job's multi-start gradient flows to a ranked result document."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

from .analysis import analyse
from .errors import SolverError
from .flow import FlowSettings
from .multistart import StartResult, distinct_ranked, rechecked, run_starts, start_samples
from .problem import Problem, build_problem, initial_sample
from .result import contact_records, grasp_record, job_and_frame, result_document
from .spec import Job
from .tolerances import DEFAULT, Tolerances


@dataclass(frozen=True, eq=False)
class JobRun:
    """A finished optimisation: the document to write, and what made it (for plots)."""

    document: dict
    problem: Problem
    starts: list  # StartResult, in start order
    chosen: list  # StartResult, ranked


def run_job(
    job: Job,
    file: str = "<job>",
    base_dir: Path | None = None,
    workers: int = 1,
    progress=None,
    tolerances: Tolerances = DEFAULT,
    record: bool | None = None,
) -> JobRun:
    """Run ``job``: every start's flow, distinct ranked grasps, their metrics and certificates.

    ``record`` keeps every start's iteration history in memory (for plots) even when the job's
    ``output.history`` does not write it; the document holds ``runs`` only when ``output.history``.

    Raises
    ------
    SpecError
        For a job that cannot run (bad surface, inapplicable quality function, bad ``initial``).
    SolverError
        When no start could be evaluated at all.
    """
    if job.fixture is not None:  # docs/fixtures.md
        from .fixture.run import run_fixture_job

        return run_fixture_job(job, file, base_dir, workers, progress, tolerances, record)
    began = time.perf_counter()
    problem = build_problem(job, file, base_dir)
    settings = FlowSettings(job.search.max_iterations, job.search.tolerance, tolerances=tolerances)
    samples = start_samples(problem, job.search.starts, job.search.seed, initial_sample(job, problem.surface))
    write_runs = job.output.history
    record = write_runs if record is None else (record or write_runs)
    results = run_starts(problem, samples, settings, record=record, workers=workers, progress=progress)
    chosen = distinct_ranked(problem, results, job.output.keep, tolerances.distinct, job.search.tolerance)
    if not chosen:
        errors = "; ".join(r.error for r in results if r.error)[:500]
        raise SolverError(f"no start of {job.name} produced a grasp ({errors or 'every value was infinite'})")
    chosen = [rechecked(problem, result, settings, record) for result in chosen]
    by_start = {result.start: result for result in chosen}
    results = [by_start.get(result.start, result) for result in results]  # runs and plots show the whole flow
    grasps = [grasp_of_start(problem, rank, result, job.output.bounds) for rank, result in enumerate(chosen, start=1)]
    grasps = rerank(grasps, problem.quality)
    failed = sum(1 for r in results if not r.ok)
    stats = {
        "starts": len(results),
        "failed_starts": failed,
        "iterations": sum(r.iterations for r in results),
        "seconds": round(time.perf_counter() - began, 3),
    }
    runs = [_run_record(r) for r in results] if write_runs else None
    record, frame = job_and_frame(job, problem)
    document = result_document(record, grasps, stats, frame, runs)
    return JobRun(document, problem, results, chosen)


#: relative difference between a flow's last value and the certified metric above which the flow's
#: value is reported beside it (``search.flow_value``) and the grasps are re-ranked
FLOW_VALUE_RTOL = 1e-6


def grasp_of_start(problem: Problem, rank: int, result: StartResult, brackets: str = "epsilon_l1", roles=None) -> dict:
    """The result record of one ranked start: contacts (with ``roles`` for fixtures), every metric
    with the brackets asked for, the certificate, and how the search got there."""
    sample = result.flow.sample
    surface = problem.surface
    coords = surface.coords_of(sample.points) if surface.has_coords else None
    contacts = problem.contacts(sample)
    analysis = analyse(contacts, brackets=brackets, compiled=problem.compiled)
    evaluation = result.flow.evaluation
    search = {
        "start": result.start,
        "iterations": result.iterations,
        "converged": result.flow.converged,
        "reason": result.flow.reason.value,
    }
    if result.phase_one is not None:
        search["phase_one_iterations"] = result.phase_one.iterations
    records = contact_records(sample.points, sample.normals, coords, problem.template, roles=roles)
    value = evaluation.value
    certified = analysis.metrics.get(problem.quality.name)
    if isinstance(certified, float) and math.isfinite(certified):
        # the reported value is the metric's, computed with its bracket (whose search from the
        # inner polytope can find a worst direction the flow's evaluations missed); the flow's own
        # value is kept where the two differ by more than the inner solves' accuracy (a missed
        # direction, not rounding: the reference path's solves agree to about 1e-7)
        if abs(certified - value) > FLOW_VALUE_RTOL * abs(value):
            search["flow_value"] = value
        value = certified
    return grasp_record(rank, problem.quality, value, evaluation.reason, records, analysis, search)


def rerank(grasps: list, quality) -> list:
    """Grasps in order of their reported quality values (stable), ranks renumbered, when a
    reported value differs from its flow's (otherwise the search's ranking, ties included, stands)."""
    if not any("flow_value" in grasp["search"] for grasp in grasps):
        return grasps
    sign = quality.loss_sign()
    ordered = sorted(grasps, key=lambda g: sign * g["quality"]["value"])
    for rank, grasp in enumerate(ordered, start=1):
        grasp["rank"] = rank
    return ordered


def _run_record(result: StartResult) -> dict:
    """One start's iteration history (phase one first, when there was one)."""
    record = {"start": result.start, "ok": result.ok}
    if result.error:
        record["error"] = result.error
    for name, flow in (("phase_one", result.phase_one), ("flow", result.flow)):
        if flow is None:
            continue
        part = {"iterations": flow.iterations, "reason": flow.reason.value}
        for key in ("value", "coords", "points"):
            if key in flow.history:
                part[key] = flow.history[key]
        record[name] = part
    return record
