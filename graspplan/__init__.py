"""graspplan: grasp and fixture planning with exact-cone quality functions.

The public API is :data:`__all__`: read a job (:func:`load_job`, :func:`parse_job`, :class:`Job`),
run it (:func:`run_job`), evaluate given contacts (:func:`evaluate_job`), re-check a result file
(:func:`load_result`, :func:`verify_result`), and the errors they raise. The names are imported on
first use (PEP 562), so ``import graspplan`` stays cheap (no numpy, pydantic, numba, matplotlib or
trimesh). docs/architecture.md maps the modules behind them.

The library never prints and never imports the command-line layer; see ``graspplan.cli``
(the top-level ``cli/`` folder) for the ``graspplan`` command.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .errors import CertificateError, GraspplanError, SolverError, SpecError, SurfaceError

__version__ = "0.1.0"

#: public name -> the module that defines it, imported when the name is first used
_LAZY = {
    "Job": "graspplan.spec",
    "load_job": "graspplan.spec",
    "parse_job": "graspplan.spec",
    "run_job": "graspplan.optimize",
    "evaluate_job": "graspplan.evaluate",
    "load_result": "graspplan.verify",
    "verify_result": "graspplan.verify",
    "ResultFormatError": "graspplan.verify",
}

__all__ = [
    "CertificateError",
    "GraspplanError",
    "Job",
    "ResultFormatError",
    "SolverError",
    "SpecError",
    "SurfaceError",
    "__version__",
    "evaluate_job",
    "load_job",
    "load_result",
    "parse_job",
    "run_job",
    "verify_result",
]

if TYPE_CHECKING:  # the same names, for type checkers and editors
    from .evaluate import evaluate_job
    from .optimize import run_job
    from .spec import Job, load_job, parse_job
    from .verify import ResultFormatError, load_result, verify_result


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later look-ups skip __getattr__
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
