"""`fcctl design-sensor`: the written files, and bad input with located messages (exit 2)."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from fcctl.cli import app
from tests.sensor_design.conftest import SHIPPED_SPEC, Variant, line_of

runner = CliRunner()


def run(spec: Path, out: Path) -> tuple[int, str]:
    result = runner.invoke(app, ["design-sensor", str(spec), "--out", str(out)])
    return result.exit_code, result.output


def test_shipped_design_writes_sensor_file_and_figure(tmp_path: Path) -> None:
    code, output = run(SHIPPED_SPEC, tmp_path / "sensor")
    assert code == 0, output
    assert (tmp_path / "sensor" / "sensor.yaml").is_file()
    assert (tmp_path / "sensor" / "layout.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the table: per-axis rows and the axis closest to its limit (test_shipped_design.py)
    assert "x          ±2 mm     1.95e+06 N/m" in output
    assert "closest to its limit: x with tool weight, 15.1% of the range" in output
    assert f"wrote {tmp_path / 'sensor' / 'sensor.yaml'}" in output


def test_help_lists_the_command() -> None:
    result = runner.invoke(app, ["design-sensor", "--help"])
    assert result.exit_code == 0
    assert "--out" in result.output and "paper §5" in result.output


@pytest.mark.parametrize(
    ("replacements", "fragment", "column", "message"),
    [
        (
            [("    radius: 0.2 ", "    radius: 0.0 ")],
            "radius: 0.0",
            13,
            "springs.pattern.radius: Input should be greater than 0 (got 0.0)",
        ),
        (
            [("  targets: ", "  stiffness: {axial: -3.0e5, lateral: 1.5e5}\n  old_targets: ")],
            "stiffness: {axial",
            22,
            "springs.stiffness.axial: Input should be greater than 0 (got -300000.0)",
        ),
        (
            [("    ring_offset: 0.01 ", "    ring_offset: 0.0 ")],
            "ring_offset: 0.0",
            18,
            "springs.pattern.ring_offset: the two rings coincide (spring 4 on spring 1 at "
            "(0, 0, 0.2) m): give the rings a ring_offset h > 0 or turn the second ring",
        ),
        (
            [("[90.0, 210.0, 330.0]", "[90.0, 210.0, 450.0]")],
            "angles_deg:",
            31,
            "springs.pattern.angles_deg.2: spring 3 coincides with spring 1 at (-0.01, 0, 0.2) m",
        ),
        (
            [("  desired_force: [0.0, 0.0, 100.0]", "  desired_force: [0.0, 0.0, 3000.0]")],
            "desired_force:",
            3,
            "task.desired_force: the loads (weight + task) use 143% of the measurable range "
            "along z, more than the 80% allowed with task.margin 0.2",
        ),
        (
            [
                ("  desired_force: [0.0, 0.0, 100.0]", "  desired_force: [0.0, 0.0, 500.0]"),
                ("  lever_arm: [0.35, 0.0, 0.20]", "  lever_arm: [2.5, 0.0, 0.20]"),
            ],
            "lever_arm:",
            3,
            "task.lever_arm: the loads (weight + task) use 102% of the measurable range along β",
        ),
        (
            [("  mass: 60.0 ", "  mass: 600.0 ")],
            "mass: 600.0",
            9,
            "tool.mass: the loads (tool weight) use 151% of the measurable range along x",
        ),
        (
            [("  preload: 0.015 ", "  preload: 0.005 ")],
            "preload: 0.005",
            12,
            "springs.preload: spring 2 lifts off its seat within the measurable range: it needs "
            "more than 11.7 mm of preload (11.5 mm axial travel at full deflection + 0.196 mm "
            "nut travel), got 5 mm",
        ),
        (
            [("  max_compression: 0.030 ", "  max_compression: 0.020 ")],
            "max_compression: 0.020",
            20,
            "springs.max_compression: spring 2 is compressed by up to 26.7 mm within the "
            "measurable range, beyond its max_compression of 20 mm",
        ),
        (
            [("    max_tilt_torque: 200.0 ", "    max_tilt_torque: 2000.0 ")],
            "max_tilt_torque:",
            22,
            "springs.targets.max_tilt_torque: the design carries only 1267 N m about y (β) at "
            "its full range, below the target 2000 N m",
        ),
        (
            [
                (
                    "  rated_load: [",
                    "  stiffness: [4.0e5, 3.0e5, 3.0e5, 800.0, 400.0, 400.0]\n  rated_load: [",
                )
            ],
            "  stiffness: [4.0e5",
            3,
            "measurement_units.stiffness: along x one unit carries 400 N at its full deflection "
            "0.001, above its rated_load 300 N",
        ),
        (
            [("  targets: ", "  stiffness: {axial: 3.0e5, lateral: 1.5e5}\n  targets: ")],
            "springs:",
            1,
            "springs: give the stiffness exactly one way: stiffness or targets "
            "(got stiffness, targets)",
        ),
        (
            [("    include_units: false ", "    colour: red\n    include_units: false ")],
            "colour: red",
            5,
            "springs.targets.colour: unknown key (not a field of this section)",
        ),
    ],
)
def test_bad_input_is_located_and_exits_2(
    spec_variant: Variant,
    tmp_path: Path,
    replacements: list[tuple[str, str]],
    fragment: str,
    column: int,
    message: str,
) -> None:
    path, text = spec_variant(*replacements)
    code, output = run(path, tmp_path / "out")
    assert code == 2
    assert output.startswith(f"error: {path}:{line_of(text, fragment)}:{column}: {message}")
    assert not (tmp_path / "out").exists()  # nothing written for a bad spec


@pytest.mark.parametrize(
    ("positions", "lateral", "message"),
    [
        (
            "[[0.0, -0.2, 0.0], [0.0, 0.2, 0.0]]",
            "1.5e5",
            "springs.positions: the springs cannot carry load along β (torque about y): their "
            "stiffness is singular in that direction",
        ),
        (
            "[[0.0, 0.0, 0.2], [0.0, 0.17, -0.1], [0.0, -0.17, -0.1]]",
            "0.0",
            "springs.positions: the springs cannot carry load along y (force along y) (their "
            "lateral stiffness is 0)",
        ),
        (
            "[[0.0, 0.0, 0.2], [0.0, 0.17, -0.1], [0.0, 0.0, 0.2]]",
            "1.5e5",
            "springs.positions.2: spring 3 coincides with spring 1 at (0, 0, 0.2) m",
        ),
    ],
)
def test_explicit_positions_that_cannot_work(
    spec_variant: Variant, tmp_path: Path, positions: str, lateral: str, message: str
) -> None:
    start = "  pattern:\n"
    text = SHIPPED_SPEC.read_text(encoding="utf-8")
    pattern = text[text.index(start) : text.index("  targets:")]
    targets = text[text.index("  targets:") : text.index("  free_length:")]
    path, _ = spec_variant(
        (pattern, f"  positions: {positions}\n"),
        (targets, f"  stiffness: {{axial: 3.0e5, lateral: {lateral}}}\n"),
    )
    code, output = run(path, tmp_path / "out")
    assert code == 2
    assert f": {message}" in output.splitlines()[0]


def test_explicit_positions_are_designed(spec_variant: Variant, tmp_path: Path) -> None:
    text = SHIPPED_SPEC.read_text(encoding="utf-8")
    layout = text[text.index("  pattern:\n") : text.index("  free_length:")]
    positions = "[[0.0, 0.25, 0.0], [0.0, -0.25, 0.0], [0.0, 0.0, 0.25], [0.0, 0.0, -0.25]]"
    path, _ = spec_variant(
        (layout, f"  positions: {positions}\n  stiffness: {{axial: 2.0e5, lateral: 1.0e5}}\n")
    )
    code, output = run(path, tmp_path / "out")
    assert code == 0, output
    assert "4 springs parallel to x" in output
    assert "α            ±2°    2.543e+04 N m/rad" in output  # 4 r² syz + 429.7, r = 0.25 m
    assert (tmp_path / "out" / "layout.png").is_file()


def test_missing_spec_file_exits_2(tmp_path: Path) -> None:
    code, output = run(tmp_path / "nope.yaml", tmp_path / "out")
    assert (code, output.strip()) == (2, f"error: {tmp_path / 'nope.yaml'}: no such file")


def test_unwritable_output_exits_2(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    code, output = run(SHIPPED_SPEC, blocker)
    assert code == 2
    assert output == f"error: {blocker}: --out: exists and is not a directory\n"
