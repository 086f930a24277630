"""`sensor.yaml` and design specs read back through the experiment loader (`sensor.design`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fcctl.config import load_experiment
from fcctl.errors import ConfigError
from fcctl.schema.loader import read_yaml
from fcctl.sensor_design import (
    design_from_file,
    stiffness_from_design_file,
    write_sensor_design,
)
from tests.sensor_design.conftest import SHIPPED_SPEC, Variant, line_of

USE_DESIGN = "sensor.stiffness_diagonal=null"


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("design")
    return write_sensor_design(SHIPPED_SPEC, out).sensor_file


def test_sensor_file_keys_are_plain_si_yaml(written: Path) -> None:
    design = design_from_file(SHIPPED_SPEC)
    text = written.read_text(encoding="utf-8")
    assert text.startswith("# Large compliant force-torque sensor written by `fcctl design-sensor`")
    data = read_yaml(written).data
    np.testing.assert_array_equal(data["stiffness_matrix"], design.stiffness_matrix)
    np.testing.assert_array_equal(data["compliance_matrix"], design.compliance_matrix)
    np.testing.assert_array_equal(data["range"], design.range)
    assert data["axes"] == ["x", "y", "z", "alpha", "beta", "gamma"]
    assert data["springs"]["axial_stiffness"] == 3.0e5
    np.testing.assert_array_equal(data["springs"]["nut_travel"], design.nut_travel)
    assert data["task_check"]["critical_axis"] == "x"


def test_experiment_loads_the_written_design(written: Path) -> None:
    loaded = load_experiment(None, [USE_DESIGN, f"sensor.design={written}"])
    sensor = loaded.config.sensor
    assert sensor.design is None  # resolved into the matrix
    expected = design_from_file(SHIPPED_SPEC).stiffness_matrix
    np.testing.assert_array_equal(np.array(sensor.stiffness_matrix), expected)
    # point_surface.yaml takes the range from its design; a range set explicitly wins
    np.testing.assert_array_equal(sensor.range, design_from_file(SHIPPED_SPEC).range)
    explicit = "sensor.range=[1.0e-3, 1.0e-3, 1.0e-3, 0.01, 0.01, 0.01]"
    own = load_experiment(None, [USE_DESIGN, f"sensor.design={written}", explicit]).config
    assert own.sensor.range == (1.0e-3, 1.0e-3, 1.0e-3, 0.01, 0.01, 0.01)


def test_experiment_loads_a_design_spec_computed_on_load() -> None:
    loaded = load_experiment(None, [USE_DESIGN, f"sensor.design={SHIPPED_SPEC}"])
    expected = design_from_file(SHIPPED_SPEC).stiffness_matrix
    np.testing.assert_array_equal(np.array(loaded.config.sensor.stiffness_matrix), expected)


def test_shipped_spec_resolves_relative_to_the_shipped_configs() -> None:
    loaded = load_experiment(None, [USE_DESIGN, "sensor.design=sensors/large_scale_2x3.yaml"])
    assert loaded.config.sensor.stiffness_matrix is not None


def test_design_range_is_used_when_the_experiment_gives_none(
    written: Path, point_surface_path: Path, tmp_path: Path
) -> None:
    text = point_surface_path.read_text(encoding="utf-8")
    lines = [line for line in text.splitlines() if not line.startswith("  range:")]
    experiment = tmp_path / "experiment.yaml"
    experiment.write_text(
        "\n".join(lines).replace("../robots/", f"{point_surface_path.parent}/../robots/")
    )
    loaded = load_experiment(experiment, [USE_DESIGN, f"sensor.design={written}"])
    np.testing.assert_array_equal(loaded.config.sensor.range, design_from_file(SHIPPED_SPEC).range)


def test_bad_spec_behind_an_experiment_is_located_in_the_spec(spec_variant: Variant) -> None:
    path, text = spec_variant(("    radius: 0.2 ", "    radius: -0.2 "))
    with pytest.raises(ConfigError) as info:
        load_experiment(None, [USE_DESIGN, f"sensor.design={path}"])
    (problem,) = info.value.problems
    assert str(problem).startswith(
        f"{path}:{line_of(text, 'radius: -0.2')}:13: springs.pattern.radius: Input should be"
    )


def test_file_of_neither_kind_is_an_error(tmp_path: Path) -> None:
    path = tmp_path / "sensor.yaml"
    path.write_text("stiffness: 3\n")
    with pytest.raises(ConfigError) as info:
        stiffness_from_design_file(path)
    assert str(info.value) == (
        f"{path}:1:1: sensor design has neither 'stiffness_matrix' (a `fcctl design-sensor` "
        "result) nor 'measurement_units' and 'springs' (a design spec)"
    )


def test_result_with_a_bad_entry_is_located(tmp_path: Path) -> None:
    path = tmp_path / "sensor.yaml"
    path.write_text(
        "stiffness_matrix:\n" + "- [1, 0, 0, 0, 0, 0]\n" * 5 + "- [0, 0, 0, 0, 0, one]\n"
    )
    with pytest.raises(ConfigError) as info:
        stiffness_from_design_file(path)
    assert str(info.value) == (
        f"{path}:7:19: stiffness_matrix.5.5: Input should be a valid number, not text (got 'one')"
    )


def test_result_with_a_bad_matrix_is_located(tmp_path: Path) -> None:
    path = tmp_path / "sensor.yaml"
    rows = np.eye(6)
    rows[0, 1] = 0.5  # not symmetric
    path.write_text(
        "range: [1, 1, 1, 1, 1, 1]\nstiffness_matrix:\n"
        + "".join(f"- {row.tolist()}\n" for row in rows)
    )
    with pytest.raises(ConfigError) as info:
        stiffness_from_design_file(path)
    assert str(info.value) == f"{path}:2:1: stiffness_matrix: stiffness matrix must be symmetric"
