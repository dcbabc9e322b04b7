"""What every command shares: turning library errors into one line and an exit code, and output."""

from __future__ import annotations

import sys
from contextlib import contextmanager
from pathlib import Path

import typer

from graspplan.errors import GraspplanError
from graspplan.result import write_atomic

#: exit codes (CONTRACT.md)
OK, FAILED, BAD_INPUT = 0, 1, 2


def fail(message: str, code: int = BAD_INPUT):
    """Print one line on stderr and exit."""
    typer.echo(f"graspplan: {message}", err=True)
    raise typer.Exit(code)


@contextmanager
def guarded():
    """Library errors become one line on stderr and exit code 2."""
    try:
        yield
    except GraspplanError as error:
        fail(str(error).splitlines()[0] if str(error) else type(error).__name__)


def emit(text: str, output: Path | None) -> None:
    """Write a result to ``output`` atomically, or to stdout when no file is given."""
    if output is None:
        sys.stdout.write(text)
        sys.stdout.flush()
    else:
        write_atomic(output, text)


def stderr_progress(total: int, label: str):
    """A rich progress bar on stderr (nothing when stderr is not a terminal); returns (update, close)."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    console = Console(stderr=True)
    if not console.is_terminal:
        return (lambda done: None), (lambda: None)
    progress = Progress(
        TextColumn(label),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console,
        transient=True,
    )
    task = progress.add_task(label, total=total)
    progress.start()
    return (lambda done: progress.update(task, completed=done)), progress.stop


def announce_compiling(spec) -> None:
    """One line on stderr before a job compiles kernels that are not cached yet (about half a
    minute, once per installation); nothing when they are cached or the job needs none."""
    from graspplan.jobs import compile_notice

    message = compile_notice(spec)
    if message:
        typer.echo(f"graspplan: {message}", err=True)
