"""Where a batch's tasks run: a local process pool, or a Dask distributed cluster.

Both yield ``(index, TaskResult)`` as tasks finish, in completion order; a task whose worker died
comes back as a failed result. Closing the generator (or an interrupt while it waits) cancels the
tasks not yet finished and stops the local workers.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import warnings
from collections import deque
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Iterator

from ..jobs import preload
from .errors import BatchError
from .task import Task, TaskResult, one_line, run_task

#: seconds between a pool worker's checks that the batch process is still alive
_PARENT_CHECK = 1.0


@dataclass(frozen=True)
class Engine:
    """How to run a batch.

    Attributes
    ----------
    workers : int
        Processes of the local pool, or of the local Dask cluster.
    scheduler : str or None
        Address of a running Dask scheduler (``tcp://host:8786``): run there.
    dask_local : bool
        Start a local Dask cluster of ``workers`` processes (ignored when ``scheduler`` is given).
    connect_timeout : float
        Seconds to wait for the Dask scheduler before giving up.
    """

    workers: int = 1
    scheduler: str | None = None
    dask_local: bool = False
    connect_timeout: float = 10.0

    @property
    def name(self) -> str:
        if self.scheduler:
            return f"dask scheduler {self.scheduler}"
        return f"local dask cluster, {self.workers} workers" if self.dask_local else f"local pool, {self.workers} workers"


def run_tasks(tasks: list[Task], engine: Engine) -> Iterator[tuple[int, TaskResult]]:
    """Run ``tasks`` on ``engine``, yielding each result as it finishes."""
    if engine.scheduler or engine.dask_local:
        return _run_on_dask(tasks, engine)
    return _run_on_pool(tasks, engine.workers)


# -- local process pool ------------------------------------------------------------------------
def _pool_worker_setup(parent: int) -> None:
    """A pool worker leaves Ctrl-C to the batch process and exits when that process is gone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        while os.getppid() == parent:
            threading.Event().wait(_PARENT_CHECK)
        os._exit(1)

    threading.Thread(target=watch, name="graspplan-parent-watch", daemon=True).start()


def _run_on_pool(tasks: list[Task], workers: int) -> Iterator[tuple[int, TaskResult]]:
    """``workers`` single-process executors, one task in flight on each: a worker that dies (a crash,
    the OOM killer) fails exactly the job it was running, and its executor is replaced."""
    if not tasks:
        return
    workers = max(1, min(workers, len(tasks)))
    preload()
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else None
    context = multiprocessing.get_context(method)

    def executor() -> ProcessPoolExecutor:
        return ProcessPoolExecutor(1, mp_context=context, initializer=_pool_worker_setup, initargs=(os.getpid(),))

    queue = deque(enumerate(tasks))
    executors = [executor() for _ in range(workers)]
    running = {}  # future -> (task index, executor slot)

    def start(slot: int) -> None:
        if queue:
            index, task = queue.popleft()
            running[executors[slot].submit(run_task, task)] = (index, slot)

    try:
        for slot in range(workers):
            start(slot)
        while running:
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in sorted(finished, key=lambda f: running[f][0]):
                index, slot = running.pop(future)
                try:
                    result = future.result()
                except (KeyboardInterrupt, SystemExit):  # Ctrl-C in this process, not the job's
                    raise
                except BrokenProcessPool:
                    result = TaskResult.failure("its worker process died (killed or crashed) while running it")
                    executors[slot].shutdown(wait=False)
                    executors[slot] = executor()
                except BaseException as error:  # noqa: BLE001 - not a job's own failure (run_task catches those)
                    result = TaskResult.failure(f"worker failed: {one_line(error)}")
                start(slot)
                yield index, result
    finally:
        for pool in executors:
            if running:
                _stop_workers(pool)
            pool.shutdown(wait=True, cancel_futures=True)


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """Terminate the pool's processes (their running tasks are abandoned; they write nothing)."""
    if hasattr(pool, "terminate_workers"):  # Python 3.14
        pool.terminate_workers()
        return
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        if process.is_alive():
            process.terminate()


# -- Dask --------------------------------------------------------------------------------------
def _run_on_dask(tasks: list[Task], engine: Engine) -> Iterator[tuple[int, TaskResult]]:
    if not tasks:
        return
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    try:
        if engine.scheduler:
            client = Client(engine.scheduler, timeout=f"{engine.connect_timeout}s")
        else:
            with warnings.catch_warnings():  # the scheduler's health endpoint moves off a busy port 8787: fine
                warnings.filterwarnings("ignore", message="Port .* is already in use")
                cluster = LocalCluster(n_workers=engine.workers, threads_per_worker=1, processes=True, dashboard_address=None)
            client = Client(cluster)
    except (OSError, TimeoutError) as error:
        if cluster is not None:
            cluster.close()
        raise BatchError(f"cannot reach the Dask scheduler {engine.scheduler or '(local)'}: {one_line(error)}") from None
    pending = {}
    try:
        futures = [client.submit(run_task, task, pure=False) for task in tasks]
        pending = {future.key: index for index, future in enumerate(futures)}
        for future in as_completed(futures):
            index = pending.pop(future.key)
            try:
                result = future.result()
            except (KeyboardInterrupt, SystemExit):
                raise
            except BaseException as error:  # noqa: BLE001 - a lost worker (KilledWorker), not a job's own failure
                result = TaskResult.failure(f"worker failed: {one_line(error)}")
            future.release()
            yield index, result
    finally:
        if pending:
            client.cancel([f for f in futures if f.key in pending])
        client.close()
        if cluster is not None:
            cluster.close()
