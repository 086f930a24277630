"""Quantities derived from several sections, and the config with them written in."""

from __future__ import annotations

import math
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from fcctl.config.experiment import ExperimentConfig


def servo_time_constant(config: ExperimentConfig) -> float:
    """The robot's servo time constant τ = 1/(2π bandwidth) [s] (§2: "robot time constants")."""
    return 1.0 / (2.0 * math.pi * config.robot.servo.bandwidth)


def horizon_from_time_constants(config: ExperimentConfig) -> int | None:
    """Segment length [cycles] for `interface.horizon_time_constants`, rounded up; None if
    the horizon is given in cycles."""
    interface = config.interface
    if interface.horizon_time_constants is None:
        return None
    cycles = interface.horizon_time_constants * servo_time_constant(config) / interface.period
    if not cycles < sys.maxsize:  # an absurd bandwidth or period: no overflow, a huge segment
        return sys.maxsize
    return max(1, math.ceil(cycles - 1e-9))


def resolve_derived(config: ExperimentConfig) -> ExperimentConfig:
    """The config with derived values written in: horizon_cycles from horizon_time_constants.

    Loading the result again derives the same values, so the resolved config round-trips.
    """
    cycles = horizon_from_time_constants(config)
    if cycles is None or cycles == config.interface.horizon_cycles:
        return config
    interface = config.interface.model_copy(update={"horizon_cycles": cycles})
    return config.model_copy(update={"interface": interface})


def interface_cycles(config: ExperimentConfig) -> int:
    """Number of interface cycles of the run (the last one may be shorter); `sys.maxsize` for
    absurd durations and steps (which the memory budget refuses) instead of an overflow."""
    steps, ratio = (
        config.task.duration / config.plant.step,
        config.interface.period / config.plant.step,
    )
    if not (steps < sys.maxsize and ratio < sys.maxsize):
        return sys.maxsize
    return -(-round(steps) // max(1, round(ratio)))
