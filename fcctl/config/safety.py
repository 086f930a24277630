"""The `safety` section: the limits the safety supervisor holds a real robot to.

The supervisor (fcctl/drivers/supervisor.py) stands between the controller and every robot
driver; a limit exceeded ramps the command to a hold within `ramp_time` and ends the run as
failed. The defaults are conservative, for commissioning a force-controlled cell: each one is
far from what the paper's experiments need and close to what a careful integrator would allow
on the first contact with a part (docs/real-robots.md, "Safety limits", gives the reasons).
Simulations do not use the section.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from fcctl.schema import Model, Positive, Real

#: A share of the sensor's range: more than nothing, at most all of it.
RangeShare = Annotated[Real, Field(gt=0.0, le=1.0, allow_inf_nan=False)]


class SafetyConfig(Model):
    """Limits of the safety supervisor, SI units; per robot cycle means per answer the robot
    executes (4 or 12 ms)."""

    correction_speed: Positive = Field(
        0.25,
        description="tcp translation per robot cycle, as a speed [m/s] (×cycle: 1 mm at 4 ms, "
        "3 mm at 12 ms); ISO 10218-1's reduced speed",
    )
    correction_angular_speed: Positive = Field(
        0.5,
        description="tcp rotation per robot cycle, as a speed [rad/s] (2 mrad at 4 ms)",
    )
    max_deviation: Positive = Field(
        0.02, description="tcp translation from the programmed reference pose [m]"
    )
    max_rotation_deviation: Positive = Field(
        0.1, description="tcp rotation from the programmed reference pose [rad]"
    )
    max_force: Positive | None = Field(
        None,
        description="force the sensor measures beyond its free-space load [N]; null: four "
        "times the desired force (the paper's impact on the surface peaks at 1.9-3.1 times), "
        "at least 100 N",
    )
    max_torque: Positive | None = Field(
        None,
        description="torque about the sensor centre beyond its free-space load [N m]; null: "
        "max_force on the tcp's lever arm plus twice the desired torque",
    )
    deflection_share: RangeShare = Field(
        0.9, description="deflection per axis as a share of sensor.range [-]"
    )
    sensor_timeout: Positive = Field(0.03, description="longest time without a reading [s]")
    controller_timeout: Positive = Field(
        0.04, description="longest time without a new segment from the controller [s]"
    )
    joint_margin: Annotated[Real, Field(ge=0.0, allow_inf_nan=False)] = Field(
        0.1, description="kept inside the model's joint limits [rad]"
    )
    ramp_time: Positive = Field(
        0.05, description="from a violation to a hold: the command's velocity to zero [s]"
    )
