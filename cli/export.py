"""``graspplan export JOB.yaml -o part.stl``: write the job's object as a mesh file.

Thin layer over :func:`graspplan.export.export_object`: parses, calls, reports. A bad job or mesh
is one line on stderr and exit code 2, and no output file is written.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from graspplan.errors import GraspplanError


def export(
    job: Annotated[Path, typer.Argument(help="Job file (YAML) whose object is exported.")],
    output: Annotated[
        Path, typer.Option("--output", "-o", help="Mesh file to write; the format follows the suffix (.stl .obj .ply .off .glb).")
    ],
    resolution: Annotated[
        int, typer.Option(min=0, max=7, help="Tessellation level for parametric surfaces (20 * 4**N triangles).")
    ] = 5,
) -> None:
    """Export the job's object (mesh, CSG workpiece or parametric surface) as a triangle mesh file."""
    from graspplan.export import export_object
    from graspplan.spec import load_job

    try:
        written = export_object(load_job(job), output, str(job), job.parent, resolution)
    except GraspplanError as error:
        typer.echo(f"error: {error}", err=True)
        raise typer.Exit(2) from None
    typer.echo(f"wrote {written}", err=True)
