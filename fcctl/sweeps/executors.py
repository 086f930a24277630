"""Where runs execute: in this process, in local worker processes, or on a Dask cluster.

Every executor takes the tasks still to do and yields an outcome as each run finishes, in
whatever order they finish; the sweep records each one as it arrives. All of them call
`fcctl.sweeps.worker.execute`, so a spec gives the same numbers whichever executor runs it.

Stopping: when `should_stop` returns a signal name, an executor submits nothing more, asks the
runs in flight to stop (local processes stop at their next interface cycle; Dask futures are
cancelled), yields what finished and returns. Interrupted runs are not results.

A local worker that dies (killed, out of memory, a crash in native code) breaks the process
pool. The runs that were in flight are then suspects: each is run again alone in a fresh pool,
and only a run that kills its worker when alone is recorded as failed.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections import deque
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Protocol

from fcctl.errors import FcctlError
from fcctl.status import FAILED
from fcctl.sweeps.worker import RunOutcome, RunTask, StopCheck, execute

#: The error of a run that killed its worker process.
WORKER_DIED = "the worker process died during this run (killed, out of memory or a crash)"

#: How often an executor looks at `should_stop` while it waits for runs [s].
POLL_INTERVAL = 0.1


class Executor(Protocol):
    """Runs tasks and yields their outcomes as they finish."""

    description: str

    def run(self, tasks: Sequence[RunTask], should_stop: StopCheck | None) -> Iterator[RunOutcome]:
        """Yield one outcome per finished task (fewer when stopped)."""
        ...


class InProcessExecutor:
    """One run after the other in this process (tests, debugging)."""

    description = "in this process"

    def run(self, tasks: Sequence[RunTask], should_stop: StopCheck | None) -> Iterator[RunOutcome]:
        for task in tasks:
            if should_stop is not None and should_stop() is not None:
                return
            yield execute(task, should_stop)


# --- local worker processes --------------------------------------------------------------

_stop_event: Any = None


def _worker_stop() -> str | None:
    return "SIGINT" if _stop_event is not None and _stop_event.is_set() else None


def _init_worker(stop_event: Any, parent_pid: int) -> None:
    """In each worker: the sweep's stop event, Ctrl-C left to the parent, and exit with it."""
    global _stop_event
    _stop_event = stop_event
    # Ctrl-C reaches the whole process group; the parent stops the workers through the event.
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch_parent() -> None:  # a killed parent (SIGKILL) must not leave workers behind
        while os.getppid() == parent_pid:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch_parent, daemon=True, name="fcctl-parent-watch").start()


def _execute_in_worker(task: RunTask) -> RunOutcome:
    return execute(task, _worker_stop)


class LocalExecutor:
    """Worker processes on this machine (spawned: no state inherited from the parent)."""

    def __init__(self, workers: int | None = None) -> None:
        self.workers = max(1, workers if workers is not None else (os.cpu_count() or 1))
        self.description = f"{self.workers} local worker process{'es' * (self.workers > 1)}"
        self.restarts = 0

    def _pool(self, context: Any, stop_event: Any) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=context,
            initializer=_init_worker,
            initargs=(stop_event, os.getpid()),
        )

    def run(self, tasks: Sequence[RunTask], should_stop: StopCheck | None) -> Iterator[RunOutcome]:
        context = multiprocessing.get_context("spawn")
        stop_event = context.Event()
        pending = deque(tasks)
        suspects: deque[RunTask] = deque()
        isolated: set[str] = set()  # suspects that ran alone
        inflight: dict[Future[RunOutcome], RunTask] = {}
        pool = self._pool(context, stop_event)
        stopping = False
        healthy = False  # a run came back from a worker: the workers can start at all

        def submit(task: RunTask) -> bool:
            try:
                inflight[pool.submit(_execute_in_worker, task)] = task
            except BrokenProcessPool:  # broke after the last wait: run it later
                suspects.appendleft(task) if task.run_id in isolated else pending.appendleft(task)
                return False
            return True

        try:
            while True:
                if not stopping and should_stop is not None and should_stop() is not None:
                    stopping = True
                    stop_event.set()
                broken = False
                if not stopping:
                    if suspects:  # alone, so that a run that kills its worker is found out
                        if not inflight:
                            isolated.add(suspects[0].run_id)
                            broken = not submit(suspects.popleft())
                    else:
                        # One run queued behind each running one: a worker starts its next
                        # run at once instead of waiting while this process records the last.
                        while pending and len(inflight) < 2 * self.workers and not broken:
                            broken = not submit(pending.popleft())
                if not inflight and not broken:
                    return
                done, _ = wait(inflight, timeout=POLL_INTERVAL, return_when=FIRST_COMPLETED)
                for future in done:
                    task = inflight.pop(future)
                    try:
                        outcome = future.result()
                    except BrokenProcessPool:
                        broken = True
                        if task.run_id in isolated and healthy:  # alone: it is the cause
                            yield RunOutcome(task.run_id, FAILED, WORKER_DIED)
                        else:
                            isolated.discard(task.run_id)
                            suspects.append(task)
                        continue
                    healthy = True
                    yield outcome
                if broken:
                    # The other runs in flight fail with the pool; they are suspects too.
                    for future in list(inflight):
                        task = inflight.pop(future)
                        try:
                            yield future.result()
                        except BrokenProcessPool:
                            suspects.append(task)
                    pool.shutdown(wait=True, cancel_futures=True)
                    self.restarts += 1
                    if not healthy and self.restarts >= 3:
                        raise ExecutorError(
                            "the local worker processes die before they finish any run"
                        )
                    pool = self._pool(context, stop_event)
        finally:
            stop_event.set()
            pool.shutdown(wait=True, cancel_futures=True)


# --- Dask ---------------------------------------------------------------------------------


class DaskExecutor:
    """Runs on an existing Dask distributed cluster (`tcp://HOST:PORT` of its scheduler).

    The workers need fcctl installed and the experiment's files (URDF, sensor design) at the
    same paths; with `keep: runs` also the sweep directory (a shared file system). Results come
    back to this process, which records them: with `keep: metrics` the workers write nothing.
    """

    def __init__(self, address: str, *, timeout: float = 10.0) -> None:
        self.address = address
        self.timeout = timeout
        self.description = f"the Dask cluster at {address}"

    def run(self, tasks: Sequence[RunTask], should_stop: StopCheck | None) -> Iterator[RunOutcome]:
        from distributed import Client

        try:
            client = Client(self.address, timeout=self.timeout, set_as_default=False)
        except Exception as exc:  # distributed raises several kinds (OSError, TimeoutError, ...)
            raise ExecutorError(
                f"cannot reach the Dask scheduler at {self.address}: {type(exc).__name__}: {exc}"
            ) from None
        try:
            futures = {client.submit(execute, task, pure=False): task for task in tasks}
            while futures:
                if should_stop is not None and should_stop() is not None:
                    client.cancel(list(futures))
                    return
                done = [future for future in futures if future.done()]
                if not done:
                    time.sleep(POLL_INTERVAL)
                    continue
                for future in done:
                    task = futures.pop(future)
                    try:
                        yield future.result()
                    except Exception as exc:  # KilledWorker: the run killed its workers
                        yield RunOutcome(task.run_id, FAILED, f"{type(exc).__name__}: {exc}")
        finally:
            client.close()


class ExecutorError(FcctlError):
    """An executor cannot start (no scheduler at the address, ...)."""
