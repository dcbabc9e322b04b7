"""``graspplan verify RESULT.json``: re-check every certificate (exit 0 all hold, 1 one fails, 2 unreadable)."""

from __future__ import annotations

from pathlib import Path

import typer

from graspplan.tolerances import DEFAULT
from graspplan.verify import ResultFormatError, load_result, object_check, verify_result

from .common import BAD_INPUT, FAILED, QUIET, fail
from .reporting import Reporter

HELP = """Re-check every certificate, metric, bracket and quality value of a result from its contacts alone, and that the contacts lie on the job's object.

No optimiser and no conic solver: plain linear algebra (docs/certificates.md). The report line goes to stdout; with --quiet nothing else is printed, and the exit code is the answer.

Examples:
  graspplan verify example5.json
  graspplan verify evaluated.json --allow-uncertified
  graspplan verify /tmp/gear.json --job-dir configs

Exit codes:
  0   every certificate holds (at least one is checked, unless
      --allow-uncertified)
  1   a certificate, metric, bracket or quality value fails (named), a
      number is NaN or infinite, or nothing is certified (no grasps, or
      every grasp marked) and --allow-uncertified is not given
  2   the file is missing, not JSON, or not a result (structurally unreadable)
"""


def verify(
    result: Path = typer.Argument(..., metavar="RESULT.json", help="Result file (JSON) written by optimize or evaluate."),
    allow_uncertified: bool = typer.Option(
        False, "--allow-uncertified", help="Exit 0 even when the result has no certificate to check (no grasps, or all marked)."
    ),
    surface_tolerance: float = typer.Option(
        DEFAULT.surface_distance, "--surface-tolerance", help="Largest distance of a contact from the object, relative to its size."
    ),
    normal_tolerance: float = typer.Option(
        DEFAULT.surface_normal_degrees, "--normal-tolerance", help="Largest angle (degrees) between a normal and the surface's."
    ),
    base_dir: Path = typer.Option(
        None, "--job-dir", metavar="DIR", exists=True, file_okay=False,
        help="Folder the job's relative paths (meshes) are resolved from: the job file's folder. "
        "Default: the result's folder, then the working directory.",
    ),
    quiet: bool = QUIET,
) -> None:
    reporter = Reporter("verify", quiet)
    if not (surface_tolerance >= 0 and normal_tolerance >= 0):
        fail("command line: --surface-tolerance, --normal-tolerance: must not be negative", BAD_INPUT)
    try:
        data = load_result(result)
        objects = object_check(data, result, surface_tolerance, normal_tolerance, base_dir)
        report = verify_result(data, objects=objects)
    except ResultFormatError as error:
        message = str(error)
        fail(message if message.startswith(f"{result}: ") else f"{result}: {message}", BAD_INPUT)
    if not report.ok:
        fail(f"{result}: {report.failure}", FAILED)
    marked = ""
    if report.uncertified:
        marked = f"; {len(report.uncertified)} grasp(s) marked without a certificate: " + "; ".join(report.uncertified)
    skipped = f"; not checked: {'; '.join(report.not_checked)}" if report.not_checked else ""
    if report.checked == 0 and not allow_uncertified:
        fail(f"{result}: nothing is certified ({len(data['grasps'])} grasp(s), no certificate to check{marked}); "
             "pass --allow-uncertified to accept", FAILED)
    typer.echo(f"{result}: all {report.checked} certificates hold{marked}{skipped}")
    uncertified = f", {len(report.uncertified)} without one" if report.uncertified else ""
    reporter.summary(f"{result}: {report.checked} of {len(data['grasps'])} grasp(s) certified and re-checked{uncertified}: exit 0")


verify.__doc__ = HELP
