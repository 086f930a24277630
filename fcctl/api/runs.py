"""Runs for the Python API: `simulate` an experiment in memory or into a run directory, and
`load_run` a run directory back into the same `Run`.

A `Run` holds the config, the status and, per stage, a `StageRun`: its metrics (as in
`summary.json`), its signals (named arrays with their time, `fcctl.api.tables`) and the
paper-style figures, built by the code `fcctl plot` uses.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterator, Mapping
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fcctl.api.configs import ConfigLike, Overrides, StageLike, load_stages
from fcctl.api.tables import Series, Signals, require_pandas
from fcctl.errors import ConfigError, RunInterrupted, SimulationError
from fcctl.status import COMPLETE

if TYPE_CHECKING:
    import pandas
    from matplotlib.figure import Figure

    from fcctl.config import ExperimentConfig, LoadedExperiment
    from fcctl.signals import StageRecord


class StageRun:
    """One stage of a run: its metrics, and its record and signals (read from its log on
    first use for a run loaded from a directory).

    Attributes:
        stage: the compensation stage, none, 4.2, 4.3 or 4.4 (paper §4.2-§4.4).
        status: complete, failed or interrupted.
        message: why the stage did not complete ("" when it did).
        metrics: its metrics, as in `summary.json` (docs/design.md §5).
        log: its rosbag2 directory, or None for a stage run in memory.
    """

    def __init__(
        self,
        stage: str,
        status: str,
        metrics: dict[str, Any],
        *,
        message: str = "",
        log: Path | None = None,
        record: StageRecord | Callable[[], StageRecord],
        plant_decimation: int = 1,
    ) -> None:
        self.stage = stage
        self.status = status
        self.message = message
        self.metrics = metrics
        self.log = log
        self._record = record
        self._decimation = plant_decimation  # of `signals` from a record in memory
        self._signals: Signals | None = None

    def __repr__(self) -> str:
        where = f", log={str(self.log)!r}" if self.log is not None else ""
        return f"StageRun(stage={self.stage!r}, status={self.status!r}{where})"

    @property
    def record(self) -> StageRecord:
        """Every recorded array of the stage (`fcctl.signals.StageRecord`). For a run in
        memory, all of them at full rate; for a loaded run, as read from its log (the true
        sensor deflection, not logged, is NaN)."""
        if callable(self._record):
            self._record = self._record()
        return self._record

    @property
    def signals(self) -> Signals:
        """The logged signals of the stage by name, each with its time."""
        if self._signals is None:
            self._signals = Signals(self.record, self._decimation)
        return self._signals

    def signal(self, name: str) -> Series:
        """One signal, e.g. ``run["4.4"].signal("desired_pose")``.

        Raises:
            KeyError: no such signal in this stage (the message lists those it has).
        """
        return self.signals[name]

    def to_pandas(self, rate: str = "controller") -> pandas.DataFrame:
        """The stage's signals of one rate as a DataFrame indexed by time [s]
        (`Signals.to_pandas`).

        Raises:
            ModuleNotFoundError: pandas is not installed.
        """
        return self.signals.to_pandas(rate)


class Run:
    """A simulated experiment: its config, its status, and one `StageRun` per stage.

    ``run["4.4"]`` is a stage, ``run.metrics["4.4"]`` its metrics; iterating gives the stage
    names, as a mapping does.

    Attributes:
        config: the experiment config, validated and resolved.
        status: complete (every stage completed), failed or interrupted (a stage did not;
            the run stopped there), or running (a run directory whose run was killed hard).
        error: why the run did not complete, None when it did.
        directory: the run directory, or None for a run in memory.
        source: the config file (or "config" for a config object).
        stages: stage → `StageRun`, in the order they ran.
    """

    def __init__(
        self,
        config: ExperimentConfig,
        status: str,
        stages: Mapping[str, StageRun],
        *,
        error: str | None = None,
        directory: Path | None = None,
        source: str = "",
    ) -> None:
        self.config = config
        self.status = status
        self.error = error
        self.directory = directory
        self.source = source
        self.stages = dict(stages)

    def __repr__(self) -> str:
        where = f", directory={str(self.directory)!r}" if self.directory is not None else ""
        return (
            f"Run({self.config.name!r}, status={self.status!r}, stages={list(self.stages)}{where})"
        )

    def __getitem__(self, stage: str) -> StageRun:
        try:
            return self.stages[stage]
        except KeyError:
            raise KeyError(f"no stage {stage!r} in this run; it has {list(self.stages)}") from None

    def __contains__(self, stage: object) -> bool:
        return stage in self.stages

    def __iter__(self) -> Iterator[str]:
        """The stage names, in the order they ran (as a mapping of stages iterates)."""
        return iter(self.stages)

    def __len__(self) -> int:
        return len(self.stages)

    @property
    def metrics(self) -> dict[str, dict[str, Any]]:
        """Stage → its metrics, as `summary.json` lists them under `stages`."""
        return {stage: run.metrics for stage, run in self.stages.items()}

    def to_pandas(self, rate: str = "controller") -> pandas.DataFrame:
        """Every stage's signals of one rate in one DataFrame, indexed by (stage, time [s]).

        Raises:
            ModuleNotFoundError: pandas is not installed.
        """
        pd = require_pandas()
        return pd.concat(
            {s: run.to_pandas(rate) for s, run in self.stages.items()}, names=["stage"]
        )

    def figures(self) -> dict[str, Figure]:
        """The figures `fcctl plot` draws of this run, by file stem (``fig09_x``,
        ``fig10_beta``, ``fig09_10_delta_force`` for the paper's point-surface experiment, and
        those of the §2 features it used), as matplotlib Figures that are not shown.

        Raises:
            ConfigError: a stage's log cannot be read (a loaded run).
        """
        from fcctl.plots import run_figures
        from fcctl.plots.run import RunLogs, StageLog

        stages = [
            StageLog.from_record(
                run.record,
                stage=stage,
                status=run.status,
                path=run.log,
                simulated_time=_finite(run.metrics.get("simulated_time_s")),
            )
            for stage, run in self.stages.items()
        ]
        logs = RunLogs.from_records(
            self.config.name, self.config.controller.desired_wrench, stages, self.directory
        )
        return dict(run_figures(logs))

    def save_figures(self, directory: str | os.PathLike[str] | None = None) -> list[Path]:
        """Write `figures()` as PNG and PDF, as `fcctl plot` does; returns the files.

        Args:
            directory: where; default the run directory.

        Raises:
            ValueError: a run in memory and no directory given.
            ConfigError: a file cannot be written.
        """
        from fcctl.plots import save_figure

        if directory is None:
            if self.directory is None:
                raise ValueError("a run in memory has no directory: give one")
            directory = self.directory
        target = Path(directory)
        target.mkdir(parents=True, exist_ok=True)
        written: list[Path] = []
        for stem, figure in self.figures().items():
            written += save_figure(figure, target / stem)
        return written


def _finite(value: Any) -> float | None:
    if isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    return None


def _json(data: dict[str, Any]) -> dict[str, Any]:
    """Metrics as `summary.json` holds them (lists for tuples, plain numbers), so that a run
    in memory and one read back compare equal."""
    loaded: dict[str, Any] = json.loads(json.dumps(data, allow_nan=False))
    return loaded


def simulate(
    config: ConfigLike = None,
    *,
    stage: StageLike = None,
    overrides: Overrides = None,
    out: str | os.PathLike[str] | None = None,
    overwrite: bool = False,
    check: bool = True,
    on_progress: Callable[[str, float, float], None] | None = None,
) -> Run:
    """Simulate an experiment: the closed loop of controller and simulated world, per stage.

    Args:
        config: a shipped config by name ("paper/point_surface"), a YAML file, an
            `ExperimentConfig`, or None for the paper's point-surface experiment (Fig. 9/10).
        stage: a compensation stage ("none", "4.2", "4.3", "4.4"; paper §4.2-§4.4), a list of
            them, "all" for the four, or None for the config's `controller.stage`.
        overrides: dotted path → value, e.g. ``{"task.duration": 3.0}`` (`load_config`).
        out: a run directory to write, as `fcctl simulate --out` does (config.yaml,
            summary.json, one MCAP log per stage); None runs in memory and writes nothing.
        overwrite: replace the contents of an existing `out`.
        check: raise when a stage fails or is interrupted (the default); with False, return
            the run with its status and error instead.
        on_progress: `on_progress(stage, simulated_time_s, duration_s)`, called every few
            interface cycles of each stage and at its end (for a progress bar).

    Returns:
        The run. Its stages stop at the first that failed or was interrupted.

    Raises:
        ConfigError: a bad config, override, stage or directory, located; nothing ran.
        SimulationError: a stage failed (with `check`): it diverged or turned non-finite, ran
            out of memory, or its log could not be written; its `run` attribute holds the run
            up to then, the failed stage's record included.
        RunInterrupted: Ctrl-C or SIGTERM stopped the run (with `check`); its `run` likewise.
    """
    from fcctl.experiment.interrupt import stop_on_signals

    loaded, stages = load_stages(config, overrides, stage)
    with stop_on_signals() as flag:
        if out is None:
            run, error = _in_memory(loaded.config, stages, loaded.source, flag, on_progress)
        else:
            run, error = _into_directory(loaded, stages, Path(out), flag, overwrite, on_progress)
    if error is not None and check:
        error.run = run
        raise error
    return run


def _in_memory(
    config: ExperimentConfig,
    stages: list[str],
    source: str,
    should_stop: Callable[[], str | None],
    on_progress: Callable[[str, float, float], None] | None,
) -> tuple[Run, SimulationError | RunInterrupted | None]:
    """The stages of `run_dir.simulate` without its files."""
    from fcctl.experiment.run_dir import measure_stage, stage_config

    done: dict[str, StageRun] = {}
    error: SimulationError | RunInterrupted | None = None
    for name in stages:
        outcome, metrics = measure_stage(
            stage_config(config, name),
            should_stop=should_stop,
            on_progress=None if on_progress is None else partial(on_progress, name),
        )
        metrics["log"] = None
        record = outcome.record
        done[name] = StageRun(
            name,
            record.status,
            _json(metrics),
            message=record.message,
            record=record,
            plant_decimation=config.logging.plant_decimation,
        )
        if outcome.error is not None:
            error = outcome.error
            break
    status = COMPLETE if error is None else done[name].status  # the stage that stopped it
    run = Run(config, status, done, error=None if error is None else str(error), source=source)
    return run, error


def _into_directory(
    loaded: LoadedExperiment,
    stages: list[str],
    out: Path,
    should_stop: Callable[[], str | None],
    overwrite: bool,
    on_progress: Callable[[str, float, float], None] | None,
) -> tuple[Run, SimulationError | RunInterrupted | None]:
    from fcctl.experiment.run_dir import simulate as run_into

    result = run_into(
        loaded,
        out,
        stages,
        should_stop=should_stop,
        overwrite=overwrite,
        on_progress=on_progress,
    )
    summary = result.summary
    logs = {name: summary["stages"][name]["log"] for name in result.outcomes}
    done = {
        name: StageRun(
            name,
            outcome.record.status,
            _json(summary["stages"][name]),
            message=outcome.record.message,
            log=None if logs[name] is None else out / logs[name],  # None: it could not be written
            record=outcome.record,
            plant_decimation=loaded.config.logging.plant_decimation,
        )
        for name, outcome in result.outcomes.items()
    }
    run = Run(
        loaded.config,
        summary["status"],
        done,
        error=summary.get("error"),
        directory=out,
        source=loaded.source,
    )
    return run, result.error


def load_run(directory: str | os.PathLike[str]) -> Run:
    """A run directory written by `fcctl simulate` (or `fcctl.simulate(out=...)`), read back.

    The summary and config are read at once, each stage's log on first use of its record or
    signals. A run that did not complete keeps its status: failed, interrupted, or running
    (killed hard before it could say).

    Raises:
        ConfigError: not a run directory, or an unreadable summary or config (the message
            names the file); a stage's log that cannot be read, when it is used.
    """
    from fcctl.config import ExperimentConfig
    from fcctl.experiment.run_dir import CONFIG
    from fcctl.plots.run import read_stage_log, read_summary, stage_log_directory
    from fcctl.schema import read_yaml, validate

    path = Path(directory)
    if not path.is_dir():
        raise ConfigError.single(str(path), "no such run directory")
    summary = read_summary(path)
    config = validate(read_yaml(path / CONFIG), ExperimentConfig)  # resolved when written
    listed = summary.get("stages")
    if not isinstance(listed, dict):
        raise ConfigError.single(str(path / "summary.json"), "lists no stages")
    stages: dict[str, StageRun] = {}
    for name, entry in listed.items():
        metrics = entry if isinstance(entry, dict) else {}
        try:
            log: Path | None
            log, marked = stage_log_directory(path, name, metrics)
            record = _reader(read_stage_log, log)
        except ConfigError as exc:  # no log: the summary still holds the metrics
            log, marked, record = None, str(metrics.get("status")), _raiser(exc)
        stages[name] = StageRun(
            name,
            str(metrics.get("status", marked)),
            metrics,
            message=str(metrics.get("message") or ""),
            log=log,
            record=record,
        )
    return Run(
        config,
        str(summary.get("status")),
        stages,
        error=summary.get("error"),
        directory=path,
        source=str(summary.get("source", "")),
    )


def _reader(read: Callable[[Path], StageRecord], log: Path) -> Callable[[], StageRecord]:
    return lambda: read(log)


def _raiser(error: ConfigError) -> Callable[[], StageRecord]:
    def fail() -> StageRecord:
        raise error

    return fail
