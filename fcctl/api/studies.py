"""Sensor designs, sweeps and comparisons for the Python API.

Each runs through the code of its command (`fcctl design-sensor`, `fcctl sweep`, `fcctl
compare`), writes the same directory and returns what it found as an object: the design with
its table and figure; the table of a sweep or comparison as rows (a list of dicts, one per
run) with `to_pandas()`. A spec is a file (or a shipped name), a spec object or a mapping
of plain data, validated as a file is; problems in one built in Python are located at
`spec` (no file, no line).
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fcctl.api.configs import Overrides, override_texts
from fcctl.api.tables import require_pandas
from fcctl.errors import ConfigError, RunInterrupted

if TYPE_CHECKING:
    import pandas
    from matplotlib.figure import Figure

    from fcctl.comparisons import CompareSpec
    from fcctl.schema import YamlDocument
    from fcctl.sensor_design import SensorDesign, SensorDesignSpec
    from fcctl.sweeps import SweepProgress, SweepSpec

#: How a spec built in Python is named in messages.
SPEC_OBJECT = "spec"


def _document(spec: Any, kinds: tuple[type, ...], what: str) -> YamlDocument | Path:
    """A spec as the loaders take it: a file's path, or a document built from the data of a
    spec object or mapping."""
    from pydantic import BaseModel

    from fcctl.schema import YamlDocument, yaml_data

    if isinstance(spec, str | os.PathLike):
        return Path(spec)
    if isinstance(spec, (*kinds, BaseModel, Mapping)):
        if isinstance(spec, BaseModel) and not isinstance(spec, kinds):
            raise TypeError(f"expected a {what} spec, not a {type(spec).__name__}")
        return YamlDocument(SPEC_OBJECT, yaml_data(spec))
    raise TypeError(
        f"spec must be a {what} spec file or shipped name, a spec object or a mapping, "
        f"not {type(spec).__name__}"
    )


# -- sensor design ---------------------------------------------------------------------------


@dataclass(frozen=True)
class SensorDesignResult:
    """A computed large compliant sensor (paper §5) and where it was written.

    Attributes:
        design: the design (`fcctl.sensor_design.SensorDesign`): stiffness and compliance
            matrices, range, springs, load cases; sensor frame, SI.
        table: its summary as `fcctl design-sensor` prints it.
        directory: where it was written, or None.
        sensor_file: `sensor.yaml` (use it as `sensor: {design: ...}` in an experiment),
            or None.
        layout_file: `layout.png`, or None.
    """

    design: SensorDesign
    table: str
    directory: Path | None = None
    sensor_file: Path | None = None
    layout_file: Path | None = None

    def figure(self) -> Figure:
        """The layout figure (cross-section as Fig. 7, stiffness and range per axis)."""
        from fcctl.plots.sensor import layout_figure

        return layout_figure(self.design)


def design_sensor(
    spec: str | os.PathLike[str] | SensorDesignSpec | Mapping[str, Any],
    out: str | os.PathLike[str] | None = None,
) -> SensorDesignResult:
    """Design a large compliant sensor from measurement units and springs (paper §5).

    Args:
        spec: a design spec file or shipped name ("sensors/large_scale_2x3"), a
            `SensorDesignSpec`, or a mapping of its data.
        out: a directory to write `sensor.yaml` and `layout.png` into, as `fcctl
            design-sensor --out` does; None writes nothing.

    Raises:
        ConfigError: a bad spec or an infeasible design, located; a directory that cannot be
            written.
    """
    from fcctl.plots.sensor import write_layout_figure
    from fcctl.schema import read_yaml
    from fcctl.sensor_design import SensorDesignSpec
    from fcctl.sensor_design.files import design_from_document, write_design
    from fcctl.sensor_design.report import design_table

    given = _document(spec, (SensorDesignSpec,), "sensor design")
    doc = read_yaml(given) if isinstance(given, Path) else given
    design = design_from_document(doc)
    if out is None:
        return SensorDesignResult(design, design_table(design))
    source = str(Path(doc.source).resolve()) if isinstance(given, Path) else "a Python object"
    written = write_design(design, Path(out), source)
    layout = write_layout_figure(design, Path(out))
    return SensorDesignResult(design, written.table, Path(out), written.sensor_file, layout)


# -- sweeps ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class SweepResults:
    """A sweep directory's results: one row per recorded run.

    Attributes:
        name: the sweep's name.
        directory: the sweep directory.
        status: complete (every run recorded, failed ones included), interrupted (runs
            pending after a signal or a lost scheduler or worker) or incomplete (running).
        total, complete, failed, pending: counts of runs.
        columns: the table's columns, as in `results.csv`: index, run_id, the swept paths,
            seed, stage, status, error, the metrics, wall_s, worker (run_dir with keep: runs).
        rows: one dict per recorded run, by index.
        stopped_by: the signal that stopped `sweep`, if one did.
    """

    name: str
    directory: Path
    status: str
    total: int
    complete: int
    failed: int
    pending: int
    columns: list[str]
    rows: list[dict[str, Any]] = field(repr=False)
    stopped_by: str | None = None

    def to_pandas(self) -> pandas.DataFrame:
        """The table as a DataFrame, one row per run (`columns`).

        Raises:
            ModuleNotFoundError: pandas is not installed.
        """
        pd = require_pandas()
        return pd.DataFrame(self.rows, columns=self.columns)

    def save_figures(self) -> list[Path]:
        """Write the sweep's figures into DIR/figures/, as `fcctl plot DIR` does."""
        from fcctl.sweeps import plot_sweep

        return plot_sweep(self.directory)


def sweep(
    spec: str | os.PathLike[str] | SweepSpec | Mapping[str, Any],
    out: str | os.PathLike[str],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    overrides: Overrides = None,
    retry_failed: bool = False,
    overwrite: bool = False,
    check: bool = True,
    on_progress: Callable[[SweepProgress], None] | None = None,
) -> SweepResults:
    """Run a parameter sweep into its directory, as `fcctl sweep` does; resumable.

    Every run's config is validated before anything runs. Running the same sweep into the
    same directory again does only the runs not yet recorded.

    Args:
        spec: a sweep spec file or shipped name ("sweeps/drift_vs_friction"), a `SweepSpec`
            or a mapping of its data (its `base` relative to the current directory).
        out: the sweep directory.
        workers: local worker processes (default: every core); 1 runs in this process.
        scheduler: the address of a Dask scheduler to run on instead, tcp://HOST:PORT.
        overrides: dotted path → value for the base experiment of every run.
        retry_failed: run the runs recorded as failed again.
        overwrite: empty `out` first if it holds something else.
        check: raise `RunInterrupted` when Ctrl-C stopped the sweep, `InfrastructureLost`
            when its Dask scheduler or workers were lost (failed runs are rows).
        on_progress: called after each recorded run.

    Raises:
        ConfigError: a bad spec, override or directory, located.
        RunInterrupted: stopped before every run was recorded (with `check`); its `run`
            holds the results so far.
        InfrastructureLost: the same, for a lost scheduler or worker.
        SchedulerUnreachable: no Dask scheduler answers at `scheduler`.
    """
    from fcctl.experiment.interrupt import stop_on_signals
    from fcctl.sweeps import (
        DaskExecutor,
        Executor,
        InProcessExecutor,
        LocalExecutor,
        SweepSpec,
        load_sweep,
    )
    from fcctl.sweeps import run_sweep as run

    if workers is not None and scheduler is not None:
        raise ConfigError.single(
            "sweep", "give either workers (local processes) or scheduler (Dask), not both"
        )
    texts, names = override_texts(overrides)
    try:
        loaded = load_sweep(_document(spec, (SweepSpec,), "sweep"), texts)
    except ConfigError as exc:
        raise exc.moved(names) from None
    executor: Executor = (
        DaskExecutor(scheduler)
        if scheduler is not None
        else InProcessExecutor()
        if workers == 1
        else LocalExecutor(workers)
    )
    with stop_on_signals() as flag:
        result = run(
            loaded,
            Path(out),
            executor=executor,
            should_stop=flag,
            on_progress=on_progress,
            overwrite=overwrite,
            retry_failed=retry_failed,
        )
    results = _sweep_results(Path(out), result.stopped_by)
    if check:
        _raise_interrupted(result.stopped_by, result.lost, results)
    return results


def _raise_interrupted(stopped_by: str | None, lost: str | None, results: object) -> None:
    """Raise `RunInterrupted` (a signal) or `InfrastructureLost` (a lost scheduler or worker)
    for a study that left runs pending, with the results so far as its `run`."""
    from fcctl.sweeps import InfrastructureLost

    error: RunInterrupted | InfrastructureLost
    if stopped_by is not None:
        error = RunInterrupted(stopped_by)
    elif lost is not None:
        error = InfrastructureLost(lost)
    else:
        return
    error.run = results
    raise error


def load_sweep_results(directory: str | os.PathLike[str]) -> SweepResults:
    """The results of a sweep directory (`fcctl sweep`, `sweep`), finished or not.

    Raises:
        ConfigError: not a sweep directory.
    """
    return _sweep_results(Path(directory), None)


def _sweep_results(directory: Path, stopped_by: str | None) -> SweepResults:
    from fcctl.sweeps.points import read_resolved
    from fcctl.sweeps.results import SPEC_FILE, SUMMARY_FILE, read_records, results_table

    if not (directory / SPEC_FILE).is_file():
        raise ConfigError.single(str(directory), f"not a sweep directory (no {SPEC_FILE})")
    resolved = read_resolved(directory / SPEC_FILE)
    summary = _read_json(directory / SUMMARY_FILE)
    axes = [str(axis["path"]) for axis in resolved.get("axes") or ()]
    columns, rows = results_table(
        read_records(directory).values(),
        axes,
        list(resolved.get("metrics") or ()),
        resolved.get("keep") == "runs",
    )
    return SweepResults(
        name=str(summary.get("name", resolved.get("name", ""))),
        directory=directory,
        status=str(summary.get("status", "incomplete")),
        total=int(summary.get("runs", len(rows))),
        complete=int(summary.get("complete", 0)),
        failed=int(summary.get("failed", 0)),
        pending=int(summary.get("pending", 0)),
        columns=columns,
        rows=[{c: row.get(c) for c in columns} for row in rows],
        stopped_by=stopped_by,
    )


def _read_json(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ConfigError.single(str(path), f"cannot read: {exc}") from None
    if not isinstance(data, dict):
        raise ConfigError.single(str(path), "expected a JSON object")
    return data


# -- comparisons -----------------------------------------------------------------------------


@dataclass(frozen=True)
class ComparisonResults:
    """A comparison directory's results: its table and contrasts (`summary.json`).

    Attributes:
        name: the comparison's name.
        directory: the comparison directory.
        status: complete, failed (a run failed) or interrupted.
        columns: the table's columns: variant, the axis path (if any), status, the metrics.
        rows: one dict per run, variant-major.
        contrasts: per contrast, which variant is better on each metric at each axis value.
        summary: the whole `summary.json`.
    """

    name: str
    directory: Path
    status: str
    columns: list[str]
    rows: list[dict[str, Any]] = field(repr=False)
    contrasts: list[dict[str, Any]] = field(repr=False)
    summary: dict[str, Any] = field(repr=False)

    def to_pandas(self) -> pandas.DataFrame:
        """The table as a DataFrame, one row per run (`columns`).

        Raises:
            ModuleNotFoundError: pandas is not installed.
        """
        pd = require_pandas()
        return pd.DataFrame(self.rows, columns=self.columns)

    def table_text(self) -> str:
        """The table as `fcctl compare` prints it (the axis in its display unit)."""
        from fcctl.comparisons import table_text

        return table_text(self.summary)

    def save_figures(self) -> list[Path]:
        """Write the comparison's figures into its directory, as `fcctl plot DIR` does."""
        from fcctl.comparisons import plot_comparison

        return plot_comparison(self.directory)


def compare(
    spec: str | os.PathLike[str] | CompareSpec | Mapping[str, Any],
    out: str | os.PathLike[str],
    *,
    workers: int | None = None,
    overrides: Overrides = None,
    overwrite: bool = False,
    check: bool = True,
) -> ComparisonResults:
    """Compare variants of an experiment over one axis, as `fcctl compare` does.

    Args:
        spec: a comparison spec file or shipped name ("comparisons/interface_period"), a
            `CompareSpec` or a mapping of its data (file names relative to the current
            directory).
        out: the comparison directory.
        workers: local worker processes (default: every core); 1 runs in this process.
        overrides: dotted path → value for every run, applied last.
        overwrite: replace the contents of an existing `out`.
        check: raise `RunInterrupted` when Ctrl-C stopped the comparison, `InfrastructureLost`
            when a worker process was lost (a failed run is a row with status failed, and
            the comparison's status says failed).

    Raises:
        ConfigError: a bad spec, override or directory, located.
        RunInterrupted: stopped before every run ended (with `check`); its `run` holds the
            results so far.
        InfrastructureLost: the same, for a lost worker process.
    """
    from fcctl.comparisons import CompareSpec, load_comparison
    from fcctl.comparisons import run_comparison as run
    from fcctl.experiment.interrupt import stop_on_signals

    texts, names = override_texts(overrides)
    try:
        loaded = load_comparison(_document(spec, (CompareSpec,), "comparison"), tuple(texts))
    except ConfigError as exc:
        raise exc.moved(names) from None
    with stop_on_signals() as flag:
        result = run(loaded, Path(out), workers=workers, should_stop=flag, overwrite=overwrite)
    results = load_comparison_results(out)
    if check:
        _raise_interrupted(result.stopped_by, result.lost, results)
    return results


def load_comparison_results(directory: str | os.PathLike[str]) -> ComparisonResults:
    """The results of a comparison directory (`fcctl compare`, `compare`).

    Raises:
        ConfigError: not a finished comparison directory.
    """
    from fcctl.comparisons.run import SPEC_FILE, SUMMARY_FILE

    path = Path(directory)
    if not (path / SPEC_FILE).is_file():
        raise ConfigError.single(str(path), f"not a comparison directory (no {SPEC_FILE})")
    summary = _read_json(path / SUMMARY_FILE)
    table = summary.get("table") or {}
    columns = list(table.get("columns") or ())
    rows = [dict(zip(columns, row, strict=True)) for row in table.get("rows") or ()]
    return ComparisonResults(
        name=str(summary.get("name", "")),
        directory=path,
        status=str(summary.get("status", "")),
        columns=columns,
        rows=rows,
        contrasts=list(summary.get("contrasts") or ()),
        summary=summary,
    )
