"""``graspplan evaluate JOB.yaml --contacts CONTACTS.json [-o OUT.json] [--metrics a,b]``."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from graspplan.evaluate import evaluate_job, parse_metric_list
from graspplan.result import to_json
from graspplan.limits import check_contacts_file
from graspplan.spec import load_job

from .common import check_folders, check_outputs, emit, guarded


def evaluate(
    job: Path = typer.Argument(..., help="Job file (YAML): object, contact model, friction, torque scale."),
    contacts: Path = typer.Option(..., "--contacts", help="Contacts file (JSON), or a result file."),
    output: Optional[Path] = typer.Option(None, "-o", "--output", help="Result file (JSON); stdout when omitted."),
    metrics: Optional[str] = typer.Option(None, "--metrics", help="Comma-separated metric names (default: all that apply)."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Folder for a PNG of the contacts on the object (3 views)."),
) -> None:
    """Compute the metrics and the force-closure certificate of given contacts (no optimisation)."""
    with guarded(job):
        check_outputs((output, "-o"))
        check_folders((plot, "--plot"))
        names = parse_metric_list(metrics)
        spec = load_job(job)
        check_contacts_file(contacts)
        document = evaluate_job(spec, contacts, str(job), job.parent, names)
        emit(to_json(document), output)
        if plot is not None:
            from graspplan.plots import traces_from_document, write_figures

            for path in write_figures(traces_from_document(document, str(job), job.parent), plot):
                typer.echo(f"wrote {path}", err=True)
