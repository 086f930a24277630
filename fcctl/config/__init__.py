"""Configuration: models, located loading, and the resolved form written into run directories."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fcctl.config.controller import STAGES, Stage
from fcctl.config.derived import resolve_derived
from fcctl.config.experiment import ExperimentConfig
from fcctl.config.record import budget_problem
from fcctl.config.urdf import Urdf, UrdfError, read_urdf
from fcctl.errors import ConfigError, Problem
from fcctl.schema import (
    Matrix6,
    YamlDocument,
    apply_override_values,
    apply_overrides,
    dump_yaml,
    files_read_once,
    read_once,
    read_yaml,
    resolve_file,
    shipped_configs,
    validate,
    yaml_data,
)
from fcctl.sensor_design import files as design_files

#: The experiment of `fcctl simulate` / `fcctl validate` without a file, under `shipped_configs()`.
DEFAULT_EXPERIMENT = "paper/point_surface.yaml"

__all__ = [
    "DEFAULT_EXPERIMENT",
    "STAGES",
    "ExperimentConfig",
    "LoadedExperiment",
    "Stage",
    "files_read_once",
    "load_experiment",
    "override_experiment",
    "resolved_yaml",
]


@dataclass(frozen=True)
class LoadedExperiment:
    """A validated experiment config with every file reference resolved to an absolute path."""

    config: ExperimentConfig
    source: str


def load_experiment(
    path: str | Path | None = None, overrides: Sequence[str] | Mapping[str, Any] = ()
) -> LoadedExperiment:
    """Load, override, validate and resolve an experiment config.

    Args:
        path: YAML file; None loads the paper's point-surface experiment shipped in the package.
        overrides: `dotted.path=value` strings (the CLI's `--set`, YAML values), or a mapping
            of dotted paths to values (`{"tool.mass": 3.0}`, located as `overrides['tool.mass']`),
            applied before validation.

    Raises:
        ConfigError: with `file:line:col: dotted.path: message` for every problem.
    """
    if path is None:
        path = shipped_configs() / DEFAULT_EXPERIMENT
    doc = read_yaml(path)
    if isinstance(overrides, Mapping):
        apply_override_values(doc, overrides)
    else:
        apply_overrides(doc, overrides)
    config = resolve_derived(validate(doc, ExperimentConfig))
    return LoadedExperiment(_resolve_files(config, doc), doc.source)


def override_experiment(
    config: ExperimentConfig, overrides: Mapping[str, Any], *, source: str = "config"
) -> ExperimentConfig:
    """A loaded config with overrides (dotted path → value) applied and validated again.

    The config is written out as data, the overrides set in it, and the result validated and
    resolved as a loaded file is: the cross-section checks and the derived values
    (`horizon_cycles` from `horizon_time_constants`) follow the change.

    Raises:
        ConfigError: located at the override, `overrides['tool.mass']`, or at `source` for
            a problem the change brings out elsewhere.
    """
    if not overrides:
        return config
    doc = YamlDocument(source, yaml_data(config))
    apply_override_values(doc, overrides)
    changed = resolve_derived(validate(doc, ExperimentConfig))
    return _resolve_files(changed, doc)


def _resolve_files(config: ExperimentConfig, doc: YamlDocument) -> ExperimentConfig:
    """The config with its files resolved, the URDF read and the run's memory checked: the
    problems a run would meet at its start (or end) are found at validation."""
    urdf = resolve_file(doc, config.robot.urdf, ("robot", "urdf"))
    _check_robot(config, doc, _read_urdf(doc, urdf))
    robot = config.robot.model_copy(update={"urdf": str(urdf)})
    sensor = config.sensor
    if sensor.design is not None:
        design_path = resolve_file(doc, sensor.design, ("sensor", "design"))
        stiffness, design_range, prestress = _read_sensor_design(design_path)
        update: dict[str, Any] = {"stiffness_matrix": stiffness, "design": None}
        sensor_doc = doc.data.get("sensor", {}) if hasattr(doc.data, "get") else {}
        if design_range is not None and "range" not in sensor_doc:
            update["range"] = design_range
        if prestress is not None and "prestress" not in sensor_doc:
            update["prestress"] = prestress
        sensor = sensor.model_copy(update=update)
    return config.model_copy(update={"robot": robot, "sensor": sensor})


def _read_urdf(doc: YamlDocument, path: Path) -> Urdf:
    """The URDF's links and joints; its problems located at `robot.urdf` of the config, with
    their line in the URDF."""
    try:
        return read_once(("urdf", str(path)), lambda: read_urdf(path))
    except UrdfError as exc:
        location, dotted = doc.locate(("robot", "urdf"))
        where = f"{path}:{exc.line}:{exc.column or 1}" if exc.line is not None else str(path)
        raise ConfigError([Problem(location, dotted, f"{exc.message} ({where})")]) from None


def _check_robot(config: ExperimentConfig, doc: YamlDocument, urdf: Urdf) -> None:
    """The frames and per-joint values the config names exist in the URDF, and a stage's
    record fits the memory budget on this arm."""
    problems = []
    robot = config.robot
    if robot.flange_frame not in urdf.frames:
        problems.append(
            (
                ("robot", "flange_frame"),
                f"no link or joint {robot.flange_frame!r} in {urdf.path.name} "
                f"(links: {', '.join(urdf.links)})",
            )
        )
    joints = len(urdf.movable)
    for name in ("armature", "ik_seed"):
        values = getattr(robot, name)
        if values is not None and len(values) != joints:
            problems.append(
                (
                    ("robot", name),
                    f"{len(values)} values for the {joints} joints of {urdf.path.name} "
                    f"({', '.join(j.name for j in urdf.movable)})",
                )
            )
    if (message := budget_problem(config, joints)) is not None:
        problems.append((("task", "duration"), message))
    if problems:
        located = [(doc.locate(key), message) for key, message in problems]
        raise ConfigError([Problem(at, dotted, message) for (at, dotted), message in located])


def _read_sensor_design(
    path: Path,
) -> tuple[Matrix6, tuple[float, ...] | None, tuple[float, ...] | None]:
    """Stiffness (range, pre-stress) from a `fcctl design-sensor` result or a design spec."""
    return read_once(
        ("sensor design", str(path)), lambda: design_files.stiffness_from_design_file(path)
    )


def resolved_yaml(config: ExperimentConfig) -> str:
    """The fully resolved config, every default written out, as YAML text."""
    return dump_yaml(config.model_dump(mode="json"))
