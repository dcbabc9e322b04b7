"""Job kinds: which runner a job file goes to, from an explicit table.

A job's kind is named by the one top-level section that marks it (``fixture:``, ``servo:``, ``gripper:``); a job
with none of them is a grasp optimisation. Each kind maps to a runner
``run(job, file, base_dir, *, workers=1, progress=None, record=None) -> Outcome``: the result
document to write, the few fields a batch summary shows, and the library's run (for plots).
Runners are plain functions looked up in :data:`RUNNERS` (no dispatch by name on strings from the
job); ``graspplan optimize`` and ``graspplan batch`` both find theirs with :func:`runner_for`, the
one dispatcher from kind to runner.

To add a kind: write its runner here (a few lines around the library call) and add one line to
:data:`RUNNERS` and, when a section marks it, one entry to :data:`SECTIONS`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from .optimize import run_job
from .spec import Job


@dataclass(frozen=True)
class Outcome:
    """What a runner hands back.

    Attributes
    ----------
    document : dict
        The whole result document (serialised with :func:`graspplan.result.to_json`).
    best_quality : float or None
        The best value of the job's quality function (None when the kind has none).
    force_closure : bool or None
        Whether the best grasp is in force closure (None when the kind does not say).
    run : JobRun or None
        The library's run (problem, starts, chosen: for plots), for the kinds that have one.
    """

    document: dict
    best_quality: float | None = None
    force_closure: bool | None = None
    run: Any = None


#: ``run(job, file, base_dir, *, workers=1, progress=None, record=None) -> Outcome``
Runner = Callable[..., Outcome]


def best_grasp_fields(document: dict) -> tuple[Any, Any]:
    """(quality value, force closure) of the first-ranked grasp of a result document, if any."""
    grasps = document.get("grasps") or []
    if not grasps:
        return None, None
    first = grasps[0]
    return first.get("quality", {}).get("value"), first.get("force_closure")


def _search_outcome(run) -> Outcome:
    """The outcome of a run of the search pipeline (its document and best grasp)."""
    return Outcome(run.document, *best_grasp_fields(run.document), run=run)


def run_optimize(job: Job, file: str, base_dir: Path, *, workers: int = 1, progress=None, record=None) -> Outcome:
    """A grasp optimisation (:func:`graspplan.optimize.run_job`)."""
    run = run_job(job, file, base_dir, workers=workers, progress=progress, record=record)
    return _search_outcome(run)


def run_fixture(job: Job, file: str, base_dir: Path, *, workers: int = 1, progress=None, record=None) -> Outcome:
    """A fixture layout (``fixture:`` section, docs/fixtures.md)."""
    from .fixture.run import run_fixture_job  # local: the fixture package is only needed by fixture jobs

    run = run_fixture_job(job, file, base_dir, workers=workers, progress=progress, record=record)
    return _search_outcome(run)


def run_gripper(job: Job, file: str, base_dir: Path, *, workers: int = 1, progress=None, record=None) -> Outcome:
    """A grasp held by a parallel-jaw gripper (``gripper:`` section, docs/grippers.md)."""
    from .gripper.run import run_gripper_job  # local: python-fcl is only needed by gripper jobs

    run = run_gripper_job(job, file, base_dir, workers=workers, progress=progress, record=record)
    return _search_outcome(run)


def run_fingers(job: Job, file: str, base_dir: Path, *, workers: int = 1, progress=None, record=None) -> Outcome:
    """A grasp whose fingertips must reach their contacts (``fingers:`` section)."""
    from .fingertips import run_fingertips_job  # local: the fixture machinery is only needed here

    run = run_fingertips_job(job, file, base_dir, workers=workers, progress=progress, record=record)
    return _search_outcome(run)


def run_servo_job(job: Job, file: str, base_dir: Path, *, workers: int = 1, progress=None, record=None) -> Outcome:
    """Contact-point servoing (``servo:`` section, ``graspplan servo``): one trajectory, so
    ``workers``, ``progress`` and ``record`` do not apply. Its best quality is g3 at the end of
    the run, and it says nothing of force closure."""
    from .servo import run_servo  # local: the servo package is only needed by servo jobs

    document = run_servo(job, file).to_dict()
    return Outcome(document, document["final"]["g3"], None)


#: the kind of a job with no marking section
DEFAULT_KIND = "optimize"

#: top-level section -> kind, checked in this order (a job with several sections is a SpecError)
SECTIONS: dict[str, str] = {
    "fixture": "fixture",
    "servo": "servo",
    "gripper": "gripper",
    "fingers": "fingers",
}

#: kind -> runner, one line per kind
RUNNERS: dict[str, Runner] = {
    "optimize": run_optimize,
    "fixture": run_fixture,
    "servo": run_servo_job,
    "gripper": run_gripper,
    "fingers": run_fingers,
}


#: modules the runners import on first use (``scipy.optimize`` costs about 1.3 s): a batch imports them
#: once before it forks its pool workers, so the workers share them instead of each importing them
WORKER_IMPORTS: tuple[str, ...] = ("scipy.optimize",)


def preload() -> None:
    """Import :data:`WORKER_IMPORTS` in this process."""
    import importlib

    for name in WORKER_IMPORTS:
        importlib.import_module(name)


def job_kind(data: Any) -> str:
    """The kind of a job given as plain data (what the job loader returned).

    A mapping with none of the marking sections is an optimisation; anything else is left to the
    spec parser to reject.
    """
    if not isinstance(data, dict):
        return DEFAULT_KIND
    marked = [kind for section, kind in SECTIONS.items() if section in data]
    return marked[0] if len(marked) == 1 else (DEFAULT_KIND if not marked else "+".join(marked))


def kind_of(job: Job) -> str:
    """The kind of a parsed job (the spec parser has refused jobs with several marking sections)."""
    marked = [kind for section, kind in SECTIONS.items() if getattr(job, section) is not None]
    return marked[0] if marked else DEFAULT_KIND


def runner_for(kind: str, file: str) -> Runner:
    """The runner of ``kind``; an unknown or mixed kind is a SpecError naming the file."""
    from .errors import SpecError

    try:
        return RUNNERS[kind]
    except KeyError:
        if "+" in kind:
            raise SpecError(file, "", f"a job has at most one of the sections {', '.join(SECTIONS)}; found {kind.replace('+', ', ')}") from None
        raise SpecError(file, kind, f"this version of graspplan has no runner for {kind} jobs") from None


#: seconds a cold compile of each kind's kernels takes on a 2-core machine, compiled ahead
#: (:func:`compile_ahead`; about 50 s where one core is usable); ``benchmarks/bench_first_run.py``
#: measures them
COMPILE_SECONDS = {"optimize": 30, "fixture": 30, "servo": 10, "gripper": 30, "fingers": 30}


def compile_notice(job: Job) -> str | None:
    """The one line to say before ``job`` compiles kernels that are not in numba's cache yet, or
    None when it compiles nothing (its kernels are cached, or it runs none: see
    :mod:`graspplan.quality.compiling`). Reads the cache indexes only; compiles nothing."""
    from .quality.compiling import COMPILING, cache_directory, kernels_cached, uses_kernels

    if job.servo is not None:
        if job.servo.engine == "reference" or job.object.sphere is None:
            return None
        from .servo import compiled as servo_kernels  # local: servo jobs only

        if kernels_cached(servo_kernels, ("servo_loop",)):
            return None
        where = cache_directory(servo_kernels, "servo_loop")
        return COMPILING.format(seconds=COMPILE_SECONDS["servo"], where=where)
    if not uses_kernels(job.quality) or kernels_cached():
        return None
    return COMPILING.format(seconds=COMPILE_SECONDS["optimize"], where=cache_directory())


def compile_ahead(job: Job) -> dict:
    """Before ``job`` runs: compile the worst-direction kernels it would compile on first use, in
    parallel processes (:func:`graspplan.quality.compiling.compile_kernels`), so that a cold cache
    fills in about the time of the longer of two groups instead of their sum, and each group is
    built into a module that later processes load without numba (:mod:`graspplan.native`); the
    job then loads them. Returns ``{group: seconds}``, or an empty dict where there is nothing to
    do: the job runs none of these kernels (servo jobs compile their loop alone, about 10 s), or
    they are cached and built. Where one core is usable the groups compile one after the other:
    no faster than the job's own compile, but the modules are built for every later process."""
    if job.servo is not None:
        return {}
    from .quality.compiling import compile_kernels, kernels_cached, uses_kernels

    if not uses_kernels(job.quality) or kernels_cached():
        return {}
    return compile_kernels()
