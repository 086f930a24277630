"""`model_copy(update=...)` of every config model validates, as loading does.

pydantic's own `model_copy` sets the values unchecked: `tool.mass = -1` was accepted and the
run failed at t = 0.01 s. fcctl's base model validates the copy, and a valid copy is the
config that loading with the same override gives.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from pydantic import ValidationError
from ruamel.yaml import YAML

from fcctl.config import load_experiment, resolved_yaml
from fcctl.sensor_design import SensorDesignSpec
from fcctl.sweeps import SweepSpec


def test_an_invalid_field_value_is_refused(point_surface_path: Path) -> None:
    config = load_experiment(point_surface_path).config
    with pytest.raises(ValidationError) as caught:
        config.tool.model_copy(update={"mass": -1})
    (error,) = caught.value.errors()
    assert error["loc"] == ("mass",) and error["type"] == "greater_than"


def test_a_section_built_unchecked_is_refused_by_its_parent(point_surface_path: Path) -> None:
    """Even a section made without validation (`model_construct`) is checked where it goes
    into the experiment: the cross-section checks see the whole."""
    config = load_experiment(point_surface_path).config
    plant = config.plant.model_construct(**{**dict(config.plant), "step": 0.5})
    with pytest.raises(ValidationError, match=r"interface\.period: must be a whole multiple"):
        config.model_copy(update={"plant": plant})


def test_an_unknown_field_is_refused(point_surface_path: Path) -> None:
    config = load_experiment(point_surface_path).config
    with pytest.raises(ValidationError) as caught:
        config.model_copy(update={"tool_mass": 3.0})
    assert caught.value.errors()[0]["type"] == "extra_forbidden"


def test_a_valid_copy_is_the_config_the_same_override_loads(point_surface_path: Path) -> None:
    config = load_experiment(point_surface_path).config
    copied = config.model_copy(
        update={"seed": 7, "tool": config.tool.model_copy(update={"mass": 61.5})}
    )
    loaded = load_experiment(point_surface_path, ["seed=7", "tool.mass=61.5"]).config
    assert copied == loaded
    assert resolved_yaml(copied) == resolved_yaml(loaded)
    assert copied.model_fields_set == config.model_fields_set | {"seed", "tool"}
    assert copied.sensor is config.sensor  # untouched sections are shared, not rebuilt


def test_plain_data_for_a_section_is_validated_as_that_section(point_surface_path: Path) -> None:
    config = load_experiment(point_surface_path).config
    data = {**config.controller.model_dump(), "stage": 4.4}  # the stage as YAML reads it
    assert config.model_copy(update={"controller": data}).controller.stage == "4.4"


def test_deep_and_empty_copies(point_surface_path: Path) -> None:
    config = load_experiment(point_surface_path).config
    assert config.model_copy() == config
    deep = config.model_copy(update={"seed": 1}, deep=True)
    assert deep.seed == 1 and deep.tool == config.tool and deep.tool is not config.tool


def test_the_other_formats_validate_their_copies() -> None:
    sweep = SweepSpec.model_validate({"metrics": ["simulated_time_s"]})
    with pytest.raises(ValidationError, match="sweep compensation stages with `stages:`"):
        sweep.model_copy(update={"axes": [{"path": "controller.stage", "values": ["4.2"]}]})
    spec = SensorDesignSpec.model_validate(_design_spec())
    with pytest.raises(ValidationError, match="give the layout exactly one way"):
        spec.springs.model_copy(update={"pattern": None})
    with pytest.raises(ValidationError, match="preload"):
        spec.springs.model_copy(update={"preload": 0.05})


def _design_spec() -> dict[str, object]:
    path = Path(__file__).resolve().parents[2] / "configs" / "sensors" / "large_scale_2x3.yaml"
    data = YAML(typ="safe").load(path.read_text(encoding="utf-8"))
    assert isinstance(data, dict)
    return data
