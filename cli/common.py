"""What every command shares: turning library errors into one line and an exit code, and output."""

from __future__ import annotations

import os
import sys
import warnings
from contextlib import contextmanager
from pathlib import Path

import typer

from graspplan.errors import GraspplanError, SpecError
from graspplan.result import check_output_file, check_output_folder, write_atomic

#: exit codes (CONTRACT.md)
OK, FAILED, BAD_INPUT = 0, 1, 2


def fail(message: str, code: int = BAD_INPUT):
    """Print one line on stderr and exit."""
    typer.echo(f"graspplan: {message}", err=True)
    raise typer.Exit(code)


#: exit code of an unexpected error (a bug in graspplan, not in the input): EX_SOFTWARE
INTERNAL = 70


@contextmanager
def guarded(file=None, quiet: bool = False):
    """Library errors become one line on stderr and exit code 2.

    Warnings (numpy's RuntimeWarnings on absurd input, for example) are held back while the command
    runs: a failing command prints its one line only; a command that succeeds shows each distinct
    warning once, after its work (none when ``quiet``). An unexpected exception is a bug: one line naming ``file`` (the
    command's input) and exit code 70, with the traceback only when ``GRASPPLAN_TRACEBACK`` is set.
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")  # once per place: a warning in a loop is not recorded a million times
        try:
            yield
        except GraspplanError as error:
            fail(str(error).splitlines()[0] if str(error) else type(error).__name__)
        except (typer.Exit, typer.Abort, KeyboardInterrupt, SystemExit):
            raise
        except RecursionError:
            fail(f"{file}: input nested too deeply" if file else "input nested too deeply")
        except MemoryError:
            fail(f"{file}: not enough memory for this input" if file else "not enough memory for this input")
        except Exception as error:  # noqa: BLE001 - the last resort: never a traceback for the user
            if os.environ.get("GRASPPLAN_TRACEBACK"):
                raise
            text = str(error).strip().splitlines()[0][:200] if str(error).strip() else ""
            where = f"{file}: " if file else ""
            fail(f"{where}internal error ({type(error).__name__}{': ' + text if text else ''}); please report it", INTERNAL)
    seen = set()
    for warning in [] if quiet else caught:
        line = f"graspplan: warning: {warning.category.__name__}: {str(warning.message).splitlines()[0] if str(warning.message) else ''}"
        if line not in seen:
            seen.add(line)
            typer.echo(line, err=True)


def check_outputs(*pairs) -> None:
    """Check each (path, option) an output will be written to, before any work (None: not given)."""
    for path, option in pairs:
        if path is not None:
            check_output_file(path, option)


def check_folders(*pairs) -> None:
    """Check each (folder, option) outputs will be written into, before any work (None: not given)."""
    for path, option in pairs:
        if path is not None:
            check_output_folder(path, option)


def emit(text: str, output: Path | None) -> None:
    """Write a result to ``output`` atomically, or to stdout when no file is given."""
    if output is None:
        sys.stdout.write(text)
        sys.stdout.flush()
    else:
        try:
            write_atomic(output, text)
        except OSError as error:  # checked before the work, but a disk can fill up meanwhile
            raise SpecError(output, "-o", f"cannot write: {error.strerror or error}") from None


def announce_compiling(spec, reporter) -> None:
    """One line on stderr before a job compiles kernels that are not cached yet (about half a
    minute, once per installation), then those kernels compiled ahead on the usable cores
    (:func:`graspplan.jobs.compile_ahead`); nothing when they are cached, the job needs none, or
    (the line) quiet. Where compiling ahead fails, the job compiles them itself, as before."""
    from graspplan.jobs import compile_ahead, compile_notice

    message = compile_notice(spec)
    if message:
        reporter.note(f"graspplan: {message}")
        try:
            compile_ahead(spec)
        except (RuntimeError, OSError) as error:
            reporter.note(f"graspplan: compiling ahead failed ({error}); the job compiles its kernels itself")


#: the ``--quiet`` option every command takes
QUIET = typer.Option(False, "--quiet", "-q", help="Print nothing on stderr but errors (no progress, notes, warnings or summary).")
