"""Where runs execute: in this process, in local worker processes, or on a Dask cluster.

Every executor takes the tasks still to do and yields an outcome as each run finishes, in
whatever order they finish; the sweep records each one as it arrives. All of them call
`fcctl.sweeps.worker.execute`, so a spec gives the same numbers whichever executor runs it.

Stopping: when `should_stop` returns a signal name, an executor submits nothing more, asks the
runs in flight to stop (local processes stop at their next interface cycle; Dask futures are
cancelled), yields what finished and returns. Interrupted runs are not results.

Infrastructure errors are never results. A local worker that dies (killed, out of memory, a
crash in native code) breaks the process pool; the runs that were in flight are then suspects,
each run again alone in a fresh pool. A run whose worker dies again when it runs alone is left
pending, not failed (whether the run or the machine killed it cannot be told apart), and the
executor raises `InfrastructureLost` naming it once the other runs are done; so do workers that
die before any run came back. Only what `execute` returns is recorded, and it never raises.
The Dask executor (`fcctl.sweeps.cluster`) follows the same rule.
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
from fcctl.sweeps.worker import RunOutcome, RunTask, StopCheck, execute

#: Why a run is left pending whose worker process died twice, the second time running it
#: alone: the run may have caused it, or the machine (a kill, the out-of-memory killer).
WORKER_DIED = "its worker process died, also when it ran alone (killed, out of memory or a crash)"

#: How often an executor looks at `should_stop` while it waits for runs [s].
POLL_INTERVAL = 0.1


class Executor(Protocol):
    """Runs tasks and yields their outcomes as they finish."""

    description: str

    def connect(self) -> None:
        """Get ready to run (reach a cluster), before the sweep writes anything."""
        ...

    def close(self) -> None:
        """Let go of what `connect` or `run` holds (a cluster's client)."""
        ...

    def run(self, tasks: Sequence[RunTask], should_stop: StopCheck | None) -> Iterator[RunOutcome]:
        """Yield one outcome per finished task (fewer when stopped)."""
        ...


class InProcessExecutor:
    """One run after the other in this process (tests, debugging)."""

    description = "in this process"

    def connect(self) -> None:
        """Nothing to reach."""

    def close(self) -> None:
        """Nothing held."""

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

    def connect(self) -> None:
        """Nothing to reach: the worker processes start with the run."""

    def close(self) -> None:
        """Nothing held: `run` shuts its pool down."""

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
        lost: list[tuple[str, str]] = []  # (run id, why) of runs left pending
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
                    if lost and not stopping:
                        raise runs_lost(lost, "on the local worker processes")
                    return
                done, _ = wait(inflight, timeout=POLL_INTERVAL, return_when=FIRST_COMPLETED)
                for future in done:
                    task = inflight.pop(future)
                    try:
                        outcome = future.result()
                    except BrokenProcessPool:
                        broken = True
                        if task.run_id in isolated and healthy:  # alone: it, or the machine
                            lost.append((task.run_id, WORKER_DIED))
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
                        raise InfrastructureLost(
                            "the local worker processes die before they finish any run"
                        )
                    pool = self._pool(context, stop_event)
        finally:
            stop_event.set()
            pool.shutdown(wait=True, cancel_futures=True)


class ExecutorError(FcctlError):
    """An executor cannot run the tasks."""


class InfrastructureLost(ExecutorError):
    """The machinery under the runs failed (a lost scheduler or worker, workers that cannot
    start): not a result of any run. An executor raises it after yielding every run that did
    finish; the runs it had not finished stay pending, for the same command to do later.

    Attributes:
        run: the results of the study so far, when fcctl's Python API raised it; else None.
    """

    run: Any = None


def runs_lost(lost: Sequence[tuple[str, str]], where: str) -> InfrastructureLost:
    """The error for runs (run id, why) that their workers could not finish `where`."""
    reasons = list(dict.fromkeys(why for _, why in lost))
    why = reasons[0] + (f" (and {len(reasons) - 1} other reasons)" if len(reasons) > 1 else "")
    count = f"{len(lost)} run{'s' * (len(lost) > 1)}"
    return InfrastructureLost(f"{count} could not finish {where}: {why}")
