"""Field types and the base model shared by every config section.

Units are SI throughout (m, rad, N, N·m, kg, s). Axis convention (docs/design.md §1, paper §5
footnote 5): the sensor's main axis is **x**; in the paper's set-up it points down along the
hanging tool, the pressing direction is the sensor/tcp **z** and the tilt of Fig. 10/12 is β,
the rotation about **y**. 6-vectors are (x, y, z, α, β, γ) = (translation, rotation) or
(force, torque).
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
Vec3 = tuple[Finite, Finite, Finite]
Vec6 = tuple[Finite, Finite, Finite, Finite, Finite, Finite]
PositiveVec6 = tuple[Positive, Positive, Positive, Positive, Positive, Positive]
NonNegativeVec6 = tuple[
    NonNegative, NonNegative, NonNegative, NonNegative, NonNegative, NonNegative
]
Matrix6 = tuple[Vec6, Vec6, Vec6, Vec6, Vec6, Vec6]

#: A component of a 6-vector (deflection, pose modification) by name, in the order above.
Axis6 = Literal["x", "y", "z", "alpha", "beta", "gamma"]

AXES6: tuple[Axis6, ...] = ("x", "y", "z", "alpha", "beta", "gamma")

#: pydantic error type of an error that carries several problems across sections, in its
#: context under `problems` as (dotted field path, message): the loader locates each at its
#: own field.
CROSS_SECTION_ERROR = "cross_section"


class Model(BaseModel):
    """Base of every config model: immutable, no unknown keys."""

    model_config = ConfigDict(frozen=True, extra="forbid")


class PoseConfig(Model):
    """A rigid transform: translation [m] and rotation vector [rad] (axis × angle, `pin.exp3`)."""

    position: Vec3 = (0.0, 0.0, 0.0)
    rotvec: Vec3 = (0.0, 0.0, 0.0)

    @field_validator("rotvec")
    @classmethod
    def _angle_below_pi(cls, value: Vec3) -> Vec3:
        if math.hypot(*value) >= math.pi:  # hypot: no overflow for absurd inputs
            raise ValueError("rotation angle |rotvec| must be below π rad")
        return value
