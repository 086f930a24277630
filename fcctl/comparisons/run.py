"""Load a comparison, run every variant at every axis value, write the table and contrasts.

    DIR/compare.yaml     the resolved spec (marks a comparison directory for `fcctl plot`)
    DIR/summary.json     status, the table of the metrics, each run's metrics, the contrasts
    DIR/results.csv      the table
    DIR/runs/<run>/      keep: runs: each run's directory (`fcctl simulate` layout, logs)
    DIR/<name>_*.png     figures (`fcctl plot DIR`, or `fcctl compare --plot`)

Every run's config is built and validated before anything runs: a bad override or axis value
is a located `ConfigError` (exit 2), never a failed run. Runs execute on local worker
processes (`fcctl.sweeps.executors`), so the same spec gives the same numbers however many
workers there are.
"""

from __future__ import annotations

import json
import math
import shutil
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ruamel.yaml import YAMLError

from fcctl.comparisons.spec import CompareSpec
from fcctl.config import load_experiment
from fcctl.config.models import ExperimentConfig
from fcctl.errors import ConfigError, Problem
from fcctl.files import slug, write_atomic
from fcctl.schema.loader import YamlDocument, dump_yaml, read_yaml, validate
from fcctl.status import COMPLETE, FAILED, INTERRUPTED, PENDING
from fcctl.sweeps.points import (
    config_file,
    flow,
    located_overrides,
    metric_problems,
    plain,
    read_resolved,
    run_id,
)
from fcctl.sweeps.results import write_csv
from fcctl.sweeps.worker import RunOutcome, RunTask, StopCheck

SPEC_FILE = "compare.yaml"
SUMMARY_FILE = "summary.json"
CSV_FILE = "results.csv"
RUNS_DIR = "runs"

#: Two values within this share of the larger magnitude are a tie in a contrast.
TIE = 0.05


@dataclass(frozen=True)
class CompareRun:
    """One variant at one axis value, with its validated config."""

    index: int
    run_id: str
    variant: str
    value: Any  # the axis value, or None without an axis
    slug: str  # the run's directory name under runs/
    config: ExperimentConfig


@dataclass(frozen=True)
class Comparison:
    """A loaded comparison: the spec and every run, variant-major."""

    spec: CompareSpec
    source: str
    runs: tuple[CompareRun, ...]
    resolved: dict[str, Any]

    def resolved_yaml(self) -> str:
        return dump_yaml(self.resolved)


def load_comparison(path: str | Path | YamlDocument, overrides: tuple[str, ...] = ()) -> Comparison:
    """Load a comparison spec and build and validate the config of every run.

    Args:
        path: the spec (YAML), or one parsed or built as a document already (its file names
            relative to the document's directory).
        overrides: `path=value` for every run (the CLI's `--set`), applied last.

    Raises:
        ConfigError: every problem located, `file:line:col: path: message`.
    """
    doc = path if isinstance(path, YamlDocument) else read_yaml(path)
    spec = validate(doc, CompareSpec)
    problems = metric_problems(doc, spec.metrics, ("metrics",))
    problems += metric_problems(doc, spec.figures.tradeoff or (), ("figures", "tradeoff"))
    if problems:
        raise ConfigError(problems)

    base = config_file(doc, spec.base, ("base",))
    fixed, located = located_overrides(doc, spec.overrides, ("overrides",))
    values = spec.axis.values if spec.axis is not None else [None]
    runs: list[CompareRun] = []
    problems = []
    for i, variant in enumerate(spec.variants):
        config_path = (
            config_file(doc, variant.config, ("variants", i, "config"))
            if variant.config is not None
            else base
        )
        own, own_at = located_overrides(doc, variant.overrides, ("variants", i, "overrides"))
        at = {**located, **own_at}
        axis_path = spec.axis.path if spec.axis is not None else ""
        for j, value in enumerate(values):
            point = []
            if spec.axis is not None:
                text = f"{axis_path}={flow(plain(value))}"
                point = [text]
                at[f"--set {text}"] = doc.locate(("axis", "values", j))[0]
            try:
                config = load_experiment(config_path, [*fixed, *own, *point, *overrides]).config
            except ConfigError as exc:
                for problem in exc.problems:
                    where = at.get(problem.location.source)
                    message = f"{problem.message} (variant {variant.name}"
                    message += f", {axis_path} = {flow(plain(value))})" if point else ")"
                    moved = Problem(where or problem.location, problem.path, message)
                    if str(moved) not in {str(p) for p in problems}:
                        problems.append(moved)
                continue
            suffix = "" if spec.axis is None else f"-{slug(flow(plain(value)))}"
            name = f"{len(runs):03d}-{slug(variant.name)}{suffix}"
            rid = run_id(((axis_path, plain(value)),) if point else (), 0, variant.name)
            runs.append(CompareRun(len(runs), rid, variant.name, plain(value), name, config))
    if problems:
        raise ConfigError(problems[:20])
    resolved = plain(spec.model_dump(mode="json"))
    resolved["base"] = str(base)
    resolved["set"] = list(overrides)
    return Comparison(spec, doc.source, tuple(runs), resolved)


@dataclass(frozen=True)
class CompareResult:
    """What `run_comparison` did."""

    directory: Path
    summary: dict[str, Any]
    failed: int
    stopped_by: str | None


def run_comparison(
    comparison: Comparison,
    out: Path,
    *,
    workers: int | None = None,
    should_stop: StopCheck | None = None,
    overwrite: bool = False,
    on_run: Callable[[CompareRun, RunOutcome], None] | None = None,
) -> CompareResult:
    """Run every run of the comparison into `out` and write its summary and table.

    Raises:
        ConfigError: `out` exists and is not empty (without `overwrite`), or is a file.
    """
    from fcctl.experiment.run_dir import prepare_directory
    from fcctl.sweeps.executors import InProcessExecutor, LocalExecutor

    prepare_directory(out, overwrite)
    spec = comparison.spec
    write_atomic(out / SPEC_FILE, comparison.resolved_yaml())
    keep = spec.keep == "runs"
    if keep:
        (out / RUNS_DIR).mkdir(exist_ok=True)
    names = sorted(
        {*spec.metrics, *(spec.figures.tradeoff or ()), "contact_time_s", "simulated_time_s"}
    )
    tasks = [
        RunTask(
            run.run_id, run.config, tuple(names), str(out / RUNS_DIR / run.slug) if keep else None
        )
        for run in comparison.runs
    ]
    executor = InProcessExecutor() if workers == 1 else LocalExecutor(workers)
    outcomes: dict[str, RunOutcome] = {}
    by_id = {run.run_id: run for run in comparison.runs}
    for outcome in executor.run(tasks, should_stop):
        outcomes[outcome.run_id] = outcome
        if on_run is not None:
            on_run(by_id[outcome.run_id], outcome)
    stopped = should_stop() if should_stop is not None else None
    summary = comparison_summary(comparison, outcomes, stopped)
    write_atomic(out / SUMMARY_FILE, json.dumps(summary, indent=2, allow_nan=False) + "\n")
    columns = summary["table"]["columns"]
    write_csv(
        out / CSV_FILE,
        columns,
        [dict(zip(columns, row, strict=True)) for row in summary["table"]["rows"]],
    )
    if not keep:
        shutil.rmtree(out / RUNS_DIR, ignore_errors=True)
    failed = sum(1 for o in outcomes.values() if o.status == FAILED)
    return CompareResult(out, summary, failed, stopped)


def _finite(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def comparison_summary(
    comparison: Comparison, outcomes: dict[str, RunOutcome], stopped: str | None
) -> dict[str, Any]:
    """The summary.json of a comparison from its runs' outcomes."""
    spec = comparison.spec
    results = []
    for run in comparison.runs:
        outcome = outcomes.get(run.run_id)
        results.append(
            {
                "variant": run.variant,
                "value": run.value,
                "run": f"{RUNS_DIR}/{run.slug}" if spec.keep == "runs" else None,
                "status": outcome.status if outcome is not None else PENDING,
                "error": outcome.error if outcome is not None else None,
                "metrics": ({k: _finite(v) for k, v in outcome.metrics.items()} if outcome else {}),
            }
        )
    complete = all(r["status"] == COMPLETE for r in results)
    status = INTERRUPTED if stopped else COMPLETE if complete else FAILED
    columns = ["variant", *([spec.axis.path] if spec.axis else []), "status", *spec.metrics]
    rows = [
        [
            r["variant"],
            *([r["value"]] if spec.axis else []),
            r["status"],
            *(r["metrics"].get(m) for m in spec.metrics),
        ]
        for r in results
    ]
    return {
        "name": spec.name,
        "description": spec.description,
        "status": status,
        "interrupted_by": stopped,
        "axis": (
            {
                "path": spec.axis.path,
                "title": spec.axis.title,
                "values": plain(spec.axis.values),
                "scale": spec.axis.scale,
                "unit": spec.axis.unit,
            }
            if spec.axis
            else None
        ),
        "metrics": spec.metrics,
        "variants": [{"name": v.name, "title": v.title} for v in spec.variants],
        "table": {"columns": columns, "rows": rows},
        "results": results,
        "contrasts": [
            contrast(results, c.metrics or spec.metrics, c.name, c.a, c.b) for c in spec.contrasts
        ],
    }


def contrast(
    results: list[dict[str, Any]], metrics: Sequence[str], name: str, a: str, b: str
) -> dict[str, Any]:
    """Which of variants a and b is better on each metric at each axis value.

    Better is the smaller magnitude (errors, overshoot, settling time, peak force); within
    `TIE` of the larger magnitude it is a tie; a run that failed or has no value loses to one
    that has (a missing settling time: the force never settled).
    """
    by_value: dict[str, dict[str, dict[str, Any]]] = {}
    for result in results:
        key = json.dumps(result["value"])
        by_value.setdefault(key, {})[result["variant"]] = result
    per_metric: dict[str, list[dict[str, Any]]] = {}
    wins = {"a": 0, "b": 0, "tie": 0}
    for metric in metrics:
        rows = []
        for key, variants in by_value.items():
            va = _value(variants.get(a), metric)
            vb = _value(variants.get(b), metric)
            better = _better(va, vb)
            if better is not None:
                wins[better] += 1
            rows.append({"value": json.loads(key), "a": va, "b": vb, "better": better})
        per_metric[metric] = rows
    return {"name": name, "a": a, "b": b, "by_metric": per_metric, "count": wins}


def _value(result: dict[str, Any] | None, metric: str) -> float | None:
    if result is None or result["status"] != COMPLETE:
        return None
    value = result["metrics"].get(metric)
    return float(value) if isinstance(value, int | float) and math.isfinite(value) else None


def _better(a: float | None, b: float | None) -> str | None:
    if a is None and b is None:
        return None
    if a is None:
        return "b"
    if b is None:
        return "a"
    size = max(abs(a), abs(b))
    if size == 0.0 or abs(abs(a) - abs(b)) <= TIE * size:
        return "tie"
    return "a" if abs(a) < abs(b) else "b"


def plot_comparison(directory: Path) -> list[Path]:
    """Write the figures of a comparison directory (`fcctl.plots.comparison`).

    Returns:
        The files, PNG before PDF for each figure.

    Raises:
        ConfigError: not a finished comparison, or a run's log is missing or unreadable.
    """
    from fcctl.plots.comparison import write_comparison_figures

    directory = Path(directory)
    try:
        summary = json.loads((directory / SUMMARY_FILE).read_text(encoding="utf-8"))
        spec = read_resolved(directory / SPEC_FILE)
    except (OSError, ValueError, YAMLError) as exc:
        raise ConfigError.single(str(directory), f"not a finished comparison: {exc}") from None
    return write_comparison_figures(directory, summary, spec)


def is_comparison_directory(path: Path) -> bool:
    """True if `path` holds a comparison (its compare.yaml)."""
    return (Path(path) / SPEC_FILE).is_file()


def table_text(summary: dict[str, Any]) -> str:
    """The comparison table as aligned text, for the terminal."""
    axis = summary.get("axis")
    header = list(summary["table"]["columns"])
    lines = []
    for row in summary["table"]["rows"]:
        cells = []
        for column, value in zip(header, row, strict=True):
            if axis and column == axis["path"] and isinstance(value, int | float):
                value = value * axis["scale"]
            cells.append(_cell(value))
        lines.append(cells)
    if axis:
        header[1] = f"{axis['path']} [{axis['unit']}]" if axis["unit"] else axis["path"]
    widths = [max(len(h), *(len(r[i]) for r in lines)) for i, h in enumerate(header)]
    out = ["  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))]
    out += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in lines]
    return "\n".join(out)


def _cell(value: Any) -> str:
    if value is None:
        return "–"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


__all__ = [
    "CSV_FILE",
    "SPEC_FILE",
    "SUMMARY_FILE",
    "CompareResult",
    "CompareRun",
    "Comparison",
    "comparison_summary",
    "contrast",
    "is_comparison_directory",
    "load_comparison",
    "plot_comparison",
    "run_comparison",
    "table_text",
]
