"""The `interface` section: the slow robot interface, its predictive segment and its packets."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from fcctl.schema import Finite, Integer, Model, Positive

Probability = Annotated[Finite, Field(ge=0.0, lt=1.0)]
PacketIndices = tuple[Annotated[Integer, Field(ge=0)], ...]


class PacketConfig(Model):
    """Lost and late packets on the interface (§2); drawn from the run's seeded generator.

    Packet k is the segment the controller sends at t = k·T0. A lost packet never arrives; a
    late one arrives `late_cycles` after its due time (and is dropped if a newer segment has
    arrived by then). Either way the robot keeps executing the segment it has: its knots go
    on into the future, so the command continues without a jump. Random losses are
    independent, or come in bursts (a two-state Gilbert model: a loss is followed by another
    with probability 1 − 1/burst_length) with the same long-run share `loss_probability`.
    """

    loss_probability: Probability = Field(0.0, description="long-run share of lost packets")
    burst_length: Annotated[Finite, Field(ge=1.0)] | None = Field(
        None,
        description="mean number of consecutive lost packets; null: independent losses "
        "(mean burst 1/(1 − loss_probability))",
    )
    late_probability: Probability = Field(
        0.0, description="share of the packets not lost that arrive late"
    )
    late_cycles: Annotated[Integer, Field(ge=1)] = Field(
        1, description="a late packet arrives this many cycles after its due time"
    )
    lost: PacketIndices = Field((), description="fixed pattern: packets (cycle indices) lost")
    late: PacketIndices = Field((), description="fixed pattern: packets (cycle indices) late")

    @model_validator(mode="after")
    def _consistent(self) -> PacketConfig:
        p, burst = self.loss_probability, self.burst_length
        if burst is not None and p > 0.0 and burst < p / (1.0 - p):
            raise ValueError(
                f"loss_probability {p} needs bursts of mean length at least p / (1 − p) = "
                f"{p / (1.0 - p):.3g} packets (burst_length is {burst})"
            )
        both = sorted(set(self.lost) & set(self.late))
        if both:
            raise ValueError(f"packets {both} are listed both as lost and as late")
        return self

    @property
    def active(self) -> bool:
        """True if any packet can be lost or late."""
        return bool(self.loss_probability or self.late_probability or self.lost or self.late)


class InterfaceConfig(Model):
    """The slow robot interface: period T0, latency and the predictive segment (§2)."""

    period: Positive = Field(0.010, description="interface period T0 [s]")
    latency_cycles: Annotated[Integer, Field(ge=0)] = Field(
        1, description="cycles between the controller's send and the robot's use"
    )
    horizon_cycles: Annotated[Integer, Field(ge=1)] = Field(
        8, description="length of the predictive trajectory segment [T0]"
    )
    horizon_time_constants: Positive | None = Field(
        None,
        description="segment length in servo time constants τ = 1/(2π robot.servo.bandwidth) "
        "instead; rounded up to whole cycles, it sets horizon_cycles",
    )
    packets: PacketConfig = PacketConfig()
