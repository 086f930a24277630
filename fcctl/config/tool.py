"""The `tool` section: the end-effector hanging on the sensor."""

from __future__ import annotations

import numpy as np
from pydantic import Field, field_validator

from fcctl.schema import Model, Positive, Vec3, Vec6


class ToolConfig(Model):
    """The end-effector hanging on the sensor's moving side s'. Frame: sensor s."""

    mass: Positive = Field(description="[kg]")
    center_of_mass: Vec3 = Field(description="centre of mass in the sensor frame [m]")
    inertia: Vec6 = Field(
        description="(Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the centre of mass, sensor axes [kg m²]"
    )
    tcp_offset: Vec3 = Field(description="d = ˢp_a, sensor origin to tcp, sensor frame [m]")
    tcp_rotation: Vec3 = Field(
        (0.0, 0.0, 0.0), description="ˢR_a as rotation vector [rad]; paper §4 assumes identity"
    )

    @field_validator("inertia")
    @classmethod
    def _physical_inertia(cls, value: Vec6) -> Vec6:
        ixx, iyy, izz, ixy, ixz, iyz = value
        matrix = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        eig = np.linalg.eigvalsh(matrix)
        if eig[0] <= 0.0:
            raise ValueError("inertia matrix must be positive definite")
        if eig[0] + eig[1] < eig[2] * (1.0 - 1e-9):
            raise ValueError("principal moments violate the triangle inequality (I1 + I2 ≥ I3)")
        return value
