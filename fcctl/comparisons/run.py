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

import hashlib
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

from ruamel.yaml import YAMLError

from fcctl.comparisons.spec import CompareSpec
from fcctl.config import load_experiment, resolved_yaml
from fcctl.config.models import ExperimentConfig
from fcctl.errors import ConfigError, Problem
from fcctl.files import slug, write_atomic
from fcctl.schema.loader import YamlDocument, dump_yaml, read_yaml, validate
from fcctl.status import COMPLETE, FAILED, INTERRUPTED, PENDING, RUNNING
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
from fcctl.sweeps.spec import MAX_RUNS_CEILING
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

    @cached_property
    def configs_sha256(self) -> str:
        """A digest of every run's resolved experiment config: a resumed comparison checks
        that its base and variant files did not change since it started."""
        digest = hashlib.sha256()
        for run in self.runs:
            digest.update(resolved_yaml(run.config).encode())
        return digest.hexdigest()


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

    if spec.run_count() > spec.max_runs:
        many = spec.axis is not None and len(spec.axis.values) > len(spec.variants)
        location, dotted = doc.locate(("axis", "values") if many else ("variants",), at_key=True)
        message = (
            f"{spec.run_count()} runs (variants × axis values) are more than max_runs "
            f"({spec.max_runs}); raise max_runs (up to {MAX_RUNS_CEILING}) if that is meant"
        )
        raise ConfigError([Problem(location, dotted, message)])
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
    stopped_by: str | None  # the signal that stopped it
    lost: str | None = None  # the infrastructure error that stopped it (`InfrastructureLost`)
    skipped: int = 0  # runs recorded by an earlier invocation into the same directory

    @property
    def interrupted_by(self) -> str | None:
        """Why runs are pending: the signal or the infrastructure error; None when none are."""
        return self.stopped_by or self.lost

    @property
    def pending(self) -> int:
        return sum(1 for r in self.summary["results"] if r["status"] == PENDING)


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

    summary.json is rewritten after every run (status `running` until the last one), so a
    comparison that is interrupted (a signal, a lost worker process) or killed hard keeps the
    runs that finished; the same call on the same directory runs only the rest. A lost worker
    is not a result: its runs stay `pending` and the summary says `interrupted`.

    Raises:
        ConfigError: `out` is a file, or holds something other than this comparison (without
            `overwrite`).
    """
    from fcctl.sweeps.executors import InfrastructureLost, InProcessExecutor, LocalExecutor

    done = _prepare(comparison, out, overwrite)
    spec = comparison.spec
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
        if run.run_id not in done
    ]
    executor = InProcessExecutor() if workers == 1 else LocalExecutor(workers)
    outcomes: dict[str, RunOutcome] = dict(done)
    by_id = {run.run_id: run for run in comparison.runs}
    lost: str | None = None
    _write_summary(out, comparison_summary(comparison, outcomes, None, running=True))
    try:
        for outcome in executor.run(tasks, should_stop):
            if outcome.status == INTERRUPTED:
                continue  # not a result: it runs again next time
            outcomes[outcome.run_id] = outcome
            if on_run is not None:
                on_run(by_id[outcome.run_id], outcome)
            if len(outcomes) < len(comparison.runs):  # the last one is written below
                _write_summary(out, comparison_summary(comparison, outcomes, None, running=True))
    except InfrastructureLost as exc:
        lost = str(exc)  # what finished is kept; the rest is pending
    stopped = should_stop() if should_stop is not None else None
    summary = comparison_summary(comparison, outcomes, stopped or lost)
    _write_summary(out, summary)
    columns = summary["table"]["columns"]
    write_csv(
        out / CSV_FILE,
        columns,
        [dict(zip(columns, row, strict=True)) for row in summary["table"]["rows"]],
    )
    failed = sum(1 for o in outcomes.values() if o.status == FAILED)
    return CompareResult(out, summary, failed, stopped, lost, len(done))


def _write_summary(out: Path, summary: dict[str, Any]) -> None:
    write_atomic(out / SUMMARY_FILE, json.dumps(summary, indent=2, allow_nan=False) + "\n")


def _prepare(comparison: Comparison, out: Path, overwrite: bool) -> dict[str, RunOutcome]:
    """Create the comparison directory, or resume the same comparison in it: the outcomes of
    the runs it recorded already (complete or failed), by run id."""
    from fcctl.experiment.run_dir import prepare_directory

    text = comparison.resolved_yaml()
    spec_file = out / SPEC_FILE
    if not overwrite and spec_file.is_file():
        summary = _summary_of(out)  # none yet: killed before its first run was recorded
        digest = summary.get("configs_sha256", "") if summary else comparison.configs_sha256
        differs = (
            "the spec"
            if spec_file.read_text(encoding="utf-8") != text
            else None
            if digest == comparison.configs_sha256
            else "the experiment configs of its runs (a base or variant file changed)"
            if digest
            else "what its runs were (an older fcctl wrote it without their configs' digest)"
        )
        if differs is not None:
            raise ConfigError.single(
                str(spec_file),
                f"this directory holds a different comparison (it differs in {differs}); "
                "resume it with what it was started with, choose another --out, or pass "
                "--overwrite to start again",
            )
        return _recorded(comparison, summary)
    prepare_directory(out, overwrite)
    write_atomic(spec_file, text)
    return {}


def _summary_of(out: Path) -> dict[str, Any]:
    """A comparison directory's summary.json; empty if there is none (it is written
    atomically, so it is whole or missing) or it is not an object."""
    try:
        summary = json.loads((out / SUMMARY_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return summary if isinstance(summary, dict) else {}


def _recorded(comparison: Comparison, summary: dict[str, Any]) -> dict[str, RunOutcome]:
    """The outcomes of the runs a summary recorded (complete or failed), by run id."""
    ids = {run.run_id for run in comparison.runs}
    results = summary.get("results")
    return {
        r["run_id"]: RunOutcome(r["run_id"], r["status"], r.get("error"), dict(r["metrics"]))
        for r in (results if isinstance(results, list) else [])
        if isinstance(r, dict) and r.get("run_id") in ids and r.get("status") in (COMPLETE, FAILED)
    }


def _finite(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def comparison_summary(
    comparison: Comparison,
    outcomes: dict[str, RunOutcome],
    interrupted_by: str | None,
    *,
    running: bool = False,
) -> dict[str, Any]:
    """The summary.json of a comparison from its runs' outcomes.

    Its status: `running` while runs are under way (a comparison killed hard stays so);
    `interrupted` when `interrupted_by` (a signal or an infrastructure error) left runs
    pending; else `complete`, or `failed` when a run failed.
    """
    spec = comparison.spec
    results = []
    for run in comparison.runs:
        outcome = outcomes.get(run.run_id)
        results.append(
            {
                "run_id": run.run_id,
                "variant": run.variant,
                "value": run.value,
                "run": f"{RUNS_DIR}/{run.slug}" if spec.keep == "runs" else None,
                "status": outcome.status if outcome is not None else PENDING,
                "error": outcome.error if outcome is not None else None,
                "metrics": ({k: _finite(v) for k, v in outcome.metrics.items()} if outcome else {}),
            }
        )
    complete = all(r["status"] == COMPLETE for r in results)
    pending = any(r["status"] == PENDING for r in results)
    status = (
        RUNNING
        if running
        else INTERRUPTED
        if interrupted_by and pending
        else COMPLETE
        if complete
        else FAILED
    )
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
        "interrupted_by": interrupted_by if status == INTERRUPTED else None,
        "configs_sha256": comparison.configs_sha256,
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
