"""Running sweeps: the same numbers from every executor, failures recorded, resumption, tables."""

from __future__ import annotations

import csv
import json
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import psutil
import pyarrow.parquet as pq
import pytest

from fcctl.errors import ConfigError
from fcctl.sweeps import (
    DaskExecutor,
    InProcessExecutor,
    LocalExecutor,
    Sweep,
    load_sweep,
    read_records,
    run_sweep,
)
from fcctl.sweeps.worker import RunOutcome, RunTask, StopCheck

from .conftest import METRICS, SHORT

Write = Callable[[str], Path]

SPEC = f"""name: friction
base: BASE
overrides: {{{SHORT}}}
stages: [none, 4.2]
axes:
  - path: contact.friction.coefficient
    values: [0.05, 0.2]
seeds: 2
metrics: {METRICS}
"""


class Counting(InProcessExecutor):
    """In-process, remembering which runs it was given."""

    def __init__(self) -> None:
        self.given: list[str] = []

    def run(self, tasks: Sequence[RunTask], should_stop: StopCheck | None) -> Iterator[RunOutcome]:
        self.given += [t.run_id for t in tasks]
        yield from super().run(tasks, should_stop)


def _metrics(out: Path) -> dict[str, tuple[str, dict[str, object]]]:
    return {rid: (r["status"], r["metrics"]) for rid, r in read_records(out).items()}


@pytest.fixture
def sweep(write_spec: Write) -> Sweep:
    return load_sweep(write_spec(SPEC))


def test_local_and_dask_executors_give_the_in_process_results(sweep: Sweep, tmp_path: Path) -> None:
    from distributed import LocalCluster

    run_sweep(sweep, tmp_path / "here", executor=InProcessExecutor())
    expected = _metrics(tmp_path / "here")
    assert len(expected) == 8
    assert all(status == "complete" for status, _ in expected.values())
    assert all(m["peak_normal_force_N"] is not None for _, m in expected.values())
    # the friction coefficient matters: otherwise equality below would prove little
    assert len({json.dumps(m) for _, m in expected.values()}) > 2

    run_sweep(sweep, tmp_path / "local", executor=LocalExecutor(2))
    assert _metrics(tmp_path / "local") == expected

    with LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:
        # a short wait for workers: it must never fire while the cluster has some
        executor = DaskExecutor(cluster.scheduler_address, worker_timeout=0.5)
        run_sweep(sweep, tmp_path / "dask", executor=executor)
        workers = {r["worker"] for r in read_records(tmp_path / "dask").values()}
    assert _metrics(tmp_path / "dask") == expected
    assert not any(w.endswith(f":{os.getpid()}") for w in workers)  # ran on the cluster


def test_a_failing_point_is_recorded_with_its_error_and_the_others_complete(
    write_spec: Write, tmp_path: Path
) -> None:
    spec = write_spec(
        f"""base: BASE
overrides: {{{SHORT}}}
axes:
  - path: robot.armature
    values: [[60.0, 60.0, 30.0, 3.0, 3.0, 2.0], null, [60.0, 60.0, 30.0, 3.0, 3.0, 3.0]]
metrics: {METRICS}
"""
    )
    result = run_sweep(load_sweep(spec), tmp_path / "out", executor=LocalExecutor(2))
    assert (result.complete, result.failed, result.pending) == (2, 1, 0)
    records = sorted(read_records(tmp_path / "out").values(), key=lambda r: r["index"])
    assert [r["status"] for r in records] == ["complete", "failed", "complete"]
    assert "the integration diverged" in records[1]["error"]
    assert result.failures[0][2] == records[1]["error"]
    with open(tmp_path / "out" / "results.csv", encoding="utf-8") as stream:
        rows = list(csv.DictReader(stream))
    assert rows[1]["status"] == "failed" and "diverged" in rows[1]["error"]
    assert rows[1]["robot.armature"] == ""  # null
    assert json.loads(rows[0]["robot.armature"]) == [60.0, 60.0, 30.0, 3.0, 3.0, 2.0]


def test_resume_runs_only_what_is_missing_and_refuses_another_spec(
    sweep: Sweep, write_spec: Write, tmp_path: Path
) -> None:
    out = tmp_path / "out"
    run_sweep(sweep, out, executor=InProcessExecutor())
    expected = _metrics(out)
    lost = [r.run_id for r in sweep.runs[1::3]]
    for rid in lost:  # as if these had been in flight when the sweep was killed
        (out / "points" / f"{rid}.json").unlink()
    kept = {p.name: p.stat().st_mtime_ns for p in (out / "points").iterdir()}
    executor = Counting()
    result = run_sweep(sweep, out, executor=executor)
    assert executor.given == lost
    assert (result.skipped, result.ran, result.complete) == (8 - len(lost), len(lost), 8)
    assert _metrics(out) == expected
    assert all((out / "points" / n).stat().st_mtime_ns == t for n, t in kept.items())

    other = load_sweep(write_spec(SPEC.replace("0.2]", "0.3]"), "other.yaml"))
    with pytest.raises(ConfigError, match=r"holds a different sweep \(it differs in axes\)"):
        run_sweep(other, out, executor=InProcessExecutor())
    (tmp_path / "plain").mkdir()
    (tmp_path / "plain" / "notes.txt").write_text("x")
    with pytest.raises(ConfigError, match="holds no sweep"):
        run_sweep(sweep, tmp_path / "plain", executor=InProcessExecutor())


def test_failed_runs_are_kept_unless_retried(write_spec: Write, tmp_path: Path) -> None:
    spec = load_sweep(
        write_spec(
            f"""base: BASE
overrides: {{{SHORT}, robot.armature: null}}
metrics: {METRICS}
"""
        )
    )
    assert run_sweep(spec, tmp_path / "o", executor=InProcessExecutor()).failed == 1
    executor = Counting()
    run_sweep(spec, tmp_path / "o", executor=executor)
    assert executor.given == []
    run_sweep(spec, tmp_path / "o", executor=executor, retry_failed=True)
    assert executor.given == [spec.runs[0].run_id]


def test_tables_read_back_with_the_expected_columns(sweep: Sweep, tmp_path: Path) -> None:
    out = tmp_path / "out"
    run_sweep(sweep, out, executor=InProcessExecutor())
    columns = [
        "index",
        "run_id",
        "contact.friction.coefficient",
        "seed",
        "stage",
        "status",
        "error",
        "peak_normal_force_N",
        "desired_x_mm_end",
        "wall_s",
        "worker",
    ]
    records = sorted(read_records(out).values(), key=lambda r: r["index"])
    with open(out / "results.csv", encoding="utf-8", newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert list(rows[0]) == columns
    table = pq.read_table(out / "results.parquet")
    assert table.column_names == columns
    assert str(table.schema.field("peak_normal_force_N").type) == "double"
    assert str(table.schema.field("seed").type) == "int64"
    data = table.to_pylist()
    assert len(rows) == len(data) == len(sweep.runs)
    for row, parquet_row, record, run in zip(rows, data, records, sweep.runs, strict=True):
        assert row["run_id"] == parquet_row["run_id"] == run.run_id
        assert float(row["contact.friction.coefficient"]) == run.values[0][1]
        assert parquet_row["stage"] == run.stage and int(row["seed"]) == run.seed
        for name in ("peak_normal_force_N", "desired_x_mm_end"):
            assert float(row[name]) == parquet_row[name] == record["metrics"][name]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "complete" and summary["complete"] == 8


def test_stopping_keeps_what_finished_and_the_tables(sweep: Sweep, tmp_path: Path) -> None:
    out = tmp_path / "out"
    seen: list[int] = []

    def stop() -> str | None:
        return "SIGINT" if seen and seen[-1] >= 3 else None

    result = run_sweep(
        sweep,
        out,
        executor=LocalExecutor(2),
        should_stop=stop,
        on_progress=lambda p: seen.append(p.recorded),
    )
    assert result.stopped_by == "SIGINT"
    assert 3 <= result.complete < 8 and result.pending == 8 - result.complete
    with open(out / "results.csv", encoding="utf-8") as stream:
        assert len(list(csv.DictReader(stream))) == result.complete
    assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"
    again = run_sweep(sweep, out, executor=InProcessExecutor())
    assert (again.skipped, again.complete) == (result.complete, 8)


def test_a_killed_worker_costs_only_its_runs_a_retry(write_spec: Write, tmp_path: Path) -> None:
    spec = load_sweep(write_spec(SPEC.replace("task.duration: 1.0", "task.duration: 2.0")))
    out = tmp_path / "out"
    executor = LocalExecutor(2)
    killed: list[int] = []

    def kill_a_worker() -> None:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not killed:
            if len(list((out / "points").glob("*.json"))) >= 2 if out.exists() else False:
                workers = [
                    p
                    for p in psutil.Process().children()
                    if "resource_tracker" not in " ".join(p.cmdline())
                ]
                if workers:
                    workers[0].send_signal(signal.SIGKILL)
                    killed.append(workers[0].pid)
            time.sleep(0.01)

    killer = threading.Thread(target=kill_a_worker)
    killer.start()
    result = run_sweep(spec, out, executor=executor)
    killer.join()
    assert killed, "no worker was killed"
    assert executor.restarts >= 1
    assert (result.complete, result.failed) == (8, 0)  # the killed worker's run was retried
    assert _metrics(out) == _metrics_in_process(spec, tmp_path / "reference")


def _metrics_in_process(sweep: Sweep, out: Path) -> dict[str, tuple[str, dict[str, object]]]:
    run_sweep(sweep, out, executor=InProcessExecutor())
    return _metrics(out)


def test_keep_runs_writes_a_run_directory_per_run(write_spec: Write, tmp_path: Path) -> None:
    spec = load_sweep(
        write_spec(
            f"""base: BASE
overrides: {{{SHORT}}}
stages: [none, 4.2]
metrics: {METRICS}
keep: runs
"""
        )
    )
    out = tmp_path / "out"
    result = run_sweep(spec, out, executor=InProcessExecutor())
    assert result.complete == 2
    for run in spec.runs:
        record = read_records(out)[run.run_id]
        run_dir = out / record["run_dir"]
        summary = json.loads((run_dir / "summary.json").read_text())
        assert summary["status"] == "complete" and list(summary["stages"]) == [run.stage]
        assert (run_dir / run.stage / f"{run.stage}.mcap").is_file()
        metrics = summary["stages"][run.stage]
        assert record["metrics"]["peak_normal_force_N"] == metrics["peak_normal_force_N"]
    with open(out / "results.csv", encoding="utf-8") as stream:
        rows = list(csv.DictReader(stream))
    assert [r["run_dir"] for r in rows] == [f"runs/{r.run_id}" for r in spec.runs]
