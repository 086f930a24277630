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


def test_robustness() -> None:
    """One model error at a time: the first point is the exact model (every run's model the
    plant's), each other point differs from it in one value of `controller_model`."""
    sweep = load_sweep(CONFIGS / "sweeps" / "robustness.yaml")
    assert sweep.spec.metrics == ["normal_force_final_error", *STUDY_METRICS[:2]]
    assert sweep.resolved["stages"] == ["none", "4.2", "4.3", "4.4"]
    assert len(sweep.runs) == 34 * 4
    exact = sweep.runs[0].config.controller_model
    assert sweep.runs[0].values == (("controller_model", {}),)
    assert exact == type(exact)()  # the defaults: the plant's values
    for run in sweep.runs[4:]:
        model = run.config.controller_model.model_dump()
        default = exact.model_dump()
        changed = [
            (section, key)
            for section in ("sensor", "tool")
            for key in default[section]
            if model[section][key] != default[section][key]
        ]
        assert len(changed) == 1, (run.values, changed)
    approach = {
        (r.config.task.approach.distance, r.config.task.approach.overtravel) for r in sweep.runs
    }
    assert approach == {(0.008, 0.010)}
