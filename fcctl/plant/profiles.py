"""Shapes of the object in time and space: the conveyor's speed profile and a surface step.

Both are evaluated once per plant step on Python floats (numpy's per-call overhead would
dominate at 1 kHz), with the parameters of their configuration sections, as their compiled
twins in fcctl/csrc/plant.cpp.
"""

from __future__ import annotations

from fcctl.config.models import ConveyorConfig, SurfaceStepConfig
from fcctl.motion import minimum_jerk, minimum_jerk_integral


class ConveyorProfile:
    """Speed fraction σ(t) ∈ [0, 1] of a conveyor and the distance ∫σ dt [s] it has covered;
    the object moves by `velocity` × distance.

    constant: one minimum-jerk ramp up at `start`, then full speed. stop_and_go: cycles of
    ramp up, cruise, ramp down (each ramp `ramp_duration`, together `run_duration`) and a
    stand-still of `stop_duration`.
    """

    def __init__(self, config: ConveyorConfig) -> None:
        self.config = config
        self.stop_and_go = config.profile == "stop_and_go"
        self.cycle = config.run_duration + config.stop_duration
        self.per_cycle = config.run_duration - config.ramp_duration  # distance of one run

    def speed(self, t: float) -> float:
        """σ(t), the fraction of full speed [-]."""
        cfg = self.config
        tau = t - cfg.start
        if tau <= 0.0:
            return 0.0
        r, run = cfg.ramp_duration, cfg.run_duration
        if not self.stop_and_go:
            return 1.0 if r == 0.0 or tau >= r else minimum_jerk(tau / r)
        tau %= self.cycle
        if tau >= run:
            return 0.0
        if r > 0.0 and tau < r:
            return minimum_jerk(tau / r)
        if r > 0.0 and tau > run - r:
            return minimum_jerk((run - tau) / r)
        return 1.0

    def distance(self, t: float) -> float:
        """∫₀ᵗ σ dt [s]."""
        cfg = self.config
        tau = t - cfg.start
        if tau <= 0.0:
            return 0.0
        r, run = cfg.ramp_duration, cfg.run_duration
        if not self.stop_and_go:
            return tau - 0.5 * r if r == 0.0 or tau >= r else r * minimum_jerk_integral(tau / r)
        cycles, tau = divmod(tau, self.cycle)
        covered = cycles * self.per_cycle
        if tau >= run:
            return covered + self.per_cycle
        if r > 0.0 and tau < r:
            return covered + r * minimum_jerk_integral(tau / r)
        if r > 0.0 and tau > run - r:  # the slow-down mirrors the speed-up
            return covered + self.per_cycle - r * minimum_jerk_integral((run - tau) / r)
        return covered + 0.5 * r + (tau - r)


class SurfaceStep:
    """Height h(u) of the surface toward the tool along a tangential object axis u, and its
    slope: 0 before `position`, `height` after `position + width`, a cubic (C¹) edge between.
    """

    def __init__(self, config: SurfaceStepConfig) -> None:
        self.config = config
        self.axis = 0 if config.axis == "x" else 1

    def height_and_slope(self, u: float) -> tuple[float, float]:
        """h(u) [m] and dh/du [-]."""
        cfg = self.config
        height, width = cfg.height, cfg.width
        s = (u - cfg.position) / width
        if s <= 0.0:
            return 0.0, 0.0
        if s >= 1.0:
            return height, 0.0
        return height * s * s * (3.0 - 2.0 * s), height * 6.0 * s * (1.0 - s) / width
