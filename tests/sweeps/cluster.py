"""A real Dask cluster for the fault tests: a scheduler and workers as processes on 127.0.0.1.

Each process is started in its own session, so that it and its children (a worker's nanny
starts the worker process) are ended together by their process group id; every wait is
bounded.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import psutil

from .conftest import REPO


def free_port() -> int:
    """A TCP port nothing listens on now (on the loopback)."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def _env(extra: dict[str, str]) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(REPO), **extra}


class Cluster:
    """A scheduler and its worker processes (with nannies), started by `cluster()`."""

    def __init__(self, log_dir: Path, env: dict[str, str]) -> None:
        self.port = free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.log_dir = log_dir
        self.env = env
        self.scheduler: subprocess.Popen[bytes] | None = None
        self.workers: list[subprocess.Popen[bytes]] = []

    def _start(self, name: str, argv: list[str]) -> subprocess.Popen[bytes]:
        log = open(self.log_dir / f"{name}.log", "ab")  # noqa: SIM115  (closed with the process)
        return subprocess.Popen(
            [sys.executable, "-m", *argv],
            env=_env(self.env),
            stdout=log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
        )

    def start_scheduler(self) -> None:
        self.scheduler = self._start(
            "scheduler",
            [
                "distributed.cli.dask_scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                str(self.port),
                "--no-dashboard",
            ],
        )
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            assert self.scheduler.poll() is None, self.logs()
            with socket.socket() as probe:
                if probe.connect_ex(("127.0.0.1", self.port)) == 0:
                    return
            time.sleep(0.1)
        raise AssertionError(f"the scheduler did not listen within 30 s\n{self.logs()}")

    def start_worker(self) -> subprocess.Popen[bytes]:
        worker = self._start(
            f"worker{len(self.workers)}",
            [
                "distributed.cli.dask_worker",
                self.address,
                "--nworkers",
                "1",
                "--nthreads",
                "1",
                "--no-dashboard",
            ],
        )
        self.workers.append(worker)
        return worker

    def wait_for_workers(self, count: int, timeout: float = 45.0) -> None:
        """Until `count` workers are connected to the scheduler."""
        from distributed import Client

        with Client(self.address, timeout=10, set_as_default=False) as client:
            client.wait_for_workers(count, timeout=timeout)

    def worker_processes(self, worker: subprocess.Popen[bytes]) -> list[psutil.Process]:
        """The worker processes a nanny started (its children, not the resource tracker)."""
        return [
            p
            for p in psutil.Process(worker.pid).children()
            if "resource_tracker" not in " ".join(p.cmdline())
        ]

    def kill_scheduler(self) -> None:
        assert self.scheduler is not None
        os.killpg(self.scheduler.pid, signal.SIGKILL)
        self.scheduler.wait(timeout=10)

    def logs(self) -> str:
        return "\n".join(
            f"--- {path.name}\n{path.read_text(errors='replace')[-3000:]}"
            for path in sorted(self.log_dir.glob("*.log"))
        )

    def stop(self) -> None:
        """End every process started, with its children (their process groups), and wait."""
        for process in [*self.workers, self.scheduler]:
            if process is None:
                continue
            # the group outlives its leader while a nanny's worker process lives
            with contextlib.suppress(ProcessLookupError):
                os.killpg(process.pid, signal.SIGKILL)
            process.wait(timeout=10)


@contextmanager
def cluster(
    log_dir: Path, workers: int = 1, env: dict[str, str] | None = None
) -> Iterator[Cluster]:
    """A running scheduler with `workers` connected workers; everything ended afterwards."""
    log_dir.mkdir(parents=True, exist_ok=True)
    running = Cluster(log_dir, env or {})
    try:
        running.start_scheduler()
        for _ in range(workers):
            running.start_worker()
        if workers:
            running.wait_for_workers(workers)
        yield running
    finally:
        running.stop()


@contextmanager
def killing_local_workers(when: Callable[[], bool]) -> Iterator[None]:
    """Kill every worker process of this process (not the resource tracker), again and again
    once `when()` is true, until the block ends: a machine that keeps killing them."""
    stop = threading.Event()

    def kill() -> None:
        while not stop.is_set():
            if when():
                for child in psutil.Process().children():
                    with contextlib.suppress(psutil.Error):  # gone (or a zombie) already
                        if "resource_tracker" not in " ".join(child.cmdline()):
                            child.kill()
            time.sleep(0.02)

    thread = threading.Thread(target=kill, daemon=True, name="worker-killer")
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join(timeout=10)
