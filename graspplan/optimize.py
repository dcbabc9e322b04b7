"""Grasp jobs: a job's multi-start gradient flows to a ranked result document.

The search itself is :func:`graspplan.pipeline.run_search`, shared with fixture jobs; this module
builds a grasp job's problem and ``initial`` start and hands them to it. Which runner a job goes
to is :data:`graspplan.jobs.RUNNERS`'s business.
"""

from __future__ import annotations

import time
from pathlib import Path

from .errors import SpecError
from .pipeline import FLOW_VALUE_RTOL, GRASP, JobRun, run_search
from .problem import build_problem, initial_sample
from .spec import Job
from .tolerances import DEFAULT, Tolerances

__all__ = ["FLOW_VALUE_RTOL", "JobRun", "run_job"]


def run_job(
    job: Job,
    file: str = "<job>",
    base_dir: Path | None = None,
    workers: int = 1,
    progress=None,
    tolerances: Tolerances = DEFAULT,
    record: bool | None = None,
) -> JobRun:
    """Run grasp job ``job``: every start's flow, distinct ranked grasps, their metrics and certificates.

    ``record`` keeps every start's iteration history in memory (for plots) even when the job's
    ``output.history`` does not write it; the document holds ``runs`` only when ``output.history``.

    ``progress``, when given, is called as ``progress(done, best)`` after each finished start (or
    chunk of starts): ``done`` the number of starts finished so far, ``best`` the best finite flow
    value among them in the job's sense (None while there is none). It runs in this process.

    Raises
    ------
    SpecError
        For a job that cannot run (bad surface, inapplicable quality function, bad ``initial``), or
        a job of another kind (``fixture:``: :func:`graspplan.fixture.run.run_fixture_job`; any
        kind: :func:`graspplan.jobs.runner_for`).
    SolverError
        When no start could be evaluated at all.
    """
    if job.fixture is not None:
        raise SpecError(file, "fixture", "a fixture job: run it with graspplan.fixture.run.run_fixture_job "
                                         "(graspplan.jobs.runner_for picks the runner of any job)")
    if job.fingers is not None:
        raise SpecError(file, "fingers", "a job with fingertip access: run it with graspplan.fingertips.run_fingertips_job "
                                         "(graspplan.jobs.runner_for picks the runner of any job)")
    if job.gripper is not None:
        raise SpecError(file, "gripper", "a gripper job: run it with graspplan.gripper.run.run_gripper_job "
                                         "(graspplan.jobs.runner_for picks the runner of any job)")
    began = time.perf_counter()
    problem = build_problem(job, file, base_dir, tolerances)
    initial = initial_sample(job, problem.surface)
    return run_search(job, problem, initial, GRASP, file, workers, progress, tolerances, record, began)

