"""A run: one or more stages of an experiment into a run directory (docs/design.md §5).

    DIR/config.yaml      fully resolved config (every default written out)
    DIR/summary.json     status and per-stage metrics, rewritten after every stage
    DIR/<stage>/         one rosbag2 directory per complete stage (metadata.yaml + .mcap)
    DIR/<stage>.failed/  or .interrupted/: the log of a stage that did not complete

`summary.json` says "running" until the last stage is done, so a run killed hard never looks
complete; its `status` is "complete" only when every stage completed. Every failure inside a
run ends it as a failed run with its reason, never as a crash: a diverging or non-finite state
(`run_stage`), a metric that is not finite, running out of memory, a log or summary that
cannot be written (disk full, permissions lost). Non-finite metrics are written as null.
"""

from __future__ import annotations

import json
import shutil
import statistics
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from fcctl import __version__
from fcctl.config import LoadedExperiment, resolved_yaml
from fcctl.config.models import ExperimentConfig
from fcctl.errors import ConfigError, FcctlError, RunInterrupted, SimulationError
from fcctl.experiment.metrics import json_ready, simulated_time, stage_flags, stage_metrics
from fcctl.experiment.names import CONFIG, SUMMARY
from fcctl.experiment.runner import (
    ProgressCallback,
    StageObserver,
    StageOutcome,
    StopCheck,
    run_stage,
)
from fcctl.files import holding, write_atomic
from fcctl.logs.errors import LogError
from fcctl.spatial import se3_from_config
from fcctl.status import COMPLETE, FAILED, RUNNING

#: `on_progress(stage, simulated_time_s, duration_s)` of `simulate`.
StageProgress = Callable[[str, float, float], None]
#: `observe(stage_config)` of `simulate`: the observer of the stage about to run.
ObserverFactory = Callable[[ExperimentConfig], StageObserver]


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
    observer: StageObserver | None = None,
) -> tuple[StageOutcome, dict[str, Any]]:
    """Run one stage (the config's controller.stage) and compute its metrics (`judge_stage`);
    no files."""
    with np.errstate(all="ignore"):
        outcome = run_stage(
            config, should_stop=should_stop, on_progress=on_progress, observer=observer
        )
    return outcome, judge_stage(outcome, config, _simulation_metrics)


def _simulation_metrics(outcome: StageOutcome, config: ExperimentConfig) -> dict[str, Any]:
    """What a simulated stage adds to its record's metrics: its timing and interface."""
    return {
        "timing": {
            "wall_s": outcome.wall_seconds,
            "controller_cycle_median_us": (  # not np.median: it imports numpy.ma (7 ms)
                1e6 * float(statistics.median(outcome.controller_seconds))
                if len(outcome.controller_seconds)
                else None
            ),
        },
        **outcome_metrics(outcome, config),
    }


def judge_stage(
    outcome: StageOutcome,
    config: ExperimentConfig,
    extra: Callable[[StageOutcome, ExperimentConfig], dict[str, Any]],
) -> dict[str, Any]:
    """A finished stage's metrics, those of its record and `extra`'s, JSON-ready, with flags.

    A value that is not finite is None, and fails a stage that had completed (its state
    overflowed somewhere the loop's checks do not look), as running out of memory or a fault
    while computing them does. numpy's floating-point warnings are silenced: what is not
    finite is found and reported as the stage's failure instead.
    """
    record = outcome.record
    with np.errstate(all="ignore"):
        try:
            metrics = stage_metrics(record, config, object_normal(config))
            metrics.update(extra(outcome, config))
        except Exception as exc:  # MemoryError included: the record stands, its numbers not
            metrics = {"status": record.status, "message": record.message}
            metrics["simulated_time_s"] = end = simulated_time(record, config)
            fail_stage(outcome, metrics, "metrics", _reason(exc), end)
    metrics, non_finite = json_ready(metrics)
    if non_finite and outcome.error is None:
        what = f"not finite: {', '.join(non_finite)}"
        fail_stage(outcome, metrics, "metrics", what, metrics["simulated_time_s"])
    metrics["flags"] = stage_flags(metrics, config)
    return metrics


def _reason(exc: BaseException) -> str:
    if isinstance(exc, MemoryError):
        return "out of memory"
    if isinstance(exc, FcctlError):
        return str(exc)
    return f"{type(exc).__name__}: {exc}"


def fail_stage(
    outcome: StageOutcome, metrics: dict[str, Any], quantity: str, what: str, time: float
) -> SimulationError | RunInterrupted:
    """Mark a stage failed at `time` [s] because of `quantity`: `what` (its record, metrics
    and outcome), unless it had failed or been interrupted already; returns its error."""
    if outcome.error is None:
        error = SimulationError(what, time=time, quantity=quantity)
        outcome.error = error
        outcome.record.status = FAILED
        outcome.record.message = metrics["message"] = str(error)
        metrics["status"] = FAILED
        if "flags" in metrics:  # flags are of completed stages; this one has its reason
            metrics["flags"] = {}
    return outcome.error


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
    write_atomic(path, _json_text(data))


def _json_text(data: dict[str, Any]) -> str:
    return json.dumps(data, indent=2, allow_nan=False) + "\n"


def save_summary(out: Path, summary: dict[str, Any]) -> OSError | None:
    """Write `summary.json` atomically; if that fails (the directory lost its write
    permission, the disk is full), over the old file in place, so that a run that ends does
    not keep saying "running". Returns the error when neither worked."""
    try:
        write_json(out / SUMMARY, summary)
    except OSError:
        try:
            with open(out / SUMMARY, "r+", encoding="utf-8") as stream:
                stream.write(_json_text(summary))
                stream.truncate()
        except OSError as exc:
            return exc
    return None


def summary_head(loaded: LoadedExperiment, stages: Sequence[str]) -> dict[str, Any]:
    """summary.json of a run that has begun: what ran, `running`, no stage yet."""
    config = loaded.config
    return {
        "fcctl_version": __version__,
        "name": config.name,
        "source": loaded.source,
        "config": CONFIG,
        "seed": config.seed,
        "status": RUNNING,
        "planned_stages": list(stages),  # what a run killed hard had still to do
        "stages": {},
    }


def simulate(
    loaded: LoadedExperiment,
    out: Path,
    stages: Sequence[str],
    *,
    should_stop: StopCheck | None = None,
    overwrite: bool = False,
    write_logs: bool = True,
    on_progress: StageProgress | None = None,
    observe: ObserverFactory | None = None,
) -> RunResult:
    """Run the given compensation stages of an experiment into the run directory `out`
    (`run_stages`, each stage simulated by `measure_stage`).

    `on_progress(stage, simulated_s, duration_s)` is called as each stage goes on (see
    `run_stage`); `observe(stage_config)` gives each stage an observer of its record as it
    is recorded (`StageObserver`; `fcctl simulate --live`).

    Raises:
        ConfigError: as `run_stages`.
    """

    def measure(cfg: ExperimentConfig) -> tuple[StageOutcome, dict[str, Any]]:
        stage = cfg.controller.stage
        return measure_stage(
            cfg,
            should_stop=should_stop,
            on_progress=None if on_progress is None else partial(on_progress, stage),
            observer=None if observe is None else observe(cfg),
        )

    return run_stages(loaded, out, stages, measure, overwrite=overwrite, write_logs=write_logs)


def run_stages(
    loaded: LoadedExperiment,
    out: Path,
    stages: Sequence[str],
    measure: Callable[[ExperimentConfig], tuple[StageOutcome, dict[str, Any]]],
    *,
    overwrite: bool = False,
    write_logs: bool = True,
    head: Mapping[str, Any] | None = None,
) -> RunResult:
    """The run directory `out` of the given stages: config.yaml, summary.json (begun with
    `summary_head` and `head`'s entries), and per stage what `measure(stage config)` gives
    (`fcctl simulate`'s simulation, `fcctl drive`'s robot) and its log.

    Stops at the first stage that fails or is interrupted; that stage's log is written under
    a marked name and the summary says how the run ended. A log that cannot be written fails
    its stage (`log` null, `log_error` why), a summary that cannot be written fails the run.
    The summary is saved after each stage: what `measure` put into `head`'s entries by then
    is in it.

    Raises:
        ConfigError: bad output directory, one that cannot be written to before anything ran,
            or a set-up that cannot be built (the directory is removed again if this call
            created it).
    """
    config = loaded.config
    created = prepare_directory(out, overwrite)
    summary = summary_head(loaded, stages)
    summary.update(head or {})
    result = RunResult(out, summary)
    with holding(out):  # while held, another command sees the run is in progress
        try:
            try:
                write_atomic(out / CONFIG, resolved_yaml(config))
                write_json(out / SUMMARY, summary)
            except OSError as exc:
                raise ConfigError.single(
                    str(out), f"cannot write the run directory: {exc}", path="--out"
                ) from None
            for stage in stages:
                cfg = stage_config(config, stage)
                outcome, metrics = measure(cfg)
                metrics["log"] = write_log(outcome, metrics, out, cfg) if write_logs else None
                summary["stages"][stage] = metrics
                result.outcomes[stage] = outcome
                error = outcome.error
                if error is None and (problem := save_summary(out, summary)) is not None:
                    error = _summary_error(summary, problem)  # the stage itself is complete
                if error is not None:
                    result.error = error
                    summary["status"] = outcome.record.status if outcome.error else FAILED
                    summary["error"] = str(error)
                    break
            else:
                summary["status"] = COMPLETE
        except ConfigError:
            if created:
                shutil.rmtree(out, ignore_errors=True)
            raise
        problem = save_summary(out, summary)
        if problem is not None and not _is_summary_error(result.error):
            if result.error is not None:  # say both: why the run failed, and that the file is old
                problem = OSError(f"{problem} (the run failed: {result.error})")
            result.error = _summary_error(summary, problem)
    return result


def write_log(
    outcome: StageOutcome, metrics: dict[str, Any], out: Path, config: ExperimentConfig
) -> str | None:
    """Write the stage's log under its marked name; returns that name, or None when it could
    not be written (full disk, lost permissions, no memory to encode it): the stage then
    fails for that reason, if it had not failed already, and `log_error` says why."""
    from fcctl.experiment.scene import stage_scene
    from fcctl.logs import write_stage

    record = outcome.record
    name = log_name(config.controller.stage, record.status)
    try:
        scene = stage_scene(config, record)  # the URDF and the transforms, for a 3D view
        write_stage(
            record, out, name, plant_decimation=config.logging.plant_decimation, scene=scene
        )
    except (LogError, MemoryError) as exc:
        metrics["log_error"] = reason = _reason(exc)
        fail_stage(outcome, metrics, f"log {name}", reason, metrics["simulated_time_s"])
        return None
    return name


def _is_summary_error(error: SimulationError | RunInterrupted | None) -> bool:
    return isinstance(error, SimulationError) and error.quantity == SUMMARY


def _summary_error(summary: dict[str, Any], problem: OSError) -> SimulationError:
    """The run's failure when its summary.json cannot be written: it says `running` still,
    or what it said after the last stage it could be written for."""
    stages = [m for m in summary["stages"].values() if isinstance(m, dict)]
    end = float(stages[-1].get("simulated_time_s", 0.0)) if stages else 0.0
    return SimulationError(
        f"cannot be written, the file on disk is out of date: {problem}",
        time=end,
        quantity=SUMMARY,
    )
