"""The `controller_model` section: what the controller assumes about the world.

The plant is the ground truth (`sensor`, `tool`, `contact`); the controller works with its own
model of it: the sensor stiffness it turns deflections into forces with and its desired offset
(5)-(6) from, the tool's mass and centre of mass its tare follows the weight with, the tcp it
computes poses (11)-(16) and the §4.1 conditions for, and the environment and robot
compliances it adds to the sensor's (§3). Every value defaults to the plant's (the exact model),
and each can be given outright or as an error relative to the plant, the useful form for
robustness studies (`configs/sweeps/robustness.yaml`). The robot's tool frame is the
controller's tcp: both come from the same tool data, so the robot runs the poses the
controller commands for the tcp it assumes.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field, model_validator

from fcctl.config.common import RotationVector
from fcctl.schema import (
    Matrix6,
    Model,
    NonNegativeVec6,
    Positive,
    PositiveVec6,
    Vec3,
    check_stiffness_matrix,
)


class SensorModelConfig(Model):
    """The sensor stiffness the controller assumes, at the sensor centre, sensor frame.

    K_model = D K₀ D with D = diag(√s): K₀ is `stiffness_matrix`, `stiffness_diagonal` or
    the plant's stiffness, with its off-diagonal terms dropped when `coupling` is false, and s
    `stiffness_scale` (each axis's own stiffness K_ii scaled by s_i, the symmetric K stays
    symmetric and positive definite).
    """

    stiffness_matrix: Matrix6 | None = Field(
        None, description="6×6 stiffness the controller assumes, SI; null: the plant's"
    )
    stiffness_diagonal: PositiveVec6 | None = Field(
        None, description="(kx, ky, kz [N/m], kα, kβ, kγ [N m/rad]); null: the plant's"
    )
    stiffness_scale: PositiveVec6 = Field(
        (1.0,) * 6, description="factor s_i on each axis's stiffness K_ii [-] (1: exact)"
    )
    coupling: bool = Field(
        True, description="false: the controller ignores the off-diagonal terms of K"
    )

    @model_validator(mode="after")
    def _one_stiffness(self) -> SensorModelConfig:
        if self.stiffness_matrix is not None and self.stiffness_diagonal is not None:
            raise ValueError(
                "give the assumed stiffness at most one way: stiffness_matrix or "
                "stiffness_diagonal (neither: the plant's)"
            )
        if self.stiffness_matrix is not None:
            check_stiffness_matrix(np.array(self.stiffness_matrix))
        return self


class ToolModelConfig(Model):
    """The tool the controller assumes: its weight (the tare's mass model) and its tcp.

    Each value is the given one (null: the plant's `tool` value) with its error applied:
    mass × `mass_scale`, centre of mass + `center_of_mass_error`, tcp offset +
    `tcp_offset_error` (sensor frame), ˢR_a · exp(`tcp_rotation_error`) (tcp axes).
    """

    mass: Positive | None = Field(None, description="[kg]; null: tool.mass")
    mass_scale: Positive = Field(1.0, description="factor on the mass [-] (1: exact)")
    center_of_mass: Vec3 | None = Field(
        None, description="sensor frame [m]; null: tool.center_of_mass"
    )
    center_of_mass_error: Vec3 = Field(
        (0.0, 0.0, 0.0), description="added to the centre of mass, sensor frame [m]"
    )
    tcp_offset: Vec3 | None = Field(
        None, description="d = ˢp_a, sensor frame [m]; null: tool.tcp_offset"
    )
    tcp_offset_error: Vec3 = Field(
        (0.0, 0.0, 0.0), description="added to the tcp offset, sensor frame [m]"
    )
    tcp_rotation: RotationVector | None = Field(
        None, description="ˢR_a as rotation vector [rad]; null: tool.tcp_rotation"
    )
    tcp_rotation_error: RotationVector = Field(
        (0.0, 0.0, 0.0), description="rotation vector turning the tcp, tcp axes [rad]"
    )


class ControllerModelConfig(Model):
    """What the controller assumes about the sensor, the tool and the compliances (§3)."""

    sensor: SensorModelConfig = SensorModelConfig()
    tool: ToolModelConfig = ToolModelConfig()
    environment_compliance: NonNegativeVec6 = Field(
        (0.0,) * 6,
        description="added to the assumed compliance C, tcp frame, SI (§3; 0: the sensor's "
        "dominates)",
    )
    robot_compliance: NonNegativeVec6 = Field(
        (0.0,) * 6, description="added to the assumed compliance C, tcp frame, SI"
    )
