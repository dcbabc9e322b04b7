"""One job run where a worker runs it: plain data in, JSON text and summary fields out.

A task carries the job's YAML as data (not its path), so a worker needs no access to the job file;
files the job references (meshes) are read by the worker at their path. The worker never writes:
the text comes back and the batch writes it (whole or not at all), so a killed worker leaves
nothing behind. Every failure of a job becomes a failed result with a one-line message.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import GraspplanError
from ..jobs import runner_for
from ..result import clean, to_json
from ..spec import parse_job
from .plan import BATCH_KEY


@dataclass(frozen=True)
class Task:
    """What a worker needs: the job as plain data, where it came from, its kind and content hash."""

    file: str
    base_dir: str
    data: Any
    kind: str
    content_hash: str


@dataclass(frozen=True)
class TaskResult:
    """A finished task: the result file's text ("" when the job failed) and its summary fields."""

    ok: bool
    text: str
    best_quality: float | None
    force_closure: bool | None
    seconds: float
    error: str = ""

    @classmethod
    def failure(cls, message: str, seconds: float = 0.0) -> "TaskResult":
        return cls(False, "", None, None, seconds, message)


def one_line(error: BaseException) -> str:
    """An error's first line; errors graspplan raises on purpose speak for themselves, others are named."""
    text = str(error).strip().splitlines()[0] if str(error).strip() else ""
    if isinstance(error, GraspplanError):
        return text or type(error).__name__
    return f"{type(error).__name__}: {text}" if text else type(error).__name__


def run_task(task: Task) -> TaskResult:
    """Run one job: its kind's runner, the batch block added, serialised to JSON text."""
    began = time.perf_counter()
    try:
        runner = runner_for(task.kind, task.file)
        job = parse_job(task.data, task.file)
        outcome = runner(job, task.file, Path(task.base_dir))
        best, closure = clean(outcome.best_quality), clean(outcome.force_closure)
        document = dict(outcome.document)
        document[BATCH_KEY] = {"content_hash": task.content_hash, "kind": task.kind, "best_quality": best, "force_closure": closure}
        text = to_json(document)
    except (KeyboardInterrupt, SystemExit, GeneratorExit):
        raise
    except BaseException as error:  # noqa: BLE001 - a Rust panic (pyo3) derives from BaseException
        return TaskResult.failure(one_line(error), time.perf_counter() - began)
    return TaskResult(True, text, best, closure, time.perf_counter() - began)
