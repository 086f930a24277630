"""Run a sweep into its directory, recording every run as it finishes; resume where it stopped.

Running the same sweep into the same directory again skips every run already recorded
(complete or failed; failed ones again with `retry_failed`) and runs the rest: after Ctrl-C, a
killed worker, a lost Dask scheduler or a killed main process, nothing finished is lost and
nothing is done twice. Only what a run's simulation did is recorded: an infrastructure error
(`InfrastructureLost`) leaves the runs it took pending and the sweep `interrupted`.
"""

from __future__ import annotations

import json
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fcctl.config import resolved_yaml
from fcctl.errors import ConfigError
from fcctl.files import remove_stale_temporaries, write_atomic
from fcctl.status import COMPLETE, FAILED, INCOMPLETE, INTERRUPTED
from fcctl.sweeps.executors import Executor, InfrastructureLost, LocalExecutor
from fcctl.sweeps.points import Run, Sweep, read_resolved
from fcctl.sweeps.results import (
    BASE_FILE,
    CSV_FILE,
    PARQUET_FILE,
    POINTS_DIR,
    RUNS_DIR,
    SPEC_FILE,
    SUMMARY_FILE,
    read_records,
    results_table,
    write_csv,
    write_parquet,
    write_record,
)
from fcctl.sweeps.worker import RunOutcome, RunTask, StopCheck


@dataclass(frozen=True)
class SweepProgress:
    """Counts after each recorded run (for a progress bar)."""

    total: int
    recorded: int  # complete + failed, including earlier invocations
    failed: int
    started_with: int  # recorded before this invocation


@dataclass(frozen=True)
class SweepResult:
    """What `run_sweep` did."""

    directory: Path
    total: int
    skipped: int  # already recorded before this invocation
    ran: int  # recorded by this invocation
    complete: int
    failed: int
    stopped_by: str | None  # the signal that stopped it
    tables: tuple[Path, ...]
    failures: tuple[tuple[int, str, str], ...]  # (index, run_id, error) of failed runs
    lost: str | None = None  # the infrastructure error that stopped it (`InfrastructureLost`)
    retried: int = 0  # runs recorded as failed before, run again (`retry_failed`)

    @property
    def pending(self) -> int:
        return self.total - self.complete - self.failed

    @property
    def interrupted_by(self) -> str | None:
        """Why runs are pending: the signal or the infrastructure error; None when none are."""
        return self.stopped_by or self.lost


def run_sweep(
    sweep: Sweep,
    out: Path,
    *,
    executor: Executor | None = None,
    should_stop: StopCheck | None = None,
    on_progress: Callable[[SweepProgress], None] | None = None,
    overwrite: bool = False,
    retry_failed: bool = False,
) -> SweepResult:
    """Run every run of `sweep` not yet recorded in `out`, recording each as it finishes.

    Args:
        sweep: from `load_sweep`.
        out: the sweep directory; created, or resumed if it holds the same sweep.
        executor: where runs execute; default `LocalExecutor()` (all cores).
        should_stop: polled while running; a signal name stops the sweep (runs in flight are
            abandoned and run again next time).
        on_progress: called after each recorded run.
        overwrite: empty `out` first if it holds something else.
        retry_failed: run failed runs again.

    Infrastructure errors are not results: when the executor loses its scheduler or workers
    (`InfrastructureLost`), the runs it had not finished stay pending, the summary says
    `interrupted` with the reason, and the result's `lost` says it.

    Raises:
        ConfigError: `out` is a file, holds something else, or holds a different sweep.
        SchedulerUnreachable: no Dask scheduler answers at the address (before anything is
            written).
    """
    executor = executor if executor is not None else LocalExecutor()
    executor.connect()
    try:
        return _run_sweep(sweep, out, executor, should_stop, on_progress, overwrite, retry_failed)
    finally:
        executor.close()


def _run_sweep(
    sweep: Sweep,
    out: Path,
    executor: Executor,
    should_stop: StopCheck | None,
    on_progress: Callable[[SweepProgress], None] | None,
    overwrite: bool,
    retry_failed: bool,
) -> SweepResult:
    _prepare(sweep, out, overwrite)
    records = read_records(out)
    by_id = {run.run_id: run for run in sweep.runs}
    finished = {
        rid
        for rid, record in records.items()
        if rid in by_id and (record["status"] == COMPLETE or not retry_failed)
    }
    todo = [run for run in sweep.runs if run.run_id not in finished]
    retried = sum(1 for run in todo if run.run_id in records)
    keep_runs = sweep.spec.keep == "runs"
    tasks = [
        RunTask(
            run.run_id,
            run.config,
            tuple(sweep.spec.metrics),
            str(out / RUNS_DIR / run.run_id) if keep_runs else None,
        )
        for run in todo
    ]
    status = {rid: records[rid]["status"] for rid in finished}
    skipped = len(finished)
    ran = 0

    def progress() -> None:
        if on_progress is not None:
            failed = sum(1 for s in status.values() if s == FAILED)
            on_progress(SweepProgress(len(sweep.runs), len(status), failed, skipped))

    progress()
    lost: str | None = None
    write_tables(out, sweep)  # `incomplete` while it runs: a sweep killed hard stays so
    try:
        for outcome in executor.run(tasks, should_stop):
            if outcome.status == INTERRUPTED:
                continue  # not a result: it runs again next time
            run = by_id[outcome.run_id]
            write_record(out, _record(run, outcome, keep_runs))
            status[run.run_id] = outcome.status
            ran += 1
            progress()
    except InfrastructureLost as exc:
        lost = str(exc)  # what finished is recorded; the rest is pending
    stopped_by = should_stop() if should_stop is not None else None
    tables = write_tables(out, sweep, stopped_by or lost or "")
    complete = sum(1 for s in status.values() if s == COMPLETE)
    failed_ids = {rid for rid, s in status.items() if s == FAILED}
    records = read_records(out)
    failures = tuple(
        (run.index, run.run_id, str(records[run.run_id].get("error")))
        for run in sweep.runs
        if run.run_id in failed_ids
    )
    return SweepResult(
        out,
        len(sweep.runs),
        skipped,
        ran,
        complete,
        len(failed_ids),
        stopped_by,
        tables,
        failures,
        lost,
        retried,
    )


def _record(run: Run, outcome: RunOutcome, keep_runs: bool) -> dict[str, Any]:
    return {
        "run_id": run.run_id,
        "index": run.index,
        "values": dict(run.values),
        "seed": run.seed,
        "stage": run.stage,
        "status": outcome.status,
        "error": outcome.error,
        "metrics": outcome.metrics,
        "wall_s": outcome.wall_s,
        "worker": outcome.worker,
        "run_dir": f"{RUNS_DIR}/{run.run_id}" if keep_runs else None,
        "finished_at": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }


def _prepare(sweep: Sweep, out: Path, overwrite: bool) -> None:
    """Create the sweep directory, or check that it holds this very sweep."""
    if out.exists() and not out.is_dir():
        raise ConfigError.single(str(out), "exists and is not a directory", path="--out")
    spec_text = sweep.resolved_yaml()
    base_text = resolved_yaml(sweep.base.config)
    spec_file = out / SPEC_FILE
    if out.is_dir() and any(out.iterdir()) and not overwrite:
        if not spec_file.is_file():
            raise ConfigError.single(
                str(out),
                "exists, is not empty and holds no sweep; choose another --out or pass --overwrite",
                path="--out",
            )
        differs = _differences(read_resolved(spec_file), sweep.resolved)
        base_file = out / BASE_FILE
        if base_file.is_file() and base_file.read_text(encoding="utf-8") != base_text:
            differs.append("the base experiment")
        if differs:
            raise ConfigError.single(
                str(spec_file),
                f"this directory holds a different sweep (it differs in {', '.join(differs)}); "
                "resume it with the spec it was started with, choose another --out, or pass "
                "--overwrite to start again",
            )
        remove_stale_temporaries(out / POINTS_DIR)  # a record half written when it was killed
        return  # resume
    if out.is_dir() and overwrite:
        shutil.rmtree(out)
    (out / POINTS_DIR).mkdir(parents=True, exist_ok=True)
    if sweep.spec.keep == "runs":
        (out / RUNS_DIR).mkdir(exist_ok=True)
    write_atomic(out / BASE_FILE, base_text)
    write_atomic(spec_file, spec_text)  # last: a directory with sweep.yaml is ready to resume


def _differences(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    keys = sorted(set(old) | set(new))
    return [key for key in keys if old.get(key) != new.get(key)]


def write_tables(out: Path, sweep: Sweep, interrupted_by: str | None = None) -> tuple[Path, ...]:
    """Rebuild results.csv, results.parquet and summary.json from the run records.

    The summary's status: `complete` when every run is recorded; else `interrupted` with
    `interrupted_by` (why this invocation ended early: a signal or an infrastructure error,
    "" when that is unknown) or, without it (while the sweep runs), `incomplete`.
    """
    records = read_records(out)
    ids = {run.run_id for run in sweep.runs}
    mine = [r for rid, r in records.items() if rid in ids]
    columns, rows = results_table(
        mine, sweep.axis_paths, sweep.spec.metrics, sweep.spec.keep == "runs"
    )
    write_csv(out / CSV_FILE, columns, rows)
    write_parquet(out / PARQUET_FILE, columns, rows)
    complete = sum(1 for r in mine if r["status"] == COMPLETE)
    failed = sum(1 for r in mine if r["status"] == FAILED)
    summary = {
        "name": sweep.spec.name,
        "runs": len(sweep.runs),
        "complete": complete,
        "failed": failed,
        "pending": len(sweep.runs) - complete - failed,
        "status": COMPLETE
        if complete + failed == len(sweep.runs)
        else INCOMPLETE
        if interrupted_by is None
        else INTERRUPTED,
    }
    if summary["status"] == INTERRUPTED:
        summary["interrupted_by"] = interrupted_by or None
    write_atomic(out / SUMMARY_FILE, json.dumps(summary, indent=2) + "\n")
    return out / CSV_FILE, out / PARQUET_FILE
