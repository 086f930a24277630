"""The docs' claims about design choices, each a switch of the config and shown by a run with
an oscillation metric (issue 13, requirement 6).

Metrics, over the hold (from `hold_start_s` to the end, 6 s runs):

- `ripple`: the mean peak-to-peak of the contact force within each 10 ms interface period
  [N]: a sawtooth at the interface rate shows here;
- `swing`: the standard deviation of the per-period mean force, relative to f_d: a loop that
  is unstable (a limit cycle with the tool bouncing off the hub) has a swing of the order of
  f_d, a stable one of a percent;
- `flips`: the share of interface cycles at which the cycle-to-cycle step of the desired x
  changes sign: an oscillation at the Nyquist rate of the 10 ms loop flips at every cycle
  (1.0), sensor noise about half of them (0.5).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import fcctl

DURATION = 6.0


def _hold(config: str, stage: str, **overrides: Any) -> dict[str, float]:
    overrides = {"task.duration": DURATION, **overrides}
    run = fcctl.simulate(config, stage=stage, overrides=overrides, check=False)
    metrics, record = run[stage].metrics, run[stage].signals.record
    assert metrics["status"] == "complete"
    held = record.plant_time >= metrics["hold_start_s"]
    force = -record.contact_wrench_tcp[held, 2]
    periods = force[: len(force) - len(force) % 10].reshape(-1, 10)
    cycles = record.controller_time >= metrics["hold_start_s"]
    steps = np.diff(record.desired_pose[cycles, 0])
    return {
        "ripple": float(np.mean(periods.max(axis=1) - periods.min(axis=1))),
        "swing": float(np.std(periods.mean(axis=1)) / metrics["desired_normal_force_N"]),
        "flips": float(np.mean(np.sign(steps[1:]) != np.sign(steps[:-1]))),
        "force": metrics["normal_force_final_mean_N"] / metrics["desired_normal_force_N"],
    }


def test_a_plain_hold_segment_makes_a_sawtooth_at_the_interface_rate_while_the_pose_moves() -> None:
    """`controller.segment: hold` (the desired pose repeated at every knot) against the
    predicted segment (the smoothing's own response): while the desired pose moves (stage
    `none`, which drifts), each segment ends where the next begins with another slope, and the
    heavy tool is shaken at 100 Hz: the ripple within a period grows several-fold (measured:
    18 N against 3.3 N peak to peak, docs/paper-notes.md). With the desired pose at rest
    (stage 4.4) the two segments are the same."""
    predicted = _hold("paper/point_surface", "none")
    hold = _hold("paper/point_surface", "none", **{"controller.segment": "hold"})
    assert hold["ripple"] > 3.0 * predicted["ripple"]
    assert hold["ripple"] > 10.0  # N, peak to peak within a 10 ms period
    at_rest = _hold("paper/point_surface", "4.4", **{"controller.segment": "hold"})
    assert at_rest["ripple"] < 2.0


@pytest.mark.parametrize("stage", ["4.3", "4.4"])
def test_28_to_30_on_the_raw_desired_pose_do_not_oscillate(stage: str) -> None:
    """`controller.compensation_input: raw` applies the stage's revision to the raw desired
    pose, before the smoothing, as the paper's wording reads. With the band inputs low-passed
    (as both variants have them) this neither oscillates at the Nyquist rate nor changes the
    force by more than 3 %: the claim the docs made (that it oscillates) does not hold and is
    gone from them; the revision of the smoothed pose stays the default."""
    smoothed = _hold("paper/point_surface", stage)
    raw = _hold("paper/point_surface", stage, **{"controller.compensation_input": "raw"})
    for variant in (smoothed, raw):
        assert variant["flips"] < 0.7  # noise flips about half the steps; Nyquist: all
        assert variant["swing"] < 0.02
    assert raw["force"] == pytest.approx(smoothed["force"], rel=0.03)


@pytest.mark.parametrize(
    ("config", "stage", "unstable", "stable"),
    [
        ("examples/full_contact", "none", 0.03, 0.04),
        ("paper/point_surface", "4.4", 0.04, 0.06),
    ],
)
def test_the_smoothing_time_constant_has_a_stability_limit(
    config: str, stage: str, unstable: float, stable: float
) -> None:
    """`controller.filter_time_constant` τ: with the 10 ms interface, its one cycle of latency
    and the servo's lag, a τ of 0.03 s (full contact) or 0.04 s (point-surface contact) turns
    the force loop into a limit cycle, the tool bouncing off the hub (swing of the order of
    f_d); a τ one step longer holds the force within a percent or two."""
    assert _hold(config, stage, **{"controller.filter_time_constant": unstable})["swing"] > 0.5
    assert _hold(config, stage, **{"controller.filter_time_constant": stable})["swing"] < 0.03
