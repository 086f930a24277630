"""Infrastructure faults are never results: a lost Dask scheduler, a Dask worker killed mid-run,
no worker at all, worker processes that keep dying, a bad scheduler address.

Everything here is real: a `distributed` scheduler and workers as processes on 127.0.0.1,
`fcctl sweep` as a process, SIGKILL for the faults. The runs a fault takes stay pending (never
`failed`), the sweep exits 1 with one line saying what happened and its summary says
`interrupted`; the same command later does exactly the pending runs.
"""

from __future__ import annotations

import json
import re
import socket
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from fcctl.sweeps import DaskExecutor, LocalExecutor, load_sweep, read_records, run_sweep

from .cluster import cluster, free_port, killing_local_workers
from .conftest import sweep_process, wait_for_records
from .test_cli import SPEC as KILL_SPEC

Write = Callable[[str], Path]

# The kill test's sweep with 32 runs of 2 s (about 0.1 s each on one Dask worker): caught
# part-way after a few records.
SPEC = KILL_SPEC.replace("task.duration: 6.0", "task.duration: 2.0").replace("num: 12", "num: 16")


def _sweep(spec: Path, out: Path, *args: str) -> subprocess.Popen[str]:
    return sweep_process(str(spec), "--out", str(out), *args, cwd=out.parent)


def _snapshot(out: Path) -> dict[str, tuple[bytes, int]]:
    return {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in (out / "points").glob("*.json")}


def _check_interrupted(out: Path, stderr: str, reason: str) -> int:
    """The summary and the last line of an interrupted sweep; the number of pending runs."""
    records = read_records(out)
    assert all(r["status"] == "complete" for r in records.values()), records  # none failed
    summary = json.loads((out / "summary.json").read_text())
    pending = 32 - len(records)
    assert pending > 0
    assert (summary["status"], summary["failed"], summary["pending"]) == (
        "interrupted",
        0,
        pending,
    )
    assert reason in summary["interrupted_by"]
    lines = stderr.splitlines()
    assert lines[1:] == [
        f"sweep interrupted: {summary['interrupted_by']}; {pending} of 32 runs pending; "
        "run the same command again to finish them"
    ], stderr  # the note of the start, then this one line: no logging, no traceback
    return pending


def _finish(spec: Path, out: Path, address: str, before: dict[str, tuple[bytes, int]]) -> None:
    """The same command, on the cluster at `address`, does exactly the pending runs and
    leaves the others alone."""
    again = _sweep(spec, out, "--scheduler", address)
    stdout, stderr = again.communicate(timeout=60)
    assert again.returncode == 0, (stdout, stderr)
    assert f"{len(before)} of 32 runs were already recorded" in stdout
    assert f"ran {32 - len(before)}: 32 complete, 0 failed, 0 pending of 32" in stdout
    after = _snapshot(out)
    assert len(after) == 32
    assert all(after[name] == value for name, value in before.items())  # not run again
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["status"], summary["complete"]) == ("complete", 32)
    assert "interrupted_by" not in summary


def test_a_lost_scheduler_leaves_its_runs_pending_and_the_same_command_finishes_them(
    write_spec: Write, tmp_path: Path
) -> None:
    spec = write_spec(SPEC)
    out = tmp_path / "out"
    with cluster(tmp_path / "first") as first:
        sweep = _sweep(spec, out, "--scheduler", first.address)
        wait_for_records(out / "points", 3, sweep)
        first.kill_scheduler()
        stdout, stderr = sweep.communicate(timeout=30)
    assert sweep.returncode == 1, (stdout, stderr)
    reason = f"lost the Dask scheduler at {first.address}"
    pending = _check_interrupted(out, stderr, reason)
    assert f"0 failed, {pending} pending of 32" in stdout
    before = _snapshot(out)

    with cluster(tmp_path / "second") as second:  # a new cluster, at another address
        _finish(spec, out, second.address, before)


def test_a_dask_worker_killed_mid_run_leaves_that_run_pending_not_failed(
    write_spec: Write, tmp_path: Path
) -> None:
    # No second chance on another worker (allowed-failures 0): the run whose worker is killed
    # ends in KilledWorker at once, which is the cluster's doing, not the run's.
    env = {"DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "0"}
    spec = write_spec(SPEC)
    out = tmp_path / "out"
    with cluster(tmp_path / "logs", env=env) as running:
        sweep = _sweep(spec, out, "--scheduler", running.address)
        wait_for_records(out / "points", 3, sweep)
        (process,) = running.worker_processes(running.workers[0])
        process.kill()  # the nanny starts a new worker process, which does the other runs
        at_kill = len(list((out / "points").glob("*.json")))
        stdout, stderr = sweep.communicate(timeout=60)
        assert sweep.returncode == 1, (stdout, stderr)
        _check_interrupted(out, stderr, "died while running it (KilledWorker)")
        before = _snapshot(out)
        assert len(before) > at_kill, "the runs after the kill did not go on"
        _finish(spec, out, running.address, before)


def test_a_scheduler_without_workers_is_given_up_on_after_the_worker_timeout(
    write_spec: Write, tmp_path: Path
) -> None:
    sweep = load_sweep(write_spec(SPEC))
    with cluster(tmp_path / "logs", workers=0) as running:
        start = time.monotonic()
        result = run_sweep(
            sweep, tmp_path / "out", executor=DaskExecutor(running.address, worker_timeout=2.0)
        )
        waited = time.monotonic() - start
    assert result.lost == (
        f"the Dask scheduler at {running.address} has had no worker for 2 s "
        "(none started, or every one died)"
    )
    assert (result.complete, result.failed, result.pending) == (0, 0, 32)
    assert 2.0 <= waited < 30.0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["interrupted_by"] == result.lost


def test_runs_whose_local_worker_dies_even_alone_stay_pending(
    write_spec: Write, tmp_path: Path
) -> None:
    sweep = load_sweep(write_spec(SPEC.replace("num: 16", "num: 2")))  # 4 runs
    out = tmp_path / "out"
    with killing_local_workers(lambda: bool(read_records(out))):  # after the first record
        result = run_sweep(sweep, out, executor=LocalExecutor(1))
    assert result.lost is not None and "also when it ran alone" in result.lost, result
    assert result.failed == 0 and result.complete >= 1 and result.pending == 4 - result.complete
    assert all(r["status"] == "complete" for r in read_records(out).values())
    assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"
    again = run_sweep(sweep, out, executor=LocalExecutor(1))
    assert (again.skipped, again.ran, again.complete, again.lost) == (
        result.complete,
        result.pending,
        4,
        None,
    )


class _Silent:
    """A TCP listener that accepts and never says a word (not a Dask scheduler)."""

    def __init__(self) -> None:
        self.socket = socket.socket()
        self.socket.bind(("127.0.0.1", 0))
        self.socket.listen()
        self.port = int(self.socket.getsockname()[1])

    def close(self) -> None:
        self.socket.close()


@pytest.mark.parametrize(
    ("address", "message"),
    [
        ("tcp://127.0.0.1:{free}", r"nothing is listening there \(connection refused\)"),
        # NXDOMAIN at once, or (without a name server) the resolver's time bounded
        (
            "tcp://no-such-host.invalid:8786",
            r"(cannot resolve|resolving) the host 'no-such-host\.invalid'",
        ),
        ("tcp://127.0.0.1", r"no port; give tcp://HOST:PORT"),
        ("tls://127.0.0.1:8786", r"unsupported scheme 'tls'"),
        ("tcp://127.0.0.1:99999", r"the port must be a number from 1 to 65535"),
        ("127.0.0.1:{silent}", r"something listens there, but it is not a Dask scheduler"),
    ],
    ids=["refused", "unresolvable", "no-port", "scheme", "port-range", "not-a-scheduler"],
)
def test_a_bad_scheduler_address_is_exit_2_within_5_s_with_one_line(
    write_spec: Write, tmp_path: Path, address: str, message: str
) -> None:
    silent = _Silent()
    try:
        address = address.format(free=free_port(), silent=silent.port)
        start = time.monotonic()
        process = _sweep(write_spec(SPEC), tmp_path / "out", "--scheduler", address)
        stdout, stderr = process.communicate(timeout=30)
        took = time.monotonic() - start
    finally:
        silent.close()
    assert process.returncode == 2, (stdout, stderr)
    assert took < 5.0, took  # the connect timeout (2 s) bounds it
    assert stdout == ""
    (line,) = stderr.splitlines()  # nothing after it: no "Exception ignored", no logging
    assert line.startswith(f"error: --scheduler {address}: ")
    assert re.search(message, line), line
    assert not (tmp_path / "out").exists()  # nothing was written
