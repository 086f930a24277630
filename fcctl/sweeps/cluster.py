"""Runs on an existing Dask distributed cluster, and the check of its scheduler's address.

The cluster is infrastructure, not part of an experiment: a lost scheduler, a cancelled
future, a worker that dies or never starts, an error before `execute` even runs on a worker
(which itself never raises) — none of that says anything about a run. Such runs are left
pending and the executor raises `InfrastructureLost` after yielding every run that did finish,
so the sweep records what it has and the same command does the rest later.

A bad `--scheduler` address is found out before anything is written, within the connect
timeout: the address is parsed, its host resolved, its port connected to and the scheduler
asked who it is, each step with its own clear message (`SchedulerUnreachable`).
"""

from __future__ import annotations

import asyncio
import contextlib
import re
import socket
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar, cast

from fcctl.sweeps.executors import (
    POLL_INTERVAL,
    ExecutorError,
    InfrastructureLost,
    runs_lost,
)
from fcctl.sweeps.worker import RunOutcome, RunTask, StopCheck, execute

#: How long finding and greeting the scheduler may take [s] (`fcctl sweep` exits within it).
CONNECT_TIMEOUT = 2.0
#: How long a sweep waits while the scheduler has no worker at all [s] (none started yet, or
#: every one died) before it stops and leaves its runs pending.
WORKER_TIMEOUT = 60.0
#: How often the executor asks the scheduler how many workers it has [s].
WORKER_CHECK_INTERVAL = 1.0
#: How long closing the client may take [s]; after a lost scheduler there is nothing to wait for.
CLOSE_TIMEOUT = 2.0

T = TypeVar("T")

_ADDRESS = re.compile(r"^(?:(?P<scheme>[A-Za-z][A-Za-z0-9+.-]*)://)?(?P<location>.*)$")


class SchedulerUnreachable(ExecutorError):
    """No Dask scheduler answers at the address given (malformed, unknown host, nothing
    listening, no answer, not a scheduler): bad input, found before anything is written."""


def parse_scheduler(address: str) -> tuple[str, int]:
    """The host and port of `tcp://HOST:PORT` (or `HOST:PORT`; IPv6 hosts in brackets).

    Raises:
        SchedulerUnreachable: not such an address, with what is wrong in it.
    """
    match = _ADDRESS.match(address.strip())
    scheme = (match.group("scheme") if match else None) or "tcp"
    location = match.group("location") if match else ""
    if scheme.lower() != "tcp":
        raise SchedulerUnreachable(
            f"{address}: unsupported scheme {scheme!r}; give tcp://HOST:PORT of the scheduler"
        )
    host, sep, port_text = location.rpartition(":")
    if not sep and location and "/" not in location:
        raise SchedulerUnreachable(f"{address}: no port; give tcp://HOST:PORT (Dask's is 8786)")
    if not sep or not host or "/" in location:
        raise SchedulerUnreachable(f"{address}: not an address; give tcp://HOST:PORT")
    if host.startswith("[") and host.endswith("]"):
        host = host[1:-1]
    if not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
        raise SchedulerUnreachable(
            f"{address}: the port must be a number from 1 to 65535 (got {port_text!r})"
        )
    return host, int(port_text)


def probe_scheduler(address: str, timeout: float = CONNECT_TIMEOUT) -> str:
    """Check that a Dask scheduler answers at `address` within `timeout` seconds.

    Returns:
        The address as `tcp://HOST:PORT`, for the client.

    Raises:
        SchedulerUnreachable: what went wrong, one step at a time.
    """
    host, port = parse_scheduler(address)
    deadline = time.monotonic() + timeout
    try:
        infos = _in_thread(
            lambda: socket.getaddrinfo(host, port, 0, socket.SOCK_STREAM), _left(deadline)
        )
    except socket.gaierror as exc:
        raise SchedulerUnreachable(
            f"{address}: cannot resolve the host {host!r} ({exc.strerror})"
        ) from None
    except TimeoutError:
        raise SchedulerUnreachable(
            f"{address}: resolving the host {host!r} took longer than {timeout:g} s"
        ) from None
    family, kind, proto, _, sockaddr = infos[0]
    with socket.socket(family, kind, proto) as probe:
        probe.settimeout(_left(deadline))
        try:
            probe.connect(sockaddr)
        except ConnectionRefusedError:
            raise SchedulerUnreachable(
                f"{address}: nothing is listening there (connection refused); start the "
                "scheduler (`dask scheduler`) or check the address"
            ) from None
        except TimeoutError:
            raise SchedulerUnreachable(
                f"{address}: no answer within {timeout:g} s; check the address and the network"
            ) from None
        except OSError as exc:
            raise SchedulerUnreachable(f"{address}: cannot connect: {exc.strerror}") from None
    url = f"tcp://[{host}]:{port}" if ":" in host else f"tcp://{host}:{port}"
    try:
        server = _in_thread(lambda: asyncio.run(_identity(url, _left(deadline))), _left(deadline))
    except Exception:  # a handshake that times out or a peer that speaks something else
        server = None
    if server != "Scheduler":
        raise SchedulerUnreachable(
            f"{address}: something listens there, but it is not a Dask scheduler"
            + (f" (a {server})" if server else "")
        )
    return url


def _in_thread(call: Callable[[], T], timeout: float) -> T:
    """`call()` in a daemon thread, given up on after `timeout` seconds (TimeoutError): a
    resolver or a peer that hangs can neither hold up the command nor its exit."""
    box: list[Any] = []

    def run() -> None:
        try:
            box.append((True, call()))
        except BaseException as exc:  # handed to the caller
            box.append((False, exc))

    thread = threading.Thread(target=run, daemon=True, name="fcctl-probe")
    thread.start()
    thread.join(timeout)
    if not box:
        raise TimeoutError(f"no answer within {timeout:g} s")
    ok, value = box[0]
    if not ok:
        raise value
    return cast(T, value)


def _left(deadline: float) -> float:
    return max(0.05, deadline - time.monotonic())


async def _identity(url: str, timeout: float) -> str | None:
    """The `type` a Dask server at `url` says it is (Scheduler, Worker, Nanny)."""
    from distributed.comm import connect

    async def ask() -> str | None:
        comm = await connect(url, timeout=timeout)
        try:
            await comm.write({"op": "identity", "reply": True})
            answer = await comm.read()
        finally:
            await comm.close()
        return answer.get("type") if isinstance(answer, dict) else None

    return await asyncio.wait_for(ask(), timeout)


class DaskExecutor:
    """Runs on an existing Dask distributed cluster (`tcp://HOST:PORT` of its scheduler).

    The workers need fcctl installed and the experiment's files (URDF, sensor design) at the
    same paths; with `keep: runs` also the sweep directory (a shared file system). Results come
    back to this process, which records them: with `keep: metrics` the workers write nothing.
    """

    def __init__(
        self,
        address: str,
        *,
        timeout: float = CONNECT_TIMEOUT,
        worker_timeout: float = WORKER_TIMEOUT,
    ) -> None:
        self.address = address
        self.timeout = timeout
        self.worker_timeout = worker_timeout
        self.description = f"the Dask cluster at {address}"
        self._client: Any = None

    def connect(self) -> None:
        """Connect to the scheduler now (done by `run` otherwise).

        Raises:
            SchedulerUnreachable: no scheduler answers at the address within the timeout.
        """
        if self._client is not None:
            return
        from distributed import Client

        url = probe_scheduler(self.address, self.timeout)
        try:
            self._client = Client(url, timeout=self.timeout, set_as_default=False)
        except Exception as exc:  # it answered the probe a moment ago: gone since
            raise SchedulerUnreachable(
                f"{self.address}: {type(exc).__name__}: {exc}".rstrip()
            ) from None

    def close(self) -> None:
        """Close the connection (bounded: a lost scheduler has nothing to say goodbye to)."""
        client, self._client = self._client, None
        if client is not None:
            with contextlib.suppress(Exception):
                client.close(timeout=CLOSE_TIMEOUT)

    def run(self, tasks: Sequence[RunTask], should_stop: StopCheck | None) -> Iterator[RunOutcome]:
        self.connect()
        client = self._client
        try:
            yield from self._run(client, tasks, should_stop)
        finally:
            self.close()

    def _run(
        self, client: Any, tasks: Sequence[RunTask], should_stop: StopCheck | None
    ) -> Iterator[RunOutcome]:
        lost_scheduler = InfrastructureLost(f"lost the Dask scheduler at {self.address}")
        try:
            futures = {client.submit(execute, task, pure=False): task for task in tasks}
        except Exception:  # the connection broke while submitting
            raise lost_scheduler from None
        lost: list[tuple[str, str]] = []  # (run id, why) of runs the cluster could not run
        checked = workers_seen = time.monotonic()
        while futures:
            if should_stop is not None and should_stop() is not None:
                with contextlib.suppress(Exception):
                    client.cancel(list(futures))
                return
            if client.status not in ("running", "connecting"):
                raise lost_scheduler
            done = [future for future in futures if future.done()]
            finished = [f for f in done if f.status == "finished"]
            for future in finished:  # results first: they may still be fetched
                task = futures.pop(future)
                try:
                    yield future.result(timeout=self.timeout)
                except Exception:  # the data went with the scheduler or its worker
                    raise lost_scheduler from None
            for future in (f for f in done if f not in finished):
                task = futures.pop(future)
                if future.status == "cancelled":  # not by us: the connection was lost
                    raise lost_scheduler
                lost.append((task.run_id, _why(future)))
            if done:
                continue
            now = time.monotonic()
            if now - checked >= WORKER_CHECK_INTERVAL:
                checked = now
                try:
                    workers = client.scheduler_info(n_workers=0).get("n_workers", 0)
                except Exception:
                    raise lost_scheduler from None
                if workers:
                    workers_seen = now
                elif now - workers_seen > self.worker_timeout:
                    raise InfrastructureLost(
                        f"the Dask scheduler at {self.address} has had no worker for "
                        f"{self.worker_timeout:g} s (none started, or every one died)"
                    )
            time.sleep(POLL_INTERVAL)
        if lost:
            raise runs_lost(lost, "on the Dask cluster")


def _why(future: Any) -> str:
    """What went wrong with a future that errored: `execute` never raises, so it is the
    cluster's doing (KilledWorker: the workers running it died; or the task could not even
    start on a worker)."""
    with contextlib.suppress(Exception):
        error = future.exception(timeout=CLOSE_TIMEOUT)
        name = type(error).__name__
        if name == "KilledWorker":
            return "its Dask workers died while running it (KilledWorker)"
        return f"{name}: {error}"
    return "the cluster lost it"
