"""Field types of experiment configs beyond the shared ones of `fcctl.schema`.

Units are SI throughout (m, rad, N, N·m, kg, s). Axis convention (docs/design.md §1, paper §5
footnote 5): the sensor's main axis is **x**; in the paper's set-up it points down along the
hanging tool, the pressing direction is the sensor/tcp **z** and the tilt of Fig. 10/12 is β,
the rotation about **y**. 6-vectors are (x, y, z, α, β, γ) = (translation, rotation) or
(force, torque).
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import AfterValidator

from fcctl.schema import Model, Vec3

#: A component of a 6-vector (deflection, pose modification) by name, in the order above.
Axis6 = Literal["x", "y", "z", "alpha", "beta", "gamma"]

AXES6: tuple[Axis6, ...] = ("x", "y", "z", "alpha", "beta", "gamma")


def _angle_below_pi(value: Vec3) -> Vec3:
    if math.hypot(*value) >= math.pi:  # hypot: no overflow for absurd inputs
        raise ValueError("rotation angle |rotvec| must be below π rad")
    return value


#: A rotation vector [rad] (axis × angle, `pin.exp3`) of an angle below π: one rotation, one
#: vector.
RotationVector = Annotated[Vec3, AfterValidator(_angle_below_pi)]


class PoseConfig(Model):
    """A rigid transform: translation [m] and rotation vector [rad] (axis × angle, `pin.exp3`)."""

    position: Vec3 = (0.0, 0.0, 0.0)
    rotvec: RotationVector = (0.0, 0.0, 0.0)
