"""The sweep directory: one record per finished run, and the tables rebuilt from them.

    DIR/sweep.yaml          the resolved spec; marks a sweep directory (`fcctl plot` looks for it)
    DIR/base.yaml           the resolved base experiment (every default written out)
    DIR/points/<id>.json    one record per finished run (complete or failed), written atomically
    DIR/runs/<id>/          with `keep: runs`: that run's directory (`fcctl simulate` layout)
    DIR/results.csv         one row per run: index, run_id, swept values, seed, stage, status,
    DIR/results.parquet     error, metrics, wall_s, worker; rebuilt from points/
    DIR/summary.json        counts: runs, complete, failed, pending
    DIR/figures/            `fcctl plot DIR` (`plot_sweep`): each metric against the axes

A record is written to a temporary file, flushed to disk and renamed over its final name, so a
sweep killed at any moment leaves only whole records; the runs in flight are simply not there.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from fcctl.files import replacing, write_atomic

SPEC_FILE = "sweep.yaml"
BASE_FILE = "base.yaml"
POINTS_DIR = "points"
RUNS_DIR = "runs"
CSV_FILE = "results.csv"
PARQUET_FILE = "results.parquet"
SUMMARY_FILE = "summary.json"
FIGURES_DIR = "figures"


def is_sweep_directory(directory: Path) -> bool:
    """True if `directory` holds a sweep (its `sweep.yaml`)."""
    return (directory / SPEC_FILE).is_file()


def write_record(directory: Path, record: dict[str, Any]) -> Path:
    """Record one finished run as `points/<run_id>.json`."""
    path = directory / POINTS_DIR / f"{record['run_id']}.json"
    write_atomic(path, json.dumps(record, indent=1, allow_nan=False) + "\n")
    return path


def read_records(directory: Path) -> dict[str, dict[str, Any]]:
    """Every whole record under `points/`, by run id (temporary files are ignored)."""
    records: dict[str, dict[str, Any]] = {}
    folder = directory / POINTS_DIR
    if not folder.is_dir():
        return records
    for path in sorted(folder.glob("*.json")):
        try:
            record = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue  # not a whole record (cannot happen with write_atomic): run it again
        if isinstance(record, dict) and record.get("run_id") == path.stem:
            records[path.stem] = record
    return records


def table_columns(axis_paths: Sequence[str], metrics: Sequence[str]) -> list[str]:
    """Column names of the results table, in order."""
    return [
        "index",
        "run_id",
        *axis_paths,
        "seed",
        "stage",
        "status",
        "error",
        *metrics,
        "wall_s",
        "worker",
    ]


def table_rows(
    records: Iterable[dict[str, Any]], axis_paths: Sequence[str], metrics: Sequence[str]
) -> list[dict[str, Any]]:
    """Flat rows, ordered by run index: one per recorded run."""
    rows = []
    for record in sorted(records, key=lambda r: int(r["index"])):
        row: dict[str, Any] = {"index": record["index"], "run_id": record["run_id"]}
        for path in axis_paths:
            row[path] = record["values"].get(path)
        row.update(
            seed=record["seed"],
            stage=record["stage"],
            status=record["status"],
            error=record.get("error"),
        )
        for name in metrics:
            row[name] = record["metrics"].get(name)
        row.update(wall_s=record.get("wall_s"), worker=record.get("worker"))
        rows.append(row)
    return rows


def results_table(
    records: Iterable[dict[str, Any]],
    axis_paths: Sequence[str],
    metrics: Sequence[str],
    keep_runs: bool,
) -> tuple[list[str], list[dict[str, Any]]]:
    """The results table of a sweep's records: its columns and one row per run, by index
    (with `run_dir` when the sweep keeps its runs' directories)."""
    records = sorted(records, key=lambda r: int(r["index"]))
    columns = table_columns(axis_paths, metrics)
    rows = table_rows(records, axis_paths, metrics)
    if keep_runs:
        columns.append("run_dir")
    for row, record in zip(rows, records, strict=True):
        row["run_dir"] = record.get("run_dir")
    return columns, rows


def _csv_cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)  # round-trips exactly
    if isinstance(value, list | dict):
        return json.dumps(value)
    return str(value)


def write_csv(path: Path, columns: Sequence[str], rows: Sequence[dict[str, Any]]) -> None:
    with replacing(path) as tmp, open(tmp, "w", encoding="utf-8", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_csv_cell(row[c]) for c in columns])


def write_parquet(path: Path, columns: Sequence[str], rows: Sequence[dict[str, Any]]) -> None:
    """Typed columns: integers as int64, numbers as float64, lists as JSON text; None is null."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    text_columns = {"run_id", "stage", "status", "error", "worker"}
    arrays = {}
    for name in columns:
        values = [row[name] for row in rows]
        present = [v for v in values if v is not None]
        if name in text_columns or (present and all(isinstance(v, str) for v in present)):
            arrays[name] = pa.array(values, type=pa.string())
        elif present and all(isinstance(v, int) and not isinstance(v, bool) for v in present):
            arrays[name] = pa.array(values, type=pa.int64())
        elif all(isinstance(v, int | float) for v in present):  # numbers, or nothing measured
            arrays[name] = pa.array(
                [None if v is None else float(v) for v in values], type=pa.float64()
            )
        else:  # list-valued axes (a whole tcp_offset), mixed values
            arrays[name] = pa.array(
                [None if v is None else json.dumps(v) for v in values], type=pa.string()
            )
    with replacing(path) as tmp:
        pq.write_table(pa.table(arrays), tmp)


def plot_sweep(directory: Path) -> list[Path]:
    """Draw the figures of a sweep directory into DIR/figures/ (`fcctl.plots.sweep`).

    Returns:
        The PNG and PDF paths written.

    Raises:
        PlotError: not a sweep directory, no run recorded, or not one or two swept axes.
    """
    from fcctl.plots.sweep import PlotError, write_sweep_figures
    from fcctl.sweeps.points import read_resolved

    directory = Path(directory)
    spec_file = directory / SPEC_FILE
    if not spec_file.is_file():
        raise PlotError(f"{directory}: not a sweep directory (no {SPEC_FILE})")
    records = list(read_records(directory).values())
    if not records:
        raise PlotError(f"{directory}: no run recorded yet")
    return write_sweep_figures(read_resolved(spec_file), records, directory / FIGURES_DIR)
