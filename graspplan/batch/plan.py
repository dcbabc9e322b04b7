"""A batch's plan: each job file's name, output file, kind and content hash, before anything runs.

Content hash (the resume rule): sha256 over, in order, the graspplan version, the job file's bytes,
and for every value of a key named ``path`` anywhere in the job (in document order) the value as
written and the bytes of the file it names, resolved relative to the job file's folder (a missing
file hashes as missing). A result whose recorded hash equals the job's current hash is up to date.

A hostile job cannot stall the plan: each job is read with the one job loader (size limit, bounded
alias expansion) and validated before it is hashed, and a referenced file is read only when it is a regular
file within :data:`graspplan.limits.MAX_MESH_BYTES` (a FIFO, ``/dev/zero`` or a huge file fails that
job, from its ``stat`` alone; the batch carries on).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .. import __version__
from ..errors import GraspplanError, SpecError
from ..jobs import job_kind, runner_for
from ..limits import MAX_JOB_BYTES, MAX_MESH_BYTES, read_limited
from ..spec import load_yaml, parse_job

#: key of the block a batch adds to every result document it writes
BATCH_KEY = "batch"
#: output names a job cannot take (the batch's own files)
RESERVED_NAMES = ("summary",)
_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")
_MAX_NAME = 96


@dataclass(frozen=True)
class JobEntry:
    """One job of a batch.

    Attributes
    ----------
    file : Path
        The job file, as found.
    name : str
        The job's ``name`` (its file stem when it has none).
    output : Path
        Its result file in the output folder (unique, safe on every file system).
    kind : str
        Its kind (:func:`graspplan.jobs.job_kind`).
    content_hash : str
        ``sha256:<hex>`` of the job and the files it references (module docstring).
    data : Any
        The job file's YAML as plain data (None when it could not be read).
    error : str
        Why the job cannot even be read ("" when it can).
    """

    file: Path
    name: str
    output: Path
    kind: str
    content_hash: str
    data: Any
    error: str = ""


def referenced_paths(data: Any, prefix: str = ""):
    """Yield (key path, value) for every string value of a key named ``path``, in document order."""
    if isinstance(data, dict):
        for key, value in data.items():
            where = f"{prefix}.{key}" if prefix else str(key)
            if key == "path" and isinstance(value, str):
                yield where, value
            else:
                yield from referenced_paths(value, where)
    elif isinstance(data, list):
        for index, value in enumerate(data):
            yield from referenced_paths(value, f"{prefix}[{index}]")


def content_hash(file: Path, data: Any) -> str:
    """The job's content hash (module docstring); ``data`` is its YAML as plain data or None.

    Raises
    ------
    SpecError
        When a referenced file exists but is not a regular file within the size limit.
    """
    digest = hashlib.sha256()

    def feed(label: str, payload: bytes) -> None:
        digest.update(f"{label}:{len(payload)}:".encode())
        digest.update(payload)

    feed("graspplan", __version__.encode())
    feed("job", _read(file))
    for key, value in referenced_paths(data):
        feed(key, value.encode())
        target = Path(value) if Path(value).is_absolute() else file.parent / value
        content = _read_referenced(target, file, key)
        feed("file", content if content is not None else b"")
        feed("missing", b"1" if content is None else b"0")
    return "sha256:" + digest.hexdigest()


def _read(path: Path):
    """The job file's bytes (None when unreadable or beyond the job size limit: it fails anyway)."""
    try:
        return read_limited(path, MAX_JOB_BYTES, str(path))
    except SpecError:
        return None


def _read_referenced(target: Path, file: Path, key: str):
    """A referenced file's bytes; None when it does not exist (the job fails where it runs)."""
    try:
        return read_limited(target, MAX_MESH_BYTES, str(file), key, "referenced file")
    except SpecError:
        if not os.path.lexists(target):
            return None
        raise


def safe_name(name: str) -> str:
    """A file name made of letters, digits, ``.``, ``_`` and ``-`` only (``job`` when nothing is left)."""
    cleaned = _UNSAFE.sub("-", name).strip("-.")[:_MAX_NAME].strip("-.")
    return cleaned or "job"


def unique_names(files: list[Path], names: list[str]) -> list[str]:
    """Safe output names, unique ignoring case: names that collide (or are reserved) all get a suffix
    from their file's path (8 hex digits of its sha256), so a job's output name does not depend on the
    order of the batch's other jobs."""
    safe = [safe_name(n) for n in names]
    counts: dict[str, int] = {}
    for name in safe:
        counts[name.casefold()] = counts.get(name.casefold(), 0) + 1
    taken: set[str] = set()
    result = []
    for file, name in zip(files, safe):
        if counts[name.casefold()] > 1 or name.casefold() in RESERVED_NAMES:
            name = f"{name}-{hashlib.sha256(str(file.resolve()).encode()).hexdigest()[:8]}"
        candidate, number = name, 1
        while candidate.casefold() in taken:
            number += 1
            candidate = f"{name}-{number}"
        taken.add(candidate.casefold())
        result.append(candidate)
    return result


def plan_jobs(files: list[Path], outdir: Path) -> list[JobEntry]:
    """Read every job file (YAML only: the spec is checked where the job runs) into a plan."""
    read = []
    for file in files:
        data, error = None, ""
        try:
            data = load_yaml(file)
            runner_for(job_kind(data), str(file))
            parse_job(data, str(file))  # validated before anything it names is read
            digest = content_hash(file, data)
        except GraspplanError as problem:
            error = str(problem).splitlines()[0]
            digest = content_hash(file, None)
        read.append((file, data, error, digest))
    names = [_job_name(file, data) for file, data, _, _ in read]
    outputs = unique_names(files, names)
    return [
        JobEntry(file, name, outdir / f"{output}.json", job_kind(data), digest, data, error)
        for (file, data, error, digest), name, output in zip(read, names, outputs)
    ]


def _job_name(file: Path, data: Any) -> str:
    if isinstance(data, dict) and isinstance(data.get("name"), str) and data["name"].strip():
        return data["name"]
    return file.stem


def current_result(entry: JobEntry) -> dict | None:
    """The existing result document of ``entry`` when it records the job's current content hash."""
    try:
        document = json.loads(entry.output.read_text())
    except (OSError, ValueError):
        return None
    block = document.get(BATCH_KEY) if isinstance(document, dict) else None
    if isinstance(block, dict) and block.get("content_hash") == entry.content_hash:
        return document
    return None
