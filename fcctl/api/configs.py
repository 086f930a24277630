"""Configs for the Python API: a shipped name, a file or a config object, with overrides.

Every way of changing a config validates it: overrides are set in the YAML document (or in
the written-out config) and the whole is validated as a file is, and `model_copy(update=...)`
of a config model validates too (`fcctl.schema.Model`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeAlias

from fcctl.errors import ConfigError, Location, Problem

if TYPE_CHECKING:
    from fcctl.config import ExperimentConfig, LoadedExperiment

#: What names an experiment: a shipped name ("paper/point_surface"), a YAML file, a config
#: object, or None for the paper's point-surface experiment.
ConfigLike: TypeAlias = "str | os.PathLike[str] | ExperimentConfig | None"
#: Which stages to run: one, several, "all" (the four), or None (the config's own).
StageLike: TypeAlias = "str | Sequence[str] | None"
#: Overrides: dotted path → value, e.g. {"tool.mass": 3.0, "sensor.stiffness_diagonal.0": 1e5}.
Overrides: TypeAlias = "Mapping[str, Any] | None"

#: The source a config object is named by in run summaries and in messages.
CONFIG_OBJECT = "config"


def load_config(config: ConfigLike = None, overrides: Overrides = None) -> ExperimentConfig:
    """An experiment config, validated, with every file reference resolved.

    Args:
        config: a shipped config by name ("paper/point_surface"), a YAML file, an
            `ExperimentConfig`, or None for the paper's point-surface experiment (Fig. 9/10).
        overrides: dotted path → value, applied before validation, e.g.
            ``{"controller.stage": "4.2", "tool.mass": 3.0}``; list items by index
            (``"sensor.stiffness_diagonal.0"``). For a config object, the config is written
            out, the overrides set and the whole validated again.

    Returns:
        The validated, resolved config (frozen: change it with overrides or `model_copy`).

    Raises:
        ConfigError: every problem with its location: `file:line:col: path: message`, or
            `overrides['tool.mass']: tool.mass: ...` for a bad override.
        TypeError: `config` is none of the above.
    """
    return _load(config, overrides).config


def _load(config: ConfigLike, overrides: Overrides) -> LoadedExperiment:
    from fcctl.config import (
        ExperimentConfig,
        LoadedExperiment,
        load_experiment,
        override_experiment,
    )

    overrides = dict(overrides or {})
    if isinstance(config, ExperimentConfig):
        return LoadedExperiment(override_experiment(config, overrides), CONFIG_OBJECT)
    if config is None or isinstance(config, str | os.PathLike):
        return load_experiment(None if config is None else Path(config), overrides)
    raise TypeError(
        "config must be a shipped config name, a YAML path or an ExperimentConfig, "
        f"not {type(config).__name__}"
    )


def stage_list(stage: StageLike, default: str) -> list[str]:
    """The stages to run: `stage` as a list, "all" the four, None the config's `default`.

    Raises:
        ConfigError: an unknown or repeated stage, located at `stage=...`.
    """
    from fcctl.config import STAGES

    if stage is None:
        return [default]
    if isinstance(stage, str):
        stages = list(STAGES) if stage == "all" else [stage]
    else:
        stages = list(stage)
    where = Location(f"stage={stage!r}")
    problems = [
        Problem(where, "", f"unknown stage {s!r}; stages: {', '.join(STAGES)} or 'all'")
        for s in stages
        if s not in STAGES
    ]
    problems += [
        Problem(where, "", f"stage {s!r} is listed twice")
        for k, s in enumerate(stages)
        if s in stages[:k] and s in STAGES
    ]
    if not stages:
        problems.append(Problem(where, "", "no stage given"))
    if problems:
        raise ConfigError(problems)
    return stages


def load_stages(
    config: ConfigLike, overrides: Overrides, stage: StageLike
) -> tuple[LoadedExperiment, list[str]]:
    """The experiment and its stages to run, each stage validated with the config (a stage
    can need what the sensor does not measure), as `fcctl simulate --stage` does.

    Raises:
        ConfigError: located; a problem of a stage at `stage='4.4'`.
    """
    loaded = _load(config, overrides)
    stages = stage_list(stage, loaded.config.controller.stage)
    if stage is None:
        return loaded, stages
    for name in stages:
        key = "controller.stage"
        try:
            _load(loaded.config, {key: name})
        except ConfigError as exc:
            raise exc.moved({f"overrides[{key!r}]": Location(f"stage={name!r}")}) from None
    return loaded, stages


def override_texts(overrides: Overrides) -> tuple[list[str], dict[str, Location]]:
    """Overrides as the `path=value` texts of the studies' loaders (YAML flow values), and
    per text the location the API names it by (`overrides['tool.mass']`)."""
    import json

    from fcctl.schema import yaml_data

    texts: list[str] = []
    names: dict[str, Location] = {}
    for key, value in (overrides or {}).items():
        text = f"{key}={json.dumps(yaml_data(value), allow_nan=False)}"
        texts.append(text)
        names[f"--set {text}"] = Location(f"overrides[{key!r}]")
    return texts, names
