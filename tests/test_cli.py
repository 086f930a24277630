"""The command line: exit codes and messages for bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fcctl.cli import app

runner = CliRunner()


@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["--set", "controller.detection.phi1=0"],
            "--set controller.detection.phi1=0: controller.detection.phi1: Input should be "
            "greater than 0",
        ),
        (
            ["--set", "controller.detection.x1=-1e-5"],
            "--set controller.detection.x1=-1e-5: controller.detection.x1: Input should be "
            "greater than 0",
        ),
        (
            ["--set", "controller.stage=4.5"],
            "controller.stage: Input should be 'none', '4.2', '4.3' or '4.4'",
        ),
        (
            ["--stage", "4.2", "--set", "sensor.measured_axes=[x, y, z]"],
            "--stage 4.2: controller.stage: stage 4.2 needs the rotational deflection for (28) "
            "and the translational one for φ0, but the sensor does not measure alpha, beta, "
            "gamma (sensor.measured_axes)",
        ),
        (
            ["--stage", "all", "--set", "sensor.measured_axes=[x, y, z, beta]"],
            "--stage all (4.2): controller.stage: stage 4.2 needs",
        ),
        (
            ["--stage", "4.3", "--set", "sensor.measured_axes=[alpha, beta, gamma]"],
            "--stage 4.3: controller.stage: stage 4.3 needs the lateral deflection for (29)",
        ),
    ],
)
def test_bad_compensation_input_exits_2_with_a_located_message(args, message, tmp_path) -> None:
    out = tmp_path / "run"
    result = runner.invoke(app, ["simulate", *args, "--out", str(out)])
    assert result.exit_code == 2
    assert message in result.output
    assert not out.exists()


def test_unknown_stage_name_is_refused_by_the_option(tmp_path: Path) -> None:
    result = runner.invoke(app, ["simulate", "--stage", "4.9", "--out", str(tmp_path / "r")])
    assert result.exit_code == 2
    text = " ".join(result.output.replace("│", " ").split())  # rich draws a wrapped box
    assert "'4.9' is not one of 'none', '4.2', '4.3', '4.4', 'all'" in text


def test_stage_all_runs_the_four_stages_into_one_run_directory(tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = runner.invoke(
        app, ["simulate", "--stage", "all", "--set", "task.duration=1.5", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary["stages"]) == ["none", "4.2", "4.3", "4.4"]
    for stage in summary["stages"]:
        assert (out / stage / f"{stage}.mcap").is_file()
        assert f"stage {stage}: complete" in result.output


def test_validate_prints_the_resolved_config() -> None:
    result = runner.invoke(app, ["validate", "--set", "controller.stage=4.3"])
    assert result.exit_code == 0
    assert "stage: '4.3'" in result.output and "phi1: 0.0002" in result.output
