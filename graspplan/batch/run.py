"""Run a batch: plan, skip what is up to date, run the rest, write each result as it comes, summarise.

Results are written by this (the batch) process only, each whole or not at all; the summary is
rewritten at the end of every run (also after an interrupt). The output folder holds a result for
exactly the jobs whose status is done or skipped: a job that fails loses its stale result.
"""

from __future__ import annotations

import os
import tempfile
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from ..result import remove_stale_temporaries, write_atomic
from .engines import Engine, run_tasks
from .errors import BatchError
from .plan import BATCH_KEY, JobEntry, current_result, plan_jobs
from .summary import DONE, FAILED, INTERRUPTED, SKIPPED, JobReport, write_summary
from .task import Task, TaskResult

LOCK_NAME = ".graspplan-batch.lock"


@dataclass(frozen=True)
class BatchProgress:
    """Handed to the progress callback after every finished job (and once before the first)."""

    finished: int  # jobs run in this batch so far (done or failed)
    failed: int
    total: int  # jobs to run (not counting the skipped ones)
    skipped: int
    last: JobReport | None = None


@dataclass(frozen=True)
class BatchReport:
    """A batch run: one row per job in batch order, wall time, and whether it was interrupted."""

    rows: list
    seconds: float
    interrupted: bool = False

    def count(self, status: str) -> int:
        return sum(1 for row in self.rows if row.status == status)

    @property
    def failed(self) -> list:
        return [row for row in self.rows if row.status == FAILED]


def run_batch(files, outdir, engine: Engine = Engine(), force: bool = False, progress=None) -> BatchReport:
    """Run the jobs in ``files`` into ``outdir``.

    Parameters
    ----------
    files : list of Path
        Job files (see :func:`graspplan.batch.discover.find_job_files`).
    outdir : Path
        Output folder (created when missing).
    engine : Engine
        Local pool (default) or Dask.
    force : bool
        Run every job, even those whose result is up to date.
    progress : callable, optional
        Called with a :class:`BatchProgress`.

    Raises
    ------
    BatchError
        When ``outdir`` is not a usable folder or another batch is writing into it.
    """
    began = time.perf_counter()
    outdir = Path(outdir)
    with _claimed(outdir):
        entries = plan_jobs([Path(f) for f in files], outdir)
        rows: list[JobReport | None] = [None] * len(entries)
        queued: list[int] = []
        for index, entry in enumerate(entries):
            if entry.error:
                rows[index] = _failed(entry, entry.error, None)
                _remove(entry.output)
            elif not force and (document := current_result(entry)) is not None:
                rows[index] = _skipped(entry, document)
            else:
                queued.append(index)
        skipped = len(entries) - len(queued) - sum(1 for entry in entries if entry.error)
        finished = failed = 0
        if progress is not None:
            progress(BatchProgress(0, 0, len(queued), skipped))
        interrupted = False
        results = run_tasks([_task(entries[i]) for i in queued], engine)
        try:
            for position, result in results:
                index = queued[position]
                row = rows[index] = _finish(entries[index], result)
                finished += 1
                failed += row.status == FAILED
                if progress is not None:
                    progress(BatchProgress(finished, failed, len(queued), skipped, row))
        except KeyboardInterrupt:
            interrupted = True
        finally:
            results.close()
        rows = [row or _unrecorded(entry) for row, entry in zip(rows, entries)]
        seconds = time.perf_counter() - began
        write_summary(outdir, rows, seconds, engine.name, interrupted)
    return BatchReport(rows, seconds, interrupted)


def _task(entry: JobEntry) -> Task:
    return Task(str(entry.file), str(entry.file.parent.resolve()), entry.data, entry.kind, entry.content_hash)


def _finish(entry: JobEntry, result: TaskResult) -> JobReport:
    if not result.ok:
        _remove(entry.output)
        return _failed(entry, result.error, result.seconds)
    write_atomic(entry.output, result.text)
    return JobReport(
        str(entry.file), entry.name, entry.kind, DONE, entry.output.name,
        result.best_quality, result.force_closure, round(result.seconds, 3), "", entry.content_hash,
    )  # fmt: skip


def _failed(entry: JobEntry, error: str, seconds) -> JobReport:
    seconds = None if seconds is None else round(seconds, 3)
    return JobReport(str(entry.file), entry.name, entry.kind, FAILED, None, None, None, seconds, error, entry.content_hash)


def _skipped(entry: JobEntry, document: dict, status: str = SKIPPED) -> JobReport:
    """The row of a job whose current result ``document`` is in OUTDIR (read from its batch block)."""
    block = document[BATCH_KEY]
    return JobReport(
        str(entry.file), entry.name, entry.kind, status, entry.output.name,
        block.get("best_quality"), block.get("force_closure"), None, "", entry.content_hash,
    )  # fmt: skip


def _unrecorded(entry: JobEntry) -> JobReport:
    """The row of a queued job the loop did not record: done when its result was written whole
    (Ctrl-C can land between writing a job's result and recording it), else interrupted."""
    document = current_result(entry)
    return _interrupted(entry) if document is None else _skipped(entry, document, DONE)


def _interrupted(entry: JobEntry) -> JobReport:
    return JobReport(str(entry.file), entry.name, entry.kind, INTERRUPTED, None, None, None, None, "", entry.content_hash)


def _remove(path: Path) -> None:
    try:
        path.unlink()
    except FileNotFoundError:
        pass


@contextmanager
def _claimed(outdir: Path):
    """Make ``outdir`` usable and hold it for this batch: created, writable, locked against a second
    batch, and cleared of temporary files a killed batch left behind."""
    if outdir.exists() and not outdir.is_dir():
        raise BatchError(f"{outdir}: not a folder")
    try:
        outdir.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise BatchError(f"{outdir}: cannot create the output folder ({error.strerror or error})") from None
    try:
        handle = os.open(outdir / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as error:
        raise BatchError(f"{outdir}: the output folder is not writable ({error.strerror or error})") from None
    try:
        _lock(handle, outdir)
        _probe(outdir)
        for pattern in (".*.tmp", ".*.tmp.*"):  # probes, and results a killed batch was writing
            remove_stale_temporaries(outdir, pattern)
        yield
    finally:
        os.close(handle)


def _lock(handle: int, outdir: Path) -> None:
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no lock
        return
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        raise BatchError(f"{outdir}: another batch is writing into this folder") from None


def _probe(outdir: Path) -> None:
    try:
        with tempfile.NamedTemporaryFile(dir=outdir, prefix=".probe.", suffix=".tmp"):
            pass
    except OSError as error:
        raise BatchError(f"{outdir}: the output folder is not writable ({error.strerror or error})") from None
