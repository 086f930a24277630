"""Loading configs: located errors, overrides, resolved output.

Every test runs twice: as a fresh load, and inside `files_read_once` after the same file was
loaded once already (as a sweep loads its points), where each file is parsed once and each
load works on a copy: the messages must be the same."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from fcctl.config import files_read_once, load_experiment, resolved_yaml
from fcctl.config.models import ExperimentConfig
from fcctl.errors import ConfigError
from fcctl.schema.loader import parse_yaml, validate


@pytest.fixture(autouse=True, params=["fresh", "read once"])
def loading(request: pytest.FixtureRequest) -> Iterator[None]:
    if request.param == "fresh":
        yield
        return
    with files_read_once():
        load_experiment(None)  # the shipped files parsed, their design computed, before the test
        yield


def _errors(text: str, tmp_path: Path) -> list[str]:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_experiment(path)
    return [str(p) for p in info.value.problems]


def _edit(point_surface_path: Path, old: str, new: str) -> str:
    text = point_surface_path.read_text()
    assert old in text
    return text.replace(old, new, 1)


def test_shipped_default_loads() -> None:
    loaded = load_experiment(None)
    assert loaded.config.name == "point_surface"
    assert Path(loaded.config.robot.urdf).is_absolute()


def test_wrong_type_is_located_at_the_value(point_surface_path: Path, tmp_path: Path) -> None:
    text = _edit(point_surface_path, "  mass: 60.0 ", "  mass: sixty ")
    line = next(i for i, s in enumerate(text.splitlines(), 1) if "mass: sixty" in s)
    (msg,) = _errors(text, tmp_path)
    assert msg.startswith(f"{tmp_path / 'bad.yaml'}:{line}:9: tool.mass: ")
    assert "Input should be a valid number" in msg and "'sixty'" in msg


def test_unknown_key_is_located_at_the_key(point_surface_path: Path, tmp_path: Path) -> None:
    text = _edit(
        point_surface_path, "  flange_frame: flange\n", "  flange_frame: flange\n  colour: red\n"
    )
    line = next(i for i, s in enumerate(text.splitlines(), 1) if "colour: red" in s)
    (msg,) = _errors(text, tmp_path)
    expected = "robot.colour: unknown key (not a field of this section)"
    assert msg == f"{tmp_path / 'bad.yaml'}:{line}:3: {expected}"


def test_missing_key_points_at_its_section(point_surface_path: Path, tmp_path: Path) -> None:
    text = "\n".join(
        s
        for s in point_surface_path.read_text().splitlines()
        if not s.startswith("  desired_wrench")
    )
    line = next(i for i, s in enumerate(text.splitlines(), 1) if s.startswith("controller:"))
    (msg,) = _errors(text, tmp_path)
    assert (
        msg
        == f"{tmp_path / 'bad.yaml'}:{line}:1: controller.desired_wrench: required field is missing"
    )


def test_out_of_range_value_and_sequence_item(point_surface_path: Path, tmp_path: Path) -> None:
    text = _edit(point_surface_path, "noise_std: [1.0e-6, 1.0e-6,", "noise_std: [1.0e-6, -1.0e-6,")
    (msg,) = _errors(text, tmp_path)
    assert ": sensor.noise_std.1: Input should be greater than or equal to 0 (got -1e-06)" in msg


def test_several_errors_are_all_reported(point_surface_path: Path, tmp_path: Path) -> None:
    text = _edit(point_surface_path, "  mass: 60.0 ", "  mass: -3 ")
    text = text.replace("  period: 0.010 ", "  period: zero ", 1)
    msgs = _errors(text, tmp_path)
    assert [m.split(": ")[1] for m in msgs] == ["tool.mass", "interface.period"]


def test_yaml_syntax_error_has_line_and_column(tmp_path: Path) -> None:
    (msg,) = _errors("seed: 1\ntool: {mass: [1,\n", tmp_path)
    assert msg.startswith(f"{tmp_path / 'bad.yaml'}:3:1: YAML syntax:")


def test_duplicate_key_is_an_error(tmp_path: Path) -> None:
    (msg,) = _errors("seed: 1\nseed: 2\n", tmp_path)
    assert ":2:1: YAML syntax:" in msg and "duplicate" in msg


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no such file"):
        load_experiment(tmp_path / "nope.yaml")


def test_missing_urdf_is_located(point_surface_path: Path, tmp_path: Path) -> None:
    text = _edit(point_surface_path, "../robots/kr210_r2700.urdf", "missing.urdf")
    (msg,) = _errors(text, tmp_path)
    assert ": robot.urdf: file not found: missing.urdf" in msg


def test_cross_field_check_is_located(point_surface_path: Path, tmp_path: Path) -> None:
    text = _edit(point_surface_path, "  period: 0.010 ", "  period: 0.0105 ")
    line = next(i for i, s in enumerate(text.splitlines(), 1) if "period: 0.0105" in s)
    (msg,) = _errors(text, tmp_path)
    assert msg.startswith(
        f"{tmp_path / 'bad.yaml'}:{line}:11: interface.period: must be a whole multiple"
    )


def test_overrides_change_values_and_are_located() -> None:
    loaded = load_experiment(
        None, ["controller.stage=4.2", "seed=7", "tool.center_of_mass=[0.1, 0, 0]"]
    )
    assert loaded.config.controller.stage == "4.2"
    assert loaded.config.seed == 7
    assert loaded.config.tool.center_of_mass == (0.1, 0.0, 0.0)
    with pytest.raises(ConfigError) as info:
        load_experiment(None, ["interface.latency_cycles=9"])
    assert str(info.value.problems[0]).startswith(
        "--set interface.latency_cycles=9: interface.latency_cycles: (9) must be shorter"
    )
    with pytest.raises(ConfigError, match="expected PATH=VALUE"):
        load_experiment(None, ["seed"])


def test_overrides_as_values_equal_the_same_overrides_as_text() -> None:
    """The Python API's form, a mapping of dotted paths to values (numpy's included), sets
    what the CLI's `--set PATH=VALUE` sets; list items by index."""
    values = {
        "controller.stage": "4.2",
        "tool.mass": np.float64(61.5),
        "seed": np.int64(7),
        "sensor.stiffness_diagonal.0": 2.0e5,
        "tool.center_of_mass": np.array([0.1, 0.0, 0.0]),
    }
    texts = [
        "controller.stage=4.2",
        "tool.mass=61.5",
        "seed=7",
        "sensor.stiffness_diagonal.0=2.0e5",
        "tool.center_of_mass=[0.1, 0, 0]",
    ]
    base = Path(__file__).resolve().parents[2] / "configs" / "section2" / "stiff_sensor.yaml"
    assert load_experiment(base, values).config == load_experiment(base, texts).config
    config = load_experiment(base, values).config
    assert (config.seed, config.tool.mass, config.sensor.stiffness_diagonal) == (
        7,
        61.5,
        (2.0e5, *load_experiment(base).config.sensor.stiffness_diagonal[1:]),
    )


def test_overrides_as_values_are_located_at_their_key() -> None:
    for values, expected in (
        ({"tool.mass": -1}, "overrides['tool.mass']: tool.mass: Input should be greater than 0"),
        ({"tool.mas": 1.0}, "overrides['tool.mas']: tool.mas: unknown key"),
        ({"tool.mass.x": 1.0}, "overrides['tool.mass.x']: tool.mass: is not a section"),
        ({"": 1.0}, "overrides['']: expected a dotted path"),
        (
            {"controller.detection": {"deviation": [3e-3, 1e-3]}},
            "overrides['controller.detection']: controller.detection: deviation: the first",
        ),
    ):
        with pytest.raises(ConfigError) as info:
            load_experiment(None, values)
        (problem,) = info.value.problems
        assert str(problem).startswith(expected), str(problem)


def test_resolved_yaml_round_trips() -> None:
    config = load_experiment(None).config
    again = validate(parse_yaml(resolved_yaml(config), "resolved"), ExperimentConfig)
    assert again == config
    assert "filter_time_constant: 0.15" in resolved_yaml(config)


def test_error_in_a_section_created_by_an_override_is_located_at_the_override() -> None:
    with pytest.raises(ConfigError) as info:
        load_experiment(None, ["controller.detection.deviation=[3e-3, 1e-3]"])
    (problem,) = info.value.problems
    assert str(problem) == (
        "--set controller.detection.deviation=[3e-3, 1e-3]: controller.detection: "
        "deviation: the first value must be below the second"
    )
    with pytest.raises(ConfigError) as info:
        load_experiment(None, ["contact.object.newkey=1"])
    assert str(info.value.problems[0]).startswith("--set contact.object.newkey=1: ")


def test_inherited_value_is_located_in_the_file_it_was_written_in(tmp_path: Path) -> None:
    base = tmp_path / "base.yaml"
    base.write_text(
        (Path(__file__).parents[2] / "configs/paper/point_surface.yaml")
        .read_text()
        .replace("../robots/", str(Path(__file__).parents[2] / "configs/robots") + "/")
        .replace("../sensors/", str(Path(__file__).parents[2] / "configs/sensors") + "/")
        .replace("  mass: 60.0 ", "  mass: -60.0 ")
    )
    derived = tmp_path / "derived.yaml"
    derived.write_text("extends: base.yaml\nname: derived\nseed: oops\n")
    with pytest.raises(ConfigError) as info:
        load_experiment(derived)
    messages = sorted(str(p) for p in info.value.problems)
    line = next(i for i, s in enumerate(base.read_text().splitlines(), 1) if "mass: -60.0" in s)
    assert messages[0].startswith(f"{base}:{line}:9: tool.mass: Input should be greater than 0")
    assert messages[1].startswith(f"{derived}:3:7: seed: Input should be a valid integer, not text")
    circular = tmp_path / "loop.yaml"
    circular.write_text("extends: loop.yaml\n")
    with pytest.raises(ConfigError, match="circular"):
        load_experiment(circular)


def test_a_load_inside_files_read_once_equals_a_fresh_one_and_leaves_no_trace() -> None:
    """Inside `files_read_once`, an override of one load does not reach the next one, and
    the sensor design is computed once."""
    from unittest import mock

    from fcctl.sensor_design import files as design

    fresh = load_experiment(None, ["contact.friction.coefficient=0.3"]).config
    with (
        files_read_once(),
        mock.patch.object(
            design, "stiffness_from_design_file", wraps=design.stiffness_from_design_file
        ) as computed,
    ):
        first = load_experiment(None, ["contact.friction.coefficient=0.3"]).config
        second = load_experiment(None).config
        third = load_experiment(None, ["contact.friction.coefficient=0.3"]).config
    assert first == fresh == third
    assert second == load_experiment(None).config
    assert second.contact.friction.coefficient != 0.3
    assert computed.call_count == 1
