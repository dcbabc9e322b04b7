"""All figures of one job, written as PNG files into a folder."""

from __future__ import annotations

import re
from pathlib import Path

from .canvas import save_figure
from .flows import merit_figure, quality_figure
from .traces import FlowTraces
from .trajectories import trajectory_figure


def file_stem(name: str) -> str:
    """A job name made safe for a file name (letters, digits, ``-``, ``_``, ``.``)."""
    stem = re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._")
    return stem or "job"


def write_figures(data: FlowTraces, directory) -> list[Path]:
    """Write ``<name>_quality.png``, ``<name>_merit.png`` and ``<name>_trajectories.png``.

    The line charts and the paths need flow histories; without them (``evaluate``, or a result
    written without ``output.history``) only ``<name>_contacts.png`` is written: the trajectory
    figure's views of the grasps, without paths. The folder is created if needed. Returns the
    files written, in that order.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    stem = file_stem(data.name)
    written = []
    views = "trajectories" if any(t.flow is not None for t in data.traces) else "contacts"
    for suffix, make in (("quality", quality_figure), ("merit", merit_figure), (views, trajectory_figure)):
        figure = make(data)
        if figure is None:
            continue
        written.append(save_figure(figure, directory / f"{stem}_{suffix}.png"))
    return written
