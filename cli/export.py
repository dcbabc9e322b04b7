"""``graspplan export JOB.yaml -o part.stl``: write the job's object as a mesh file.

Thin layer over :func:`graspplan.export.export_object`: parses, calls, reports. A bad job or mesh
is one line on stderr and exit code 2, and no output file is written.
"""

from __future__ import annotations

from pathlib import Path

import typer

from graspplan.export import export_object
from graspplan.spec import load_job

from .common import check_outputs, guarded


def export(
    job: Path = typer.Argument(..., help="Job file (YAML) whose object is exported."),
    output: Path = typer.Option(..., "-o", "--output", help="Mesh file to write; the format follows the suffix (.stl .obj .ply .off .glb)."),
    resolution: int = typer.Option(5, min=0, max=7, help="Tessellation level of parametric surfaces (20 * 4**N triangles)."),
) -> None:
    """Export the job's object (mesh, CSG workpiece or parametric surface) as a triangle mesh file."""
    with guarded(job):
        check_outputs((output, "-o"))
        written = export_object(load_job(job), output, str(job), job.parent, resolution)
    typer.echo(f"wrote {written}", err=True)
