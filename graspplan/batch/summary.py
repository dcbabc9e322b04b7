"""A batch's summary: one row per job, written as ``summary.json`` and ``summary.csv``."""

from __future__ import annotations

import csv
import io
import json
from dataclasses import asdict, dataclass
from pathlib import Path

from .. import __version__
from ..result import write_atomic

SCHEMA = "graspplan.batch/1"
#: the statuses a job can end a batch run with
DONE, FAILED, SKIPPED, INTERRUPTED = "done", "failed", "skipped", "interrupted"


@dataclass(frozen=True)
class JobReport:
    """One job's line of the summary.

    Attributes
    ----------
    file : str
        The job file, as found.
    name : str
        The job's name.
    kind : str
        ``optimize``, ``fixture``, ``servo``.
    status : str
        ``done`` (ran now), ``failed``, ``skipped`` (its result was up to date), or ``interrupted``
        (the batch was stopped before it finished).
    result : str or None
        Its result file's name inside the output folder (None unless done or skipped).
    best_quality : float or None
        Value of the job's quality function at its first-ranked grasp.
    force_closure : bool or None
        Whether that grasp is in force closure.
    seconds : float or None
        Wall time of the job in this run (None when it did not run).
    error : str
        The one-line error of a failed job ("" otherwise).
    content_hash : str
        The job's content hash (see :mod:`graspplan.batch.plan`).
    """

    file: str
    name: str
    kind: str
    status: str
    result: str | None
    best_quality: float | None
    force_closure: bool | None
    seconds: float | None
    error: str
    content_hash: str


FIELDS = tuple(JobReport.__dataclass_fields__)


def summary_document(rows: list[JobReport], seconds: float, engine: str, interrupted: bool) -> dict:
    """The JSON summary: totals first, then one record per job in batch order."""
    totals = {status: sum(1 for r in rows if r.status == status) for status in (DONE, SKIPPED, FAILED, INTERRUPTED)}
    return {
        "schema": SCHEMA,
        "graspplan_version": __version__,  # the key every result uses
        "graspplan": __version__,  # the same, under the name summaries had first (kept for scripts)
        "engine": engine,
        "interrupted": interrupted,
        "seconds": round(seconds, 3),
        "totals": {"jobs": len(rows), **totals},
        "jobs": [asdict(row) for row in rows],
    }


def summary_csv(rows: list[JobReport]) -> str:
    """The CSV summary: a header of :data:`FIELDS`, one line per job (empty cell for None)."""
    stream = io.StringIO()
    writer = csv.writer(stream, lineterminator="\n")
    writer.writerow(FIELDS)
    for row in rows:
        writer.writerow(_cell(getattr(row, field)) for field in FIELDS)
    return stream.getvalue()


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def write_summary(outdir: Path, rows: list[JobReport], seconds: float, engine: str, interrupted: bool) -> None:
    """Write ``summary.json`` and ``summary.csv`` in ``outdir``, each whole or not at all."""
    document = summary_document(rows, seconds, engine, interrupted)
    write_atomic(outdir / "summary.json", json.dumps(document, indent=2, allow_nan=False) + "\n")
    write_atomic(outdir / "summary.csv", summary_csv(rows))
