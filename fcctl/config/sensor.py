"""The `sensor` section: the compliant force-torque sensor between flange and tool."""

from __future__ import annotations

import numpy as np
from pydantic import Field, model_validator

from fcctl.config.common import AXES6, Axis6, PoseConfig
from fcctl.schema import (
    FileName,
    Matrix6,
    Model,
    NonNegative,
    NonNegativeVec6,
    PositiveVec6,
    Vec6,
    check_stiffness_matrix,
)

__all__ = ["SensorConfig", "check_stiffness_matrix", "given_stiffness"]


def given_stiffness(matrix: Matrix6 | None, diagonal: PositiveVec6 | None) -> np.ndarray | None:
    """The 6×6 stiffness a section gives, as a full matrix or per axis; None if neither (at
    most one of them is set: the sections' validators see to it)."""
    if matrix is not None:
        return np.array(matrix, dtype=float)
    if diagonal is not None:
        return np.diag(np.array(diagonal, dtype=float))
    return None


class SensorConfig(Model):
    """Compliant force-torque sensor between flange and tool.

    The stiffness is given exactly one way: per-axis values, a full 6×6 matrix, or the
    `sensor.yaml` written by `fcctl design-sensor` (key `stiffness_matrix`).
    """

    flange_to_sensor: PoseConfig = Field(
        PoseConfig(rotvec=(0.0, -1.5707963267948966, 0.0)),
        description="ᶠT_s; default turns the sensor main axis x onto the flange normal z",
    )
    stiffness_diagonal: PositiveVec6 | None = Field(
        None, description="(kx, ky, kz [N/m], kα, kβ, kγ [N m/rad]) at the sensor centre"
    )
    stiffness_matrix: Matrix6 | None = Field(None, description="6×6 stiffness, sensor frame, SI")
    design: FileName | None = Field(None, description="sensor.yaml from `fcctl design-sensor`")
    damping_diagonal: NonNegativeVec6 = Field(
        (0.0,) * 6, description="(N s/m ×3, N m s/rad ×3) viscous damping at the sensor centre"
    )
    range: PositiveVec6 = Field(
        (2e-3, 2e-3, 2e-3, 0.0349, 0.0349, 0.0349),
        description="measurable deflection ± per axis [m, rad]; beyond it the reading saturates",
    )
    noise_std: NonNegativeVec6 = Field((0.0,) * 6, description="white noise σ [m, rad]")
    bias: Vec6 = Field((0.0,) * 6, description="constant offset of the reading [m, rad]")
    bias_onset: NonNegative = Field(
        0.0,
        description="the offset appears at this time [s]; after the tare it is not tared "
        "away (the zero drifting with temperature, hysteresis of the springs under load)",
    )
    quantization: NonNegativeVec6 = Field((0.0,) * 6, description="resolution [m, rad]; 0 = none")
    latency: NonNegative = Field(
        0.0, description="age of a reading when the controller gets it [s]"
    )
    measured_axes: tuple[Axis6, ...] = Field(
        AXES6,
        description="deflection components the sensor reads; the others read as zero",
    )
    prestress: Vec6 = Field(
        (0.0,) * 6,
        description="wrench of the pre-stressed springs on the moving flange at zero "
        "deflection, sensor frame [N, N m]: with `design` its design's, which holds the tool "
        "weight at zero deflection in the design's orientation (§5)",
    )
    housing_mass: NonNegative = Field(
        0.0, description="mass of the flange side of the sensor, carried by the flange [kg]"
    )

    @model_validator(mode="after")
    def _one_stiffness(self) -> SensorConfig:
        given = [
            name
            for name in ("stiffness_diagonal", "stiffness_matrix", "design")
            if getattr(self, name) is not None
        ]
        if len(given) != 1:
            raise ValueError(
                "give the stiffness exactly one way: stiffness_diagonal, stiffness_matrix or "
                f"design (got {', '.join(given) if given else 'none'})"
            )
        if self.stiffness_matrix is not None:
            check_stiffness_matrix(np.array(self.stiffness_matrix))
        return self
