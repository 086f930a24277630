"""Load a sweep spec and expand it into runs, each validated against the experiment model.

A *point* is one combination of axis values; a *run* is a point with one seed and one stage
(stage and seed are the innermost axes). Every run's config is built and validated here, before
anything runs: a bad axis path or value is a located `ConfigError` (CLI exit 2), never a failed
run. A run's id is a hash of its axis values, seed and stage, so that a resumed sweep finds the
runs it already recorded.
"""

from __future__ import annotations

import hashlib
import io
import itertools
import json
import math
import typing
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

from ruamel.yaml import YAML
from ruamel.yaml.error import YAMLError

from fcctl.config import DEFAULT_EXPERIMENT, LoadedExperiment, load_experiment
from fcctl.config.models import ExperimentConfig
from fcctl.errors import ConfigError, Location, Problem
from fcctl.schema.loader import (
    YamlDocument,
    dump_yaml,
    files_read_once,
    read_yaml,
    shipped_configs,
    validate,
)
from fcctl.schema.shipped import find_file
from fcctl.sweeps.spec import MAX_RUNS_CEILING, SweepSpec, counted

#: At most this many distinct problems are reported from the runs' validation.
MAX_PROBLEMS = 20

#: Metric keys that are not numbers to collect (they are columns of the table anyway).
_NOT_METRICS = frozenset({"status", "message", "log"})


@dataclass(frozen=True)
class Run:
    """One simulation of the sweep: axis values, seed and stage, and its validated config."""

    index: int
    run_id: str
    values: tuple[tuple[str, Any], ...]
    seed: int
    stage: str
    config: ExperimentConfig


@dataclass(frozen=True)
class Sweep:
    """A loaded sweep: the spec, its base experiment and every run, in order."""

    spec: SweepSpec
    source: str
    base_path: Path
    base: LoadedExperiment
    overrides: tuple[str, ...]
    runs: tuple[Run, ...]
    resolved: dict[str, Any]

    @property
    def axis_paths(self) -> tuple[str, ...]:
        return tuple(axis.path for axis in self.spec.axes)

    def resolved_yaml(self) -> str:
        """The resolved spec, as written to `sweep.yaml`: loading it gives the same sweep."""
        return dump_yaml(self.resolved)


def flow(value: Any) -> str:
    """A value as YAML flow text for a `path=value` override (JSON is a subset of YAML)."""
    return json.dumps(value, allow_nan=False)


def plain(value: Any) -> Any:
    """ruamel's scalar and container subclasses as plain JSON types."""
    return json.loads(json.dumps(value, allow_nan=False))


def run_id(values: Sequence[tuple[str, Any]], seed: int, stage: str) -> str:
    """Stable id of a run: a hash of its axis values, seed and stage."""
    key = json.dumps(
        {"values": dict(values), "seed": seed, "stage": stage},
        sort_keys=True,
        separators=(",", ":"),
        allow_nan=False,
    )
    return hashlib.sha256(key.encode()).hexdigest()[:16]


def load_sweep(path: str | Path | YamlDocument, overrides: Sequence[str] = ()) -> Sweep:
    """Load a sweep spec and build and validate the config of every run.

    Args:
        path: the sweep spec (YAML), or one parsed or built as a document already (its
            `base` relative to the document's directory).
        overrides: `path=value` overrides of the base experiment for every run (the CLI's
            `--set`), applied after the spec's own `overrides`.

    Raises:
        ConfigError: every problem located, `file:line:col: path: message`: in the spec, in
            the base experiment, or in the runs the axes generate.
    """
    with files_read_once():  # every point loads the same base experiment
        return _load_sweep(path, overrides)


def _load_sweep(path: str | Path | YamlDocument, overrides: Sequence[str]) -> Sweep:
    doc = path if isinstance(path, YamlDocument) else read_yaml(path)
    spec = validate(doc, SweepSpec)
    base_path = config_file(doc, spec.base, ("base",))
    fixed, fixed_at = located_overrides(doc, spec.overrides, ("overrides",))
    all_fixed = [*fixed, *overrides]
    try:
        base = load_experiment(base_path, all_fixed)
    except ConfigError as exc:
        raise ConfigError([_relocate(p, fixed_at, {}) for p in exc.problems]) from None
    unknown = metric_problems(doc, spec.metrics, ("metrics",))
    if unknown:
        raise ConfigError(unknown)

    path_problems = [
        Problem(doc.locate(("axes", i, "path"))[0], axis.path, message)
        for i, axis in enumerate(spec.axes)
        if (message := config_path_problem(axis.path)) is not None
    ] + [
        Problem(doc.locate(("overrides", key), at_key=True)[0], key, message)
        for key in spec.overrides
        if (message := config_path_problem(key)) is not None
    ]
    if path_problems:
        raise ConfigError(path_problems)

    too_many = run_count_problem(doc, spec)
    if too_many is not None:
        raise ConfigError([too_many])
    axes = [[plain(v) for v in axis.points()] for axis in spec.axes]
    for i, axis_values in enumerate(axes):
        texts = [flow(v) for v in axis_values]
        repeated = next((t for t in texts if texts.count(t) > 1), None)
        if repeated is not None:
            location, dotted = doc.locate(("axes", i))
            raise ConfigError([Problem(location, dotted, f"value {repeated} repeats")])
    combos: list[tuple[Any, ...]] = (
        list(itertools.product(*axes)) if spec.combine == "grid" else list(zip(*axes, strict=True))
    )
    seeds = (
        [base.config.seed]
        if spec.seeds is None
        else list(range(spec.seeds))
        if isinstance(spec.seeds, int)
        else list(spec.seeds)
    )
    stages = list(spec.stages) if spec.stages is not None else [base.config.controller.stage]

    runs: list[Run] = []
    problems: list[Problem] = []
    for combo in combos:
        values = tuple((axis.path, v) for axis, v in zip(spec.axes, combo, strict=True))
        point = [f"{p}={flow(v)}" for p, v in values]
        axis_at = {
            f"--set {text}": _axis_location(doc, spec, i, combo[i]) for i, text in enumerate(point)
        }
        try:
            config = load_experiment(base_path, [*all_fixed, *point]).config
        except ConfigError as exc:
            for problem in exc.problems:
                located = _relocate(problem, {**fixed_at, **axis_at}, dict(values))
                if str(located) not in {str(p) for p in problems}:
                    problems.append(located)
            if len(problems) >= MAX_PROBLEMS:
                break
            continue
        for seed in seeds:
            for stage in stages:
                controller = config.controller.model_copy(update={"stage": stage})
                run_config = config.model_copy(update={"seed": seed, "controller": controller})
                runs.append(
                    Run(len(runs), run_id(values, seed, stage), values, seed, stage, run_config)
                )
    if problems:
        raise ConfigError(problems)

    resolved = plain(spec.model_dump(mode="json"))
    resolved["base"] = str(base_path)
    resolved["overrides"] = {
        **resolved["overrides"],
        **{key: value for key, value in (_parse_override(o) for o in overrides)},
    }
    resolved["seeds"] = seeds
    resolved["stages"] = stages
    return Sweep(spec, doc.source, base_path, base, tuple(all_fixed), tuple(runs), resolved)


def run_count_problem(doc: YamlDocument, spec: SweepSpec) -> Problem | None:
    """A problem if the spec makes more runs than its `max_runs`, located at what makes most
    of them (the axes, the seeds or the stages); counted before any run is made."""
    counts = spec.run_counts()
    total = math.prod(counts.values())
    if total <= spec.max_runs:
        return None
    largest = max(counts, key=lambda key: counts[key])
    location, dotted = doc.locate((largest,), at_key=True)
    made_of = " × ".join(
        counted(counts[key], what)
        for key, what in (("axes", "point"), ("seeds", "seed"), ("stages", "stage"))
    )
    return Problem(
        location,
        dotted,
        f"{total} runs ({made_of}) are more than max_runs ({spec.max_runs}); raise max_runs "
        f"(up to {MAX_RUNS_CEILING}) if the study is meant to be this large, or split it",
    )


def config_path_problem(path: str) -> str | None:
    """Why a dotted path names no field of the experiment config; None if it does.

    List items are addressed by index (`tool.tcp_offset.0`); the range of an index is checked
    with the values, by the model.
    """
    model: Any = ExperimentConfig
    parts = path.split(".")
    for k, part in enumerate(parts):
        if model is None:  # inside a list or a plain value: only indices go on
            if not part.isdigit():
                return f"{'.'.join(parts[:k])} is not a section (no field {part!r})"
            continue
        fields = model.model_fields
        if part not in fields:
            where = ".".join(parts[:k]) or "the experiment"
            return f"unknown key {part!r} in {where} (fields: {', '.join(fields)})"
        model = _section(fields[part].annotation)
    return None


def _section(annotation: Any) -> Any:
    """The pydantic model class a field holds (through Optional), or None for other values."""
    from pydantic import BaseModel

    candidates = [annotation, *typing.get_args(annotation)]
    for candidate in candidates:
        if isinstance(candidate, type) and issubclass(candidate, BaseModel):
            return candidate
    return None


def config_file(doc: YamlDocument, value: str | None, key: tuple[str | int, ...]) -> Path:
    """The experiment config a spec names at `key` (relative to the spec), or the shipped
    default for None.

    Raises:
        ConfigError: no such file, located at `key` in the spec.
    """
    if value is None:
        return shipped_configs() / DEFAULT_EXPERIMENT
    found = find_file(value, doc.directory)  # or a shipped name: `base: paper/point_surface`
    if found is None:
        location, dotted = doc.locate(key)
        candidate = Path(value).expanduser()
        missing = candidate if candidate.is_absolute() else doc.directory / candidate
        raise ConfigError([Problem(location, dotted, f"file not found: {missing}")])
    return found.resolve()


def located_overrides(
    doc: YamlDocument, overrides: dict[str, Any], key: tuple[str | int, ...]
) -> tuple[list[str], dict[str, Location]]:
    """A spec's overrides (the mapping at `key`) as `path=value` texts for `load_experiment`,
    and where each stands in the spec, by the source name a problem in it gets."""
    texts = [f"{path}={flow(plain(value))}" for path, value in overrides.items()]
    at = {
        f"--set {text}": doc.locate((*key, path), at_key=True)[0]
        for path, text in zip(overrides, texts, strict=True)
    }
    return texts, at


def _parse_override(text: str) -> tuple[str, Any]:
    key, _, raw = text.partition("=")
    try:
        value = YAML(typ="safe", pure=True).load(io.StringIO(raw)) if raw.strip() else None
    except YAMLError:
        value = raw  # load_experiment has accepted it already; keep the text
    return key.strip(), plain(value)


def _axis_location(doc: YamlDocument, spec: SweepSpec, i: int, value: Any) -> Location:
    """Where an axis value is written: the item of `values`, else the `range` / `random` key."""
    axis = spec.axes[i]
    if axis.values is not None:
        for k, v in enumerate(axis.values):
            if plain(v) == value:
                return doc.locate(("axes", i, "values", k))[0]
    kind = "range" if axis.range is not None else "random" if axis.random is not None else "path"
    return doc.locate(("axes", i, kind), at_key=True)[0]


def _relocate(problem: Problem, at: dict[str, Location], point: dict[str, Any]) -> Problem:
    """Move a problem located at a generated `--set` to where the spec says it."""
    location = at.get(problem.location.source)
    if location is not None:
        text = problem.location.source.removeprefix("--set ")
        return Problem(location, problem.path, f"{problem.message} (from {text})")
    if point:  # a problem elsewhere (cross-field, base file) that this point brings out
        which = ", ".join(f"{p}={flow(v)}" for p, v in point.items())
        return Problem(problem.location, problem.path, f"{problem.message} (at {which})")
    return problem


def metric_problems(
    doc: YamlDocument, names: Sequence[str], key: tuple[str | int, ...]
) -> list[Problem]:
    """A located problem for each of `names` (the list at `key` in a spec) that no stage's
    summary has (`available_metrics`)."""
    known = available_metrics()
    problems = []
    for i, name in enumerate(names):
        if name not in known:
            location, dotted = doc.locate((*key, i))
            problems.append(
                Problem(
                    location,
                    dotted,
                    f"unknown metric {name!r}; a stage's summary has: {', '.join(sorted(known))}",
                )
            )
    return problems


def flatten(metrics: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested metric dicts as dotted names: `saturated_readings_per_axis.x`."""
    out: dict[str, Any] = {}
    for key, value in metrics.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, f"{name}."))
        else:
            out[name] = value
    return out


@cache
def available_metrics() -> frozenset[str]:
    """The numeric metric names a stage's summary has (`fcctl.experiment.metrics`).

    Asked of `stage_metrics` itself, on a small synthetic record of the shipped experiment
    that reaches contact under a desired force, so the list follows that module; plus the
    numbers `measure_stage` adds. Timing is left out: it is not a result of the simulation
    (the table has each run's wall time anyway). A metric a run cannot compute (no contact,
    no desired force) is empty in the table.
    """
    import numpy as np

    from fcctl.config import load_experiment
    from fcctl.control.direct import DirectGains
    from fcctl.experiment.metrics import stage_metrics
    from fcctl.experiment.run_dir import outcome_metrics
    from fcctl.experiment.runner import StageOutcome
    from fcctl.ports import PHASE_CONTACT
    from fcctl.signals import OPTIONAL_GROUPS, StageRecord

    config = load_experiment(None).config
    n_c, ratio = 120, 10  # long enough for the hold window (1 s after the ramp)
    groups = frozenset(OPTIONAL_GROUPS)  # and every §2 group, for their metrics
    record = StageRecord.allocate("none", ("j",), n_c, n_c * ratio, groups)
    record.controller_time[:] = np.arange(n_c) * ratio * config.plant.step
    record.plant_time[:] = np.arange(n_c * ratio) * config.plant.step
    for poses in (
        record.reference_pose,
        record.desired_pose,
        record.actual_pose,
        record.tcp_pose,
        record.object_pose,
    ):
        poses[:, 6] = 1.0  # identity quaternions
    record.phase[2:] = PHASE_CONTACT
    record.contact_wrench_tcp[:, 2] = -1.0
    short = config.model_copy(
        update={"controller": config.controller.model_copy(update={"force_ramp_time": 0.0})}
    )
    normal = np.array([0.0, 0.0, 1.0])  # names do not depend on it
    metrics = flatten(stage_metrics(record, short, normal))
    gains = DirectGains(np.ones(3), np.ones(3), np.ones(3), 1.0, 1.0)  # names only
    metrics.update(flatten(outcome_metrics(StageOutcome(record, direct_gains=gains), short)))
    return frozenset(
        name for name, value in metrics.items() if name not in _NOT_METRICS and name != "timing"
    )


def read_resolved(path: Path) -> dict[str, Any]:
    """A `sweep.yaml` written by `Sweep.resolved_yaml`, as plain data."""
    data = YAML(typ="safe", pure=True).load(path.read_text(encoding="utf-8"))
    return plain(data) if isinstance(data, dict) else {}
