"""Sweep specs: located errors for bad input, and deterministic generation of the runs."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import pytest

from fcctl.errors import ConfigError
from fcctl.sweeps import available_metrics, load_sweep

from .conftest import METRICS, SHORT

Write = Callable[[str], Path]


def _error(path: Path) -> str:
    with pytest.raises(ConfigError) as info:
        load_sweep(path)
    return str(info.value)


def test_unknown_config_path_is_located_at_the_axis(write_spec: Write) -> None:
    spec = write_spec(
        f"""base: BASE
overrides: {{{SHORT}}}
axes:
  - path: contact.fricton.coefficient
    values: [0.1, 0.2]
metrics: {METRICS}
"""
    )
    message = _error(spec)
    assert message.startswith(
        f"{spec}:4:11: contact.fricton.coefficient: unknown key 'fricton' in contact (fields: "
    ), message
    assert "friction" in message


def test_bad_axis_value_is_located_at_that_value(write_spec: Write) -> None:
    spec = write_spec(
        f"""base: BASE
overrides: {{{SHORT}}}
axes:
  - path: contact.friction.coefficient
    values: [0.1, -0.2, abc]
metrics: {METRICS}
"""
    )
    lines = _error(spec).splitlines()
    assert lines[0].startswith(f"{spec}:5:19: contact.friction.coefficient: Input should be"), lines
    assert "greater than or equal to 0" in lines[0]
    assert lines[1].startswith(f"{spec}:5:25: contact.friction.coefficient: Input should be"), lines
    assert "valid number" in lines[1]


def test_unknown_metric_is_located_and_lists_the_known_ones(write_spec: Write) -> None:
    spec = write_spec(
        """axes: [{path: contact.friction.coefficient, values: [0.1]}]
metrics:
  - desired_beta_drift_mrad
  - beta_drift
"""
    )
    message = _error(spec)
    assert message.startswith(f"{spec}:4:5: metrics.1: unknown metric 'beta_drift'"), message
    assert "desired_beta_drift_mrad" in message  # the list of what there is


@pytest.mark.parametrize(
    ("range_text", "expected"),
    [
        ("{start: 0.3, stop: 0.1, step: 0.1}", "stop (0.1) is below start (0.3)"),
        (
            "{start: 0.1, stop: 0.3, num: 3, step: 0.1}",
            "give exactly one of num (linspace) or step",
        ),
        ("{start: 0.1, stop: 0.3, num: 0}", "Input should be greater than or equal to 1"),
    ],
)
def test_bad_range_is_located(write_spec: Write, range_text: str, expected: str) -> None:
    spec = write_spec(
        f"""axes:
  - path: contact.friction.coefficient
    range: {range_text}
metrics: {METRICS}
"""
    )
    message = _error(spec)
    assert message.startswith(f"{spec}:3:"), message  # the range, or its offending key
    assert "axes.0.range" in message and expected in message


def test_axis_with_two_sources_and_bad_keep_are_located(write_spec: Write) -> None:
    spec = write_spec(
        f"""axes:
  - path: seed
    values: [1]
    random: {{low: 0, high: 1, count: 2, seed: 0}}
metrics: {METRICS}
keep: everything
"""
    )
    message = _error(spec)
    assert f"{spec}:2:11: axes.0.path: sweep seeds with `seeds:`" in message
    assert f"{spec}:6:7: keep: Input should be 'metrics' or 'runs'" in message


def test_cross_field_problem_of_a_point_names_the_point(write_spec: Write) -> None:
    spec = write_spec(
        f"""base: BASE
axes:
  - path: task.duration
    values: [1.0, 0.1]
metrics: {METRICS}
"""
    )
    message = _error(spec)
    assert "controller.tare.duration: must be shorter than task.duration" in message
    assert "(at task.duration=0.1)" in message


def test_grid_generation_order_count_and_list_index(write_spec: Write) -> None:
    spec = write_spec(
        f"""base: BASE
overrides: {{{SHORT}}}
stages: [none, 4.2]
axes:
  - path: contact.friction.coefficient
    range: {{start: 0.1, stop: 0.3, step: 0.1}}
  - path: tool.tcp_offset.0
    values: [0.3, 0.4]
seeds: 2
metrics: {METRICS}
"""
    )
    sweep = load_sweep(spec)
    assert len(sweep.runs) == 3 * 2 * 2 * 2
    # the last axis varies fastest, then seeds, then stages
    first = sweep.runs[:5]
    assert [r.values for r in first[:4]] == [
        (("contact.friction.coefficient", 0.1), ("tool.tcp_offset.0", 0.3))
    ] * 4
    assert [(r.seed, r.stage) for r in first[:4]] == [
        (0, "none"),
        (0, "4.2"),
        (1, "none"),
        (1, "4.2"),
    ]
    assert first[4].values[1] == ("tool.tcp_offset.0", 0.4)
    assert [v for v, *_ in {r.values[0][1]: 0 for r in sweep.runs}.items()] == [0.1, 0.2, 0.3]
    run = first[4]
    assert run.config.tool.tcp_offset == (0.4, 0.0, 0.2)  # only x changed
    assert run.config.contact.friction.coefficient == 0.1
    assert run.config.task.duration == 1.0
    assert run.config.controller.stage == "none"
    assert [r.index for r in sweep.runs] == list(range(len(sweep.runs)))
    assert len({r.run_id for r in sweep.runs}) == len(sweep.runs)


def test_ids_and_random_draws_are_deterministic(write_spec: Write, tmp_path: Path) -> None:
    text = f"""base: BASE
overrides: {{{SHORT}}}
axes:
  - path: sensor.bias.4
    random: {{low: -1.0e-4, high: 1.0e-4, count: 4, seed: 7}}
  - path: contact.friction.coefficient
    random: {{low: 0.01, high: 1.0, count: 4, seed: 7, log: true}}
combine: zip
seeds: [3, 5]
metrics: {METRICS}
"""
    a = load_sweep(write_spec(text))
    cwd = os.getcwd()
    try:
        os.chdir(tmp_path.parent)  # the same spec loaded from elsewhere: same runs
        b = load_sweep(write_spec(text, "again.yaml"))
    finally:
        os.chdir(cwd)
    assert [(r.run_id, r.values) for r in a.runs] == [(r.run_id, r.values) for r in b.runs]
    assert len(a.runs) == 4 * 2
    bias = [r.values[0][1] for r in a.runs[::2]]
    friction = [r.values[1][1] for r in a.runs[::2]]
    assert all(-1e-4 <= v < 1e-4 for v in bias) and len(set(bias)) == 4
    assert all(0.01 <= v < 1.0 for v in friction) and len(set(friction)) == 4
    assert [r.seed for r in a.runs[:2]] == [3, 5]
    assert a.runs[0].config.sensor.bias[4] == bias[0]
    other = load_sweep(write_spec(text.replace("seed: 7, log", "seed: 8, log"), "other.yaml"))
    assert [r.values[1][1] for r in other.runs[::2]] != friction


def test_index_into_a_value_that_is_not_a_list_is_located(write_spec: Write) -> None:
    spec = write_spec(
        f"""overrides:
  contact.friction.coefficient.1: 0.2
metrics: {METRICS}
"""
    )
    message = _error(spec)
    assert message.startswith(f"{spec}:2:3: contact.friction.coefficient: is not a section"), (
        message
    )


def test_zip_needs_equal_lengths(write_spec: Write) -> None:
    spec = write_spec(
        f"""axes:
  - {{path: contact.friction.coefficient, values: [0.1, 0.2]}}
  - {{path: tool.tcp_offset.0, values: [0.3]}}
combine: zip
metrics: {METRICS}
"""
    )
    assert "zip needs axes of equal length" in _error(spec)


def test_available_metrics_have_the_studys_names() -> None:
    names = available_metrics()
    for name in (
        "desired_beta_drift_mrad",
        "desired_x_drift_mm",
        "normal_force_final_error",
        "force_error_rms_N",
        "peak_normal_force_N",
        "saturated_readings_per_axis.beta",
    ):
        assert name in names
    assert "status" not in names and "timing.wall_s" not in names
