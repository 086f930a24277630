"""The `plant` and `logging` sections: integration of the ground-truth physics, and what of it
goes into the logs."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from fcctl.schema import Integer, Model, Positive, Vec3


class PlantConfig(Model):
    """Integration of the ground-truth physics."""

    step: Positive = Field(
        0.001, description="plant step = the robot's servo (and interpolation) period [s]"
    )
    substeps: Annotated[Integer, Field(ge=1, le=64)] = Field(
        1, description="integration sub-steps per plant step"
    )
    gravity: Vec3 = Field((0.0, 0.0, -9.81), description="world frame [m/s²]")
    max_deflection_factor: Positive = Field(
        10.0, description="a deflection beyond this × sensor range counts as divergence"
    )
    engine: Literal["compiled", "python"] = Field(
        "compiled",
        description="the same numerics in two implementations: compiled (fcctl._sim: the "
        "plant, the robot's kinematics and interpolation, the §4.1 detection) or python (the "
        "readable reference, about 4× slower)",
    )


class LoggingConfig(Model):
    """What goes into the MCAP logs."""

    plant_decimation: Annotated[Integer, Field(ge=1)] = Field(
        1, description="keep every n-th plant-rate sample of /fcctl/tcp_pose, /joint_states, ..."
    )
    deflection_exaggeration: Positive = Field(
        100.0,
        description="factor on the sensor deflection (as a twist) of the exaggerated tool copy "
        "on /tf (frame sensor_moving_exaggerated), so that the tilt of Fig. 5/6 shows in 3D",
    )
    tf_rate: Positive = Field(
        100.0,
        description="/tf carries every n-th logged plant sample, n the largest that keeps at "
        "least this rate [Hz] (every sample when the logged rate is lower)",
    )
