"""Bad input to the §2 features (interface, moving objects, impedance, feed-forward, direct
control) and to `fcctl compare` through the command line: exit 2, located messages."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fcctl.cli import app

runner = CliRunner()
CONFIGS = Path(__file__).resolve().parent.parent / "configs"
PRESSING = str(CONFIGS / "section2" / "pressing.yaml")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--set", "interface.period=0"],
            "--set interface.period=0: interface.period: Input should be greater than 0",
        ),
        (
            ["--set", "interface.period=-0.01"],
            "--set interface.period=-0.01: interface.period: Input should be greater than 0",
        ),
        (
            [PRESSING, "--set", "interface.horizon_time_constants=0.5"],
            "interface.latency_cycles: (1) must be shorter than the segment, "
            "horizon_time_constants (0.5 τ with τ = 13.3 ms: 1 cycle(s) of 10 ms)",
        ),
        (
            ["--set", "interface.latency_cycles=8"],
            "--set interface.latency_cycles=8: interface.latency_cycles: (8) must be shorter "
            "than the segment, horizon_cycles (8)",
        ),
        (
            ["--set", "interface.packets.late=[10]", "--set", "interface.packets.late_cycles=7"],
            "interface.packets.late_cycles: (7) with latency_cycles (1) must be shorter than "
            "the segment, horizon_cycles (8): a late packet would arrive after its own segment",
        ),
        (
            ["--set", "interface.packets.lost=[1200]"],
            "interface.packets.lost: packets [1200] are beyond the run's last cycle (1199",
        ),
        (
            [
                "--set",
                "interface.packets.loss_probability=0.6",
                "--set",
                "interface.packets.burst_length=1",
            ],
            "interface.packets: loss_probability 0.6 needs bursts of mean length at least",
        ),
        (
            [
                "--set",
                "controller.impedance.enabled=true",
                "--set",
                "controller.impedance.stiffness=[1, 1, 0, 1, 1, 1]",
            ],
            "controller.impedance: K, D, M make the least-squares problem of eq. (1)-(3) "
            "singular: z: K = D = M = 0 leaves ʳx_d free",
        ),
        (
            ["--set", "controller.type=direct", "--set", "controller.stage=4.4"],
            "controller.stage: stage 4.4 revises a desired pose (§4); the direct controller",
        ),
        (
            ["--set", "controller.type=direct", "--set", "controller.direct.phase_margin=80"],
            "controller.direct.phase_margin: (80°) plus the PI zero's phase",
        ),
        (
            [
                "--set",
                "contact.type=full",
                "--set",
                "contact.surface_step={height: 0.001, position: 0.0}",
            ],
            "contact.surface_step: a step in the surface needs a point contact",
        ),
        (
            [
                "--set",
                "contact.object.velocity=[0.1, 0, 0]",
                "--set",
                "contact.object.conveyor={velocity: [0.1, 0, 0]}",
            ],
            "contact.object: give the motion one way",
        ),
        (
            ["--set", "tracking.enabled=true", "--set", "tracking.period=0.0105"],
            "tracking.period: must be a whole multiple of plant.step",
        ),
    ],
)
def test_bad_feature_input_exits_2_with_a_located_message(args, message, tmp_path) -> None:
    out = tmp_path / "run"
    result = runner.invoke(app, ["simulate", *args, "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert message in result.output
    assert "Traceback" not in result.output
    assert not out.exists()


def test_a_located_error_in_a_config_file_names_its_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"extends: {PRESSING}\ninterface:\n  period: 0.0\n")
    result = runner.invoke(app, ["validate", str(bad)])
    assert result.exit_code == 2
    assert f"{bad}:3:11: interface.period: Input should be greater than 0" in result.output


def _spec(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "spec.yaml"
    path.write_text(f"name: t\nbase: {PRESSING}\n" + body)
    return path


@pytest.mark.parametrize(
    ("body", "message"),
    [
        (
            "variants: [{name: a}]\nmetrics: [no_such_metric]\n",
            "spec.yaml:4:11: metrics.0: unknown metric 'no_such_metric'",
        ),
        (
            "variants: [{name: a}, {name: a}]\nmetrics: [force_error_rms_N]\n",
            "variant name 'a' appears more than once",
        ),
        (
            "variants: [{name: a}]\nmetrics: [force_error_rms_N]\n"
            "contrasts: [{name: c, a: a, b: nope}]\n",
            "contrast 'c': no variant named 'nope'",
        ),
        (
            "variants:\n  - name: a\n    overrides:\n      interface.period: -1\n"
            "metrics: [force_error_rms_N]\n",
            "spec.yaml:6:7: interface.period: Input should be greater than 0 (got -1) (variant a)",
        ),
        (
            "variants: [{name: a}]\nmetrics: [force_error_rms_N]\n"
            "axis: {path: interface.period, values: [0.01, 0]}\n",
            "spec.yaml:5:47: interface.period: Input should be greater than 0 (got 0) "
            "(variant a, interface.period = 0)",
        ),
    ],
)
def test_a_bad_comparison_spec_exits_2_with_a_located_message(body, message, tmp_path) -> None:
    out = tmp_path / "cmp"
    result = runner.invoke(app, ["compare", str(_spec(tmp_path, body)), "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert message in result.output
    assert not out.exists()


def test_compare_runs_prints_the_table_and_plots(tmp_path: Path) -> None:
    spec = _spec(
        tmp_path,
        "overrides: {task.duration: 1.2}\n"
        "variants: [{name: predictive}, {name: direct, overrides: {controller.type: direct}}]\n"
        "metrics: [peak_normal_force_N, interface.packets_sent]\n"
        "contrasts: [{name: c, a: predictive, b: direct}]\n",
    )
    out = tmp_path / "cmp"
    result = runner.invoke(
        app, ["compare", str(spec), "--out", str(out), "--workers", "1", "--plot"]
    )
    assert result.exit_code == 0, result.output
    assert "variant     status    peak_normal_force_N  interface.packets_sent" in result.output
    assert "contrast c: predictive better" in result.output
    summary = json.loads((out / "summary.json").read_text())
    assert [row[0] for row in summary["table"]["rows"]] == ["predictive", "direct"]
    assert [row[-1] for row in summary["table"]["rows"]] == [120, 120]
    assert (out / "t_metrics.png").is_file() and (out / "t_time.pdf").is_file()
