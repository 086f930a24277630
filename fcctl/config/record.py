"""What a run of a config records, and whether that fits in memory.

A stage keeps its whole record in memory (`fcctl.signals.StageRecord`: one row per interface
cycle, one per plant step) and encodes its logs from it at the end. A run whose record does
not fit dies in a MemoryError long after it started, so validation estimates the memory a
stage needs and refuses a config beyond the budget, at `task.duration`:

    estimate = WRITE_FACTOR × (bytes per cycle × cycles + bytes per plant step × steps)

The budget is `DEFAULT_BUDGET` (2 GiB) or the environment variable `FCCTL_MEMORY_BUDGET`
(`4G`, `512M`, `1.5GiB` or a number of bytes): a limit of the machine, not of the experiment.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING

from fcctl.errors import ConfigError
from fcctl.schema import format_bytes
from fcctl.signals import CONTROLLER, PLANT, SIGNALS

if TYPE_CHECKING:
    from fcctl.config.experiment import ExperimentConfig

#: The environment variable that sets the memory budget of a stage.
BUDGET_VARIABLE = "FCCTL_MEMORY_BUDGET"
DEFAULT_BUDGET = 2 << 30
#: Memory a stage needs at its end, in records: the record itself and the log messages
#: encoded from it (`fcctl.logs.writer` holds every topic's messages before writing them).
#: Measured 3.3-4.8 for the two shipped experiments tests/config/test_record.py runs (the
#: growth from a 6 s to a 12 s stage, by tracemalloc; 3.4-5.7 over all of them from 2 s to
#: 6 s before the writer compressed chunks on several threads).
WRITE_FACTOR = 6.0

_UNITS = {"": 1, "k": 1 << 10, "m": 1 << 20, "g": 1 << 30, "t": 1 << 40}


def record_groups(config: ExperimentConfig) -> frozenset[str]:
    """The optional record groups (and log topics) a config's features produce."""
    groups = set()
    if config.interface.packets.active or config.controller.type == "direct":
        groups.add("interface")
    if config.contact.object.moves or config.tracking.enabled:
        groups.add("object")
    if config.tracking.enabled:
        groups.add("tracking")
    if config.controller.impedance.enabled:
        groups.add("impedance")
    if config.controller.force_feedforward:
        groups.add("feedforward")
    return frozenset(groups)


@dataclass(frozen=True)
class RecordSize:
    """The size of a stage's record: bytes per sample and samples, per rate."""

    cycle_bytes: int
    cycles: float
    step_bytes: int
    steps: float

    @property
    def record_bytes(self) -> float:
        return self.cycle_bytes * self.cycles + self.step_bytes * self.steps

    @property
    def estimate(self) -> float:
        """Memory the stage needs at its end [bytes] (`WRITE_FACTOR` records)."""
        return WRITE_FACTOR * self.record_bytes


def record_size(config: ExperimentConfig, joint_count: int) -> RecordSize:
    """The record of one stage of `config` on an arm of `joint_count` joints."""
    groups = record_groups(config)
    per_rate = {CONTROLLER: 0, PLANT: 0}
    for signal in SIGNALS:
        if signal.group is None or signal.group in groups:
            values = math.prod(signal.sample_shape(joint_count))
            per_rate[signal.rate] += values * signal.dtype.itemsize
    # In floats: absurd durations and steps give huge (or infinite) counts, not an overflow.
    steps = config.task.duration / config.plant.step
    cycles = steps / max(1.0, config.interface.period / config.plant.step)
    return RecordSize(per_rate[CONTROLLER], cycles, per_rate[PLANT], steps)


def memory_budget() -> int:
    """The memory budget of a stage [bytes]: `FCCTL_MEMORY_BUDGET`, else `DEFAULT_BUDGET`.

    Raises:
        ConfigError: the variable is set but is not a size, located at the variable.
    """
    raw = os.environ.get(BUDGET_VARIABLE, "").strip()
    if not raw:
        return DEFAULT_BUDGET
    match = re.fullmatch(r"(\d+(?:\.\d+)?)\s*([kmgt]?)(?:i?b)?", raw, re.IGNORECASE)
    if match is None or float(match[1]) <= 0:
        raise ConfigError.single(
            BUDGET_VARIABLE,
            f"expected a memory size such as 4G, 512M or 1000000000 (bytes), got {raw!r}",
        )
    return int(float(match[1]) * _UNITS[match[2].lower()])


def budget_problem(config: ExperimentConfig, joint_count: int) -> str | None:
    """Why a stage of `config` would not fit the memory budget; None if it fits."""
    size = record_size(config, joint_count)
    budget = memory_budget()
    if size.estimate <= budget:
        return None
    return (
        f"a stage of {config.task.duration:g} s needs about {format_bytes(size.estimate)} of "
        f"memory ({size.cycle_bytes} bytes × {size.cycles:.4g} cycles + {size.step_bytes} bytes "
        f"× {size.steps:.4g} plant steps of record, ×{WRITE_FACTOR:g} with its encoded logs), "
        f"beyond the budget of {format_bytes(budget)}: shorten the task, or raise "
        f"{BUDGET_VARIABLE} if the machine has the memory"
    )
