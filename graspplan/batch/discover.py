"""Which job files a batch runs: files, folders and glob patterns, in a stable order."""

from __future__ import annotations

import glob
from pathlib import Path

from .errors import BatchError

#: file name endings a folder's job files have
JOB_SUFFIXES = (".yaml", ".yml")
_GLOB_CHARACTERS = set("*?[")


def find_job_files(arguments) -> list[Path]:
    """The job files named by ``arguments``, each once, in argument order.

    Parameters
    ----------
    arguments : iterable of str or Path
        A file (taken whatever its suffix), a folder (every ``*.yaml`` and ``*.yml`` directly
        inside it, sorted by name) or a glob pattern (``**`` recurses; matches sorted, folders
        dropped).

    Raises
    ------
    BatchError
        When an argument matches no job file (a typo must not pass silently), or none is given.
    """
    found: list[Path] = []
    seen: set[Path] = set()
    for argument in arguments:
        matches = _expand(str(argument))
        if not matches:
            raise BatchError(f"{argument}: no job file matched")
        for path in matches:
            key = path.resolve()
            if key not in seen:
                seen.add(key)
                found.append(path)
    if not found:
        raise BatchError("no job file given")
    return found


def _expand(argument: str) -> list[Path]:
    path = Path(argument)
    if path.is_dir():
        return sorted(p for p in path.iterdir() if p.suffix.lower() in JOB_SUFFIXES and p.is_file())
    if path.is_file():
        return [path]
    if _GLOB_CHARACTERS & set(argument):
        return [Path(p) for p in sorted(glob.glob(argument, recursive=True)) if Path(p).is_file()]
    return []
