"""``graspplan batch JOBS... -o OUTDIR``: many jobs on a local pool or a Dask cluster, resumable."""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from graspplan.batch import Engine, find_job_files, run_batch
from graspplan.multistart import default_workers

from .common import FAILED, OK, QUIET, guarded
from .reporting import Reporter

INTERRUPTED = 130


def _announce_kernels(files, reporter, ahead: bool = True) -> None:
    """Once, before a batch one of whose jobs will compile kernels not cached yet (reading the job
    files is cheap; one that cannot be read is left to the batch, which reports it as failed);
    then those kernels compiled ahead on the usable cores (:func:`graspplan.jobs.compile_ahead`),
    so that the pool's workers load them instead of each compiling them at once (with ``ahead``;
    the caller says no for a cluster at a scheduler address, whose workers have caches of their
    own, and when no job is to run)."""
    from graspplan.errors import GraspplanError
    from graspplan.jobs import compile_ahead, compile_notice
    from graspplan.spec import load_job

    for file in files:
        try:
            job = load_job(file)
            notice = compile_notice(job)
        except (GraspplanError, OSError, ValueError):
            continue
        if notice:
            reporter.note(f"graspplan batch: {notice}")
            if not ahead:
                return
            try:
                compile_ahead(job)
            except (RuntimeError, OSError) as error:
                reporter.note(f"graspplan batch: compiling ahead failed ({error}); each job compiles its kernels itself")
            return


HELP = """Run many jobs in parallel (a local process pool or a Dask cluster) with a progress bar; a rerun skips jobs whose result is up to date.

One result per job in the output folder, plus summary.json and summary.csv (docs/batch.md). Without a terminal, a heartbeat line every 10 s says how many jobs are done.

Examples:
  graspplan batch configs/ -o out/
  graspplan batch 'jobs/*.yaml' -o out/ --workers 4
  graspplan batch jobs/ -o out/ --scheduler tcp://scheduler:8786

Exit codes:
  0    every job done (or skipped: up to date)
  1    some jobs failed (listed on stderr; their rows in summary.json say why)
  2    no job file matched, or the output folder is not usable
  130  interrupted (finished results are kept; a rerun resumes)
"""


def batch(
    jobs: List[str] = typer.Argument(..., metavar="JOBS", help="Job files, folders (every *.yaml / *.yml inside) or glob patterns."),
    output: Path = typer.Option(..., "-o", "--output", metavar="OUTDIR", help="Output folder: one result per job, summary.json, summary.csv."),
    workers: Optional[int] = typer.Option(None, "--workers", "-w", min=1, help="Worker processes (default: the number of cores)."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", metavar="ADDRESS", help="Run on the Dask scheduler at this address (tcp://host:8786)."),
    dask_local: bool = typer.Option(False, "--dask-local", help="Run on a local Dask cluster of --workers processes."),
    force: bool = typer.Option(False, "--force", help="Run every job again, even those whose result is up to date."),
    quiet: bool = QUIET,
) -> None:
    reporter = Reporter("batch", quiet)
    with guarded(output, quiet):
        files = find_job_files(jobs)
        engine = Engine(workers or default_workers(), scheduler, dask_local)
        with reporter.progress(len(files), "jobs") as bar:
            announced = []

            def update(state):
                if not announced:  # the output folder is claimed and the jobs read: say it before any runs
                    announced.append(True)
                    _announce_kernels(files, reporter, ahead=scheduler is None and state.total > 0)
                    if state.skipped:
                        bar.label = f"jobs ({state.skipped} skipped)"
                bar.update(state.finished, f"{state.failed} failed" if state.failed else "", total=state.total)

            report = run_batch(files, output, engine, force=force, progress=update)
    counts = ", ".join(f"{report.count(s)} {s}" for s in ("done", "skipped", "failed", "interrupted") if s != "interrupted" or report.interrupted)
    reporter.summary(
        f"{len(report.rows)} jobs: {counts} in {report.seconds:.1f} s ({engine.name}); summary in {output / 'summary.json'}"
    )
    for row in report.failed:
        where = "" if row.error.startswith(row.file) else f"{row.file}: "
        typer.echo(f"  failed: {where}{row.error}", err=True)
    if report.interrupted:
        typer.echo("graspplan batch: interrupted; finished results are kept, a rerun resumes", err=True)
        raise typer.Exit(INTERRUPTED)
    raise typer.Exit(FAILED if report.failed else OK)


batch.__doc__ = HELP
