"""The shipped studies of configs/sweeps/ load, and sweep what they say."""

from __future__ import annotations

from fcctl.sweeps import load_sweep
from tests.conftest import CONFIGS

STUDY_METRICS = ["desired_beta_drift_mrad", "desired_x_drift_mm", "normal_force_final_error"]


def test_drift_vs_friction() -> None:
    sweep = load_sweep(CONFIGS / "sweeps" / "drift_vs_friction.yaml")
    assert sweep.spec.metrics == STUDY_METRICS
    assert sweep.resolved["stages"] == ["none", "4.2", "4.3", "4.4"]
    values = sorted({r.values[0][1] for r in sweep.runs})
    assert values[0] == 0.02 and values[-1] == 0.3 and len(values) == 8
    assert {r.config.contact.friction.coefficient for r in sweep.runs} == set(values)
    assert {r.config.task.duration for r in sweep.runs} == {12.0}
    assert {r.config.contact.type for r in sweep.runs} == {"point_surface"}


def test_drift_vs_lever_arm() -> None:
    sweep = load_sweep(CONFIGS / "sweeps" / "drift_vs_lever_arm.yaml")
    assert sweep.spec.metrics == STUDY_METRICS
    values = sorted({r.values[0][1] for r in sweep.runs})
    assert values == [0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5]
    assert {r.config.tool.tcp_offset for r in sweep.runs} == {(x, 0.0, 0.2) for x in values}
