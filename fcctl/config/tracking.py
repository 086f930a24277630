"""The `tracking` section: measurement of a moving object's position."""

from __future__ import annotations

from pydantic import Field

from fcctl.schema import Model, NonNegative, Positive


class TrackingConfig(Model):
    """Vision or distance measurement of the object position (§2): a moving car body.

    A measurement of the object's displacement (world frame) is taken every `period` and
    reaches the controller `delay` later. The controller filters the measurements (an α-β
    tracker: position and velocity, no lag at constant velocity) and moves the reference with
    the estimate; with `controller.extrapolation: deviation` it carries the estimate forward
    over the measurement's age and over the segment with the estimated velocity.
    """

    enabled: bool = Field(False, description="the reference follows the measured object")
    period: Positive = Field(0.02, description="a new measurement this often [s]")
    delay: NonNegative = Field(0.0, description="age of a measurement when it arrives [s]")
    noise_std: NonNegative = Field(0.0, description="white noise σ per axis [m]")
    filter_time_constant: Positive = Field(
        0.1,
        description="α-β tracker: α = 1 − exp(−period/τ), β = α²/(2 − α) (Benedict-Bordner) "
        "[s]; the reference moves by α times each surprise, so a heavy tool is not jerked",
    )
