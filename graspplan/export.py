"""Export a job's object (mesh, CSG workpiece, or a tessellated parametric surface) as a mesh file."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from .errors import SpecError
from .surfaces import Surface

FORMATS = (".stl", ".obj", ".ply", ".off", ".glb")


def object_mesh(surface: Surface, resolution: int = 5):
    """The triangle mesh of a surface as a ``trimesh.Trimesh``, in the surface's own frame.

    Mesh surfaces give their (checked, refined, smoothed) mesh; parametric surfaces their
    tessellation (an icosphere of ``20 * 4**resolution`` triangles projected onto the surface).
    """
    import trimesh

    vertices, faces = surface.tessellate(resolution=resolution)
    return trimesh.Trimesh(np.asarray(vertices, dtype=float), np.asarray(faces), process=False)


def export_mesh(mesh, output) -> Path:
    """Write ``mesh`` to ``output`` (format from the suffix), whole or not at all.

    Raises
    ------
    SpecError
        On an unsupported suffix (key ``output``).
    """
    output = Path(output)
    suffix = output.suffix.lower()
    if suffix not in FORMATS:
        raise SpecError(str(output), "", f"unsupported mesh format {output.suffix!r} (one of: {', '.join(FORMATS)})")
    data = mesh.export(file_type=suffix[1:])
    if isinstance(data, str):
        data = data.encode()
    handle, temporary = tempfile.mkstemp(prefix=f".{output.name}.", dir=output.parent if str(output.parent) else ".")
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(temporary, 0o666 & ~mask)  # an ordinary file, not mkstemp's private one
        os.replace(temporary, output)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise
    return output


def export_object(job, output, file: str = "<job>", base_dir: Path | None = None, resolution: int = 5) -> Path:
    """Build the job's object and write its mesh to ``output``; returns the path written."""
    from .problem import build_surface

    surface = build_surface(job, file, base_dir)
    return export_mesh(object_mesh(surface, resolution), output)
