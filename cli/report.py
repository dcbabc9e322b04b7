"""``graspplan report RESULT.json|BATCH_DIR -o report.html [--job-dir DIR]``."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from graspplan.errors import SpecError

from .common import QUIET, check_outputs, fail, guarded
from .reporting import Reporter

HELP = """Write a result (or a batch folder) as self-contained HTML pages that work offline.

A page shows the ranked grasps with every metric and its certificate re-checked by verify's own code, an interactive 3-D view of each grasp (object, contacts, inward forces, friction cones, the fingers' paths, gripper boxes) and the flows. A batch folder gets a summary page with a row per job, each linking to the job's page written beside it.

A servo result's page shows the contacts' paths over the object and g3, the distance (or perimeter) and the residuals against time.

Examples:
  graspplan report example5.json -o example5.html
  graspplan report servo.json -o servo.html
  graspplan report out/ -o out/index.html --job-dir configs/

Exit codes:
  0   done: the pages are written
  2   bad input: not a result or batch folder, a mesh not found, a bad
      output name; nothing is written
  70  a bug in graspplan (one line; GRASPPLAN_TRACEBACK=1 shows the traceback)
"""


def report(
    source: Path = typer.Argument(
        ..., metavar="RESULT.json", help="Result file (JSON) of optimize, evaluate or servo, or a batch output folder (with summary.json)."
    ),
    output: Path = typer.Option(..., "-o", "--output", help="HTML page to write (for a batch: the summary page; each job's page goes beside it)."),
    job_dir: Optional[Path] = typer.Option(
        None, "--job-dir", help="Folder that relative paths in the result's job (mesh files) start from; default: the result's folder."
    ),
    quiet: bool = QUIET,
) -> None:
    reporter = Reporter("report", quiet)
    if output.suffix.lower() not in (".html", ".htm"):
        fail(f"{output}: the report must end in .html")
    with guarded(source, quiet):
        check_outputs((output, "-o"))
        from graspplan.plots.report import write_report

        try:
            written = write_report(source, output, job_dir)
        except SpecError as error:
            if error.key.startswith("object") and "not found" in error.message and job_dir is None:
                raise SpecError(error.file, error.key, error.message + " (give the job file's folder with --job-dir)") from None
            raise
    jobs = len(written) - 1
    beside = "" if jobs == 0 else f" and {jobs} job page{'s' if jobs > 1 else ''} beside it"
    reporter.summary(f"wrote {written[0]}{beside}: report of {source}")


report.__doc__ = HELP
