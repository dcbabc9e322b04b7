"""``graspplan verify RESULT.json``: re-check every certificate (exit 0 all hold, 1 one fails, 2 unreadable)."""

from __future__ import annotations

from pathlib import Path

import typer

from graspplan.verify import ResultFormatError, load_result, verify_result

from .common import BAD_INPUT, FAILED, fail


def verify(result: Path = typer.Argument(..., help="Result file (JSON) written by optimize or evaluate.")) -> None:
    """Re-check every certificate of a result from its contacts alone (no optimiser)."""
    try:
        report = verify_result(load_result(result))
    except ResultFormatError as error:
        fail(str(error), BAD_INPUT)
    if not report.ok:
        fail(f"{result}: {report.failure}", FAILED)
    message = f"{result}: all {report.checked} certificates hold"
    if report.uncertified:
        message += f"; {len(report.uncertified)} grasp(s) marked without a certificate: " + "; ".join(report.uncertified)
    typer.echo(message)
