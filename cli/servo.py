"""``graspplan servo JOB.yaml [-o OUT.json] [--plot DIR]``."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from graspplan.servo import plot_servo, run_servo
from graspplan.spec import load_job

from .common import announce_compiling, check_folders, check_outputs, emit, guarded, stderr_progress

_STEPS = 1000  # progress bar resolution


def servo(
    job: Path = typer.Argument(..., help="Job file (YAML) with a servo: section."),
    output: Optional[Path] = typer.Option(None, "-o", "--output", help="Result file (JSON); stdout when omitted."),
    plot: Optional[Path] = typer.Option(
        None, "--plot", help="Folder for PNG plots (g3, distance or perimeter, contacts, fingers)."
    ),
) -> None:
    """Contact-point servoing (paper Sec. VII): move the object along the desired motion while the
    fingertips roll the contacts down the gradient of the simplified g3."""
    with guarded(job):
        check_outputs((output, "-o"))
        check_folders((plot, "--plot"))
        spec = load_job(job)
        announce_compiling(spec)
        update, close = stderr_progress(_STEPS, f"{spec.name}: servo")
        try:
            result = run_servo(spec, str(job), progress=lambda done: update(round(done * _STEPS)))
        finally:
            close()
        emit(result.to_json(), output)
        if plot is not None:
            plot_servo(result, plot)
