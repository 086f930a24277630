"""The fate of each packet on the slow interface (§2): delivered, lost or late.

The schedule of a whole run is drawn once, before the loop, from the run's seeded generator:
the same config and seed give the same packets lost, and nothing is drawn inside the loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fcctl.config.models import PacketConfig

#: Values of `PacketSchedule.status` (logged as InterfaceState.packet).
PACKET_ON_TIME, PACKET_LOST, PACKET_LATE = 0, 1, 2


@dataclass(frozen=True)
class PacketSchedule:
    """What happens to packet k, the segment sent in cycle k.

    Attributes:
        status: (n_cycles,) uint8, PACKET_* per packet.
        late_cycles: how many cycles a late packet arrives after its due time.
    """

    status: np.ndarray
    late_cycles: int

    @classmethod
    def none(cls, cycles: int) -> PacketSchedule:
        """Every packet on time."""
        return cls(np.zeros(cycles, dtype=np.uint8), 1)

    @classmethod
    def draw(cls, config: PacketConfig, cycles: int, rng: np.random.Generator) -> PacketSchedule:
        """The schedule of a run of `cycles` packets.

        Random losses: a two-state chain (Gilbert): from a delivered packet the next is lost
        with probability a, from a lost one with probability b = 1 − 1/burst_length, so that
        the long-run share is a / (1 − b + a) = loss_probability; independent losses are
        a = b = loss_probability. Then late_probability among the packets not lost. The fixed
        pattern (`lost`, `late`) is applied on top.
        """
        status = np.zeros(cycles, dtype=np.uint8)
        p = config.loss_probability
        if p > 0.0:
            if config.burst_length is None:
                a = b = p
            else:
                b = 1.0 - 1.0 / config.burst_length
                a = p * (1.0 - b) / (1.0 - p)
            draws = rng.random(cycles)
            lost = False
            for k in range(cycles):
                lost = bool(draws[k] < (b if lost else a))
                if lost:
                    status[k] = PACKET_LOST
        if config.late_probability > 0.0:
            late = rng.random(cycles) < config.late_probability
            status[late & (status == PACKET_ON_TIME)] = PACKET_LATE
        status[list(config.lost)] = PACKET_LOST
        status[list(config.late)] = PACKET_LATE
        return cls(status, config.late_cycles)

    def delay_cycles(self, k: int) -> int | None:
        """Extra cycles packet k is late (0 on time), None if it is lost."""
        status = self.status[k]
        if status == PACKET_LOST:
            return None
        return self.late_cycles if status == PACKET_LATE else 0
