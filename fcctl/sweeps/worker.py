"""What a worker does with one run: simulate it, collect its metrics, never raise.

This is the function every executor calls, in this process, in a local worker process or on
a Dask worker, so the same run gives the same numbers wherever it runs.
"""

from __future__ import annotations

import os
import socket
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fcctl.config.models import ExperimentConfig
from fcctl.status import COMPLETE, FAILED

#: Polled by a run; returns a signal name to stop it (as `fcctl.experiment.runner`).
StopCheck = Callable[[], str | None]


@dataclass(frozen=True)
class RunTask:
    """A run to do: its id, its validated config, what to collect and where (keep: runs)."""

    run_id: str
    config: ExperimentConfig
    metrics: tuple[str, ...]
    run_dir: str | None = None


@dataclass(frozen=True)
class RunOutcome:
    """How a run ended, and its metrics (None where the run could not compute one)."""

    run_id: str
    status: str
    error: str | None = None
    metrics: dict[str, Any] = field(default_factory=dict)
    wall_s: float = 0.0
    worker: str = ""


def _worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def execute(task: RunTask, should_stop: StopCheck | None = None) -> RunOutcome:
    """Run one task; a failure of any kind becomes a FAILED outcome with its error.

    An interrupted run (`should_stop` said so) is INTERRUPTED: not a result, to be run again.
    """
    from fcctl.errors import FcctlError
    from fcctl.sweeps.points import flatten

    start = time.perf_counter()
    try:
        status, message, metrics = _simulate(task, should_stop)
    except FcctlError as exc:  # set-up problems (ConfigError from the plant's set-up, ...)
        status, message, metrics = FAILED, f"{type(exc).__name__}: {exc}", {}
    except Exception as exc:  # a bug or a numerical library error: this run fails, not the sweep
        last = traceback.extract_tb(exc.__traceback__)[-1:]
        where = f" ({last[0].filename}:{last[0].lineno})" if last else ""
        status, message, metrics = FAILED, f"{type(exc).__name__}: {exc}{where}", {}
    flat = flatten(metrics)
    return RunOutcome(
        run_id=task.run_id,
        status=status,
        error=message if status != COMPLETE else None,
        metrics={name: _number(flat.get(name)) for name in task.metrics},
        wall_s=time.perf_counter() - start,
        worker=_worker_name(),
    )


def _simulate(
    task: RunTask, should_stop: StopCheck | None
) -> tuple[str, str | None, dict[str, Any]]:
    if task.run_dir is None:
        from fcctl.experiment.run_dir import measure_stage

        outcome, metrics = measure_stage(task.config, should_stop=should_stop)
        return outcome.record.status, outcome.record.message or None, metrics
    from fcctl.config import LoadedExperiment
    from fcctl.experiment.run_dir import simulate

    stage = task.config.controller.stage
    result = simulate(
        LoadedExperiment(task.config, f"sweep run {task.run_id}"),
        Path(task.run_dir),
        [stage],
        should_stop=should_stop,
        overwrite=True,
    )
    metrics = result.summary["stages"].get(stage, {})
    return str(result.summary["status"]), result.summary.get("error"), metrics


def _number(value: Any) -> float | int | None:
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, int | float):
        return value
    return None
