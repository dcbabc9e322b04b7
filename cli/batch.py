"""``graspplan batch JOBS... -o OUTDIR``: many jobs on a local pool or a Dask cluster, resumable."""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from graspplan.batch import Engine, find_job_files, run_batch
from graspplan.multistart import default_workers

from .common import FAILED, OK, guarded

INTERRUPTED = 130


def _announce_kernels(files) -> None:
    """Once, before a batch one of whose jobs will compile kernels not cached yet (reading the job
    files is cheap; one that cannot be read is left to the batch, which reports it as failed)."""
    from graspplan.errors import GraspplanError
    from graspplan.jobs import compile_notice
    from graspplan.spec import load_job

    for file in files:
        try:
            notice = compile_notice(load_job(file))
        except (GraspplanError, OSError, ValueError):
            continue
        if notice:
            typer.echo(f"graspplan batch: {notice}", err=True)
            return


def batch(
    jobs: List[str] = typer.Argument(..., help="Job files, folders (every *.yaml / *.yml inside) or glob patterns."),
    output: Path = typer.Option(..., "-o", "--output", help="Output folder: one result per job, summary.json, summary.csv."),
    workers: Optional[int] = typer.Option(None, "--workers", "-w", min=1, help="Worker processes (default: the number of cores)."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Run on the Dask scheduler at this address (tcp://host:8786)."),
    dask_local: bool = typer.Option(False, "--dask-local", help="Run on a local Dask cluster of --workers processes."),
    force: bool = typer.Option(False, "--force", help="Run every job again, even those whose result is up to date."),
) -> None:
    """Run many jobs in parallel with a progress bar; a rerun skips jobs whose result is up to date.

    Exit codes: 0 every job done (or skipped), 1 some failed (listed on stderr), 2 no job file matched
    or the output folder is not usable, 130 interrupted (finished results are kept).
    """
    with guarded(output):
        files = find_job_files(jobs)
        engine = Engine(workers or default_workers(), scheduler, dask_local)
        display = _Display()
        announced = []

        def update(state):
            if not announced:  # the output folder is claimed and the jobs read: say it before any runs
                announced.append(True)
                _announce_kernels(files)
            display.update(state)

        try:
            report = run_batch(files, output, engine, force=force, progress=update)
        finally:
            display.close()
    counts = ", ".join(f"{report.count(s)} {s}" for s in ("done", "skipped", "failed", "interrupted") if s != "interrupted" or report.interrupted)
    typer.echo(
        f"graspplan batch: {len(report.rows)} jobs: {counts} in {report.seconds:.1f} s ({engine.name}); "
        f"summary in {output / 'summary.json'}",
        err=True,
    )
    for row in report.failed:
        where = "" if row.error.startswith(row.file) else f"{row.file}: "
        typer.echo(f"  failed: {where}{row.error}", err=True)
    if report.interrupted:
        typer.echo("graspplan batch: interrupted; finished results are kept, a rerun resumes", err=True)
        raise typer.Exit(INTERRUPTED)
    raise typer.Exit(FAILED if report.failed else OK)


class _Display:
    """A rich progress bar on stderr (nothing when stderr is not a terminal): done/total, failures,
    elapsed and remaining time."""

    def __init__(self):
        from rich.console import Console

        self.console = Console(stderr=True)
        self.progress = None
        self.task = None

    def update(self, state) -> None:
        if not self.console.is_terminal:
            return
        if self.progress is None:
            self._start(state)
        self.progress.update(self.task, completed=state.finished, failed=state.failed)

    def _start(self, state) -> None:
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

        label = f"batch ({state.skipped} skipped)" if state.skipped else "batch"
        self.progress = Progress(
            TextColumn(label),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("[red]{task.fields[failed]} failed"),
            TimeElapsedColumn(),
            TextColumn("eta"),
            TimeRemainingColumn(),
            console=self.console,
            transient=True,
        )
        self.task = self.progress.add_task(label, total=state.total, failed=0)
        self.progress.start()

    def close(self) -> None:
        if self.progress is not None:
            self.progress.stop()
