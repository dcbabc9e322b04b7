"""Batches of jobs on a local process pool or a Dask cluster, resumable (see docs/batch.md)."""

from .discover import find_job_files
from .engines import Engine
from .errors import BatchError
from .run import BatchProgress, BatchReport, run_batch

__all__ = ["BatchError", "BatchProgress", "BatchReport", "Engine", "find_job_files", "run_batch"]
