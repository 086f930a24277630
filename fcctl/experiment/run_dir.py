"""A run: one or more stages of an experiment into a run directory (docs/design.md §5).

    DIR/config.yaml      fully resolved config (every default written out)
    DIR/summary.json     status and per-stage metrics, rewritten after every stage
    DIR/<stage>/         one rosbag2 directory per complete stage (metadata.yaml + .mcap)
    DIR/<stage>.failed/  or .interrupted/: the log of a stage that did not complete

`summary.json` says "running" until the last stage is done, so a run killed hard never looks
complete; its `status` is "complete" only when every stage completed.
"""

from __future__ import annotations

import json
import shutil
import statistics
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from fcctl import __version__
from fcctl.config import LoadedExperiment, resolved_yaml
from fcctl.config.models import ExperimentConfig
from fcctl.errors import ConfigError, RunInterrupted, SimulationError
from fcctl.experiment.metrics import stage_metrics
from fcctl.experiment.runner import ProgressCallback, StageOutcome, StopCheck, run_stage
from fcctl.files import write_atomic
from fcctl.spatial import se3_from_config
from fcctl.status import COMPLETE, RUNNING

SUMMARY = "summary.json"
#: `on_progress(stage, simulated_time_s, duration_s)` of `simulate`.
StageProgress = Callable[[str, float, float], None]
CONFIG = "config.yaml"


@dataclass
class RunResult:
    """What `simulate` did: where, the summary it wrote, and how it ended."""

    directory: Path
    summary: dict[str, Any]
    outcomes: dict[str, StageOutcome] = field(default_factory=dict)
    error: SimulationError | RunInterrupted | None = None


def object_normal(config: ExperimentConfig) -> np.ndarray:
    """Surface normal of the object (into it) in the world frame, for the normal-force metrics."""
    T_w_o = se3_from_config(config.task.goal_pose) * se3_from_config(config.contact.object.offset)
    return np.asarray(T_w_o.rotation[:, 2])


def measure_stage(
    config: ExperimentConfig,
    *,
    should_stop: StopCheck | None = None,
    on_progress: ProgressCallback | None = None,
) -> tuple[StageOutcome, dict[str, Any]]:
    """Run one stage (the config's controller.stage) and compute its metrics; no files."""
    outcome = run_stage(config, should_stop=should_stop, on_progress=on_progress)
    metrics = stage_metrics(outcome.record, config, object_normal(config))
    metrics["timing"] = {
        "wall_s": outcome.wall_seconds,
        "controller_cycle_median_us": (  # not np.median: it imports numpy.ma (7 ms)
            1e6 * float(statistics.median(outcome.controller_seconds))
            if len(outcome.controller_seconds)
            else None
        ),
    }
    metrics.update(outcome_metrics(outcome, config))
    return outcome, metrics


def outcome_metrics(outcome: StageOutcome, config: ExperimentConfig) -> dict[str, Any]:
    """What the loop counted (not in the record): the interface and the direct gains.

    interface: packets sent, lost, late, stale (late ones dropped, a newer segment had
    arrived) and the robot's starved ticks; the segment length in cycles, seconds and servo
    time constants. direct (controller.type direct): the gains, the stiffness and crossover
    they were tuned for.
    """
    from fcctl.config.models import servo_time_constant

    counts = outcome.interface
    interface = config.interface
    horizon_s = interface.horizon_cycles * interface.period
    out: dict[str, Any] = {
        "interface_starved_ticks": outcome.starved_ticks,
        "interface": {
            "period_s": interface.period,
            "latency_cycles": interface.latency_cycles,
            "horizon_cycles": interface.horizon_cycles,
            "horizon_s": horizon_s,
            "horizon_time_constants": horizon_s / servo_time_constant(config),
            "packets_sent": counts.sent,
            "packets_lost": counts.lost,
            "packets_late": counts.late,
            "packets_stale": counts.stale,
            "starved_ticks": counts.starved_ticks,
        },
    }
    gains = outcome.direct_gains
    if gains is not None:
        axes = [i for i in range(3) if gains.kp[i] > 0.0]
        out["direct"] = {
            "kp_m_per_N": float(gains.kp[axes].max()) if axes else 0.0,
            "ki_m_per_N": float(gains.ki[axes].max()) if axes else 0.0,
            "tuned_stiffness_N_per_m": float(np.nanmax(gains.stiffness)) if axes else None,
            "crossover_rad_s": gains.crossover,
            "delay_s": gains.delay,
        }
    return out


def stage_config(config: ExperimentConfig, stage: str) -> ExperimentConfig:
    """The experiment with its compensation stage set."""
    controller = config.controller.model_copy(update={"stage": stage})
    return config.model_copy(update={"controller": controller})


def log_name(stage: str, status: str) -> str:
    """Directory (and MCAP file) name of a stage's log: the stage, marked unless complete."""
    return stage if status == COMPLETE else f"{stage}.{status}"


def prepare_directory(out: Path, overwrite: bool) -> bool:
    """Create `out`, or empty it with `overwrite`; True if it did not exist before.

    Raises:
        ConfigError: `out` exists, is not empty, and `overwrite` is False; or is a file.
    """
    if out.exists() and not out.is_dir():
        raise ConfigError.single(str(out), "exists and is not a directory", path="--out")
    if out.is_dir() and any(out.iterdir()):
        if not overwrite:
            raise ConfigError.single(
                str(out),
                "exists and is not empty; choose another --out or pass --overwrite",
                path="--out",
            )
        shutil.rmtree(out)
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    return created


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Write JSON atomically (temporary file + rename): readers never see half a file."""
    write_atomic(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def simulate(
    loaded: LoadedExperiment,
    out: Path,
    stages: Sequence[str],
    *,
    should_stop: StopCheck | None = None,
    overwrite: bool = False,
    write_logs: bool = True,
    on_progress: StageProgress | None = None,
) -> RunResult:
    """Run the given compensation stages of an experiment into the run directory `out`.

    Stops at the first stage that fails or is interrupted; that stage's log is written under
    a marked name and the summary says how the run ended. `on_progress(stage, simulated_s,
    duration_s)` is called as each stage goes on (see `run_stage`).

    Raises:
        ConfigError: bad output directory or a set-up that cannot be built (the directory is
            removed again if this call created it).
    """
    from fcctl.logs import write_stage

    config = loaded.config
    created = prepare_directory(out, overwrite)
    summary: dict[str, Any] = {
        "fcctl_version": __version__,
        "name": config.name,
        "source": loaded.source,
        "config": CONFIG,
        "seed": config.seed,
        "status": RUNNING,
        "stages": {},
    }
    result = RunResult(out, summary)
    try:
        (out / CONFIG).write_text(resolved_yaml(config), encoding="utf-8")
        write_json(out / SUMMARY, summary)
        for stage in stages:
            cfg = stage_config(config, stage)
            outcome, metrics = measure_stage(
                cfg,
                should_stop=should_stop,
                on_progress=None if on_progress is None else partial(on_progress, stage),
            )
            record = outcome.record
            name = log_name(stage, record.status)
            if write_logs:
                write_stage(record, out, name, plant_decimation=cfg.logging.plant_decimation)
            metrics["log"] = name if write_logs else None
            summary["stages"][stage] = metrics
            result.outcomes[stage] = outcome
            if outcome.error is not None:
                summary["status"] = record.status
                summary["error"] = str(outcome.error)
                result.error = outcome.error
                break
            write_json(out / SUMMARY, summary)
        else:
            summary["status"] = COMPLETE
        write_json(out / SUMMARY, summary)
    except ConfigError:
        if created:
            shutil.rmtree(out, ignore_errors=True)
        raise
    return result
