"""Design spec of a large compliant force-torque sensor (paper §5), as pydantic models.

A spec names the small measurement units (stacked in series at the sensor centre), the external
springs between the two flanges (a pattern on a circle or explicit positions; their stiffness
given or solved from design targets), the tool hanging on the sensor and the task loads.

Frame: the sensor frame s, origin at the sensor centre, main axis **x** (paper §5, footnote 5),
pointing from the robot flange towards the tool. Springs are parallel to x. 6-vectors are
(x, y, z, α, β, γ): translations [m] / forces [N] first, rotations [rad] / torques [N m] last.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, ValidationInfo, field_validator, model_validator

from fcctl.schema import Finite, Integer, Model, NonNegative, Positive, PositiveVec6, Vec3

AXES = ("x", "y", "z", "α", "β", "γ")
LOAD_UNITS = ("N", "N", "N", "N m", "N m", "N m")


class MeasurementUnitsSpec(Model):
    """The small compliant force-torque units, stacked in series at the sensor centre.

    Each unit measures its own deflection; in series the deflections add, so the sensor's
    measurable range is `count` × one unit's range (§5: two units give ±2 mm, ±2°).
    """

    count: Annotated[Integer, Field(ge=1, le=10)] = Field(
        2, description="units in series; measurable range = count × range"
    )
    range: PositiveVec6 = Field(
        description="± measurable deflection of one unit (x, y, z [m], α, β, γ [rad])"
    )
    rated_load: PositiveVec6 = Field(
        description="rated force (x, y, z [N]) and torque (α, β, γ [N m]) of one unit"
    )
    stiffness: PositiveVec6 | None = Field(
        None,
        description=(
            "inner springs of one unit at the sensor centre, diagonal (N/m ×3, N m/rad ×3); "
            "default rated_load / range (the unit reaches its rating at full deflection)"
        ),
    )

    @field_validator("stiffness")
    @classmethod
    def _within_rating(
        cls, value: tuple[float, ...] | None, info: ValidationInfo
    ) -> tuple[float, ...] | None:
        unit_range, rated = info.data.get("range"), info.data.get("rated_load")
        if value is None or unit_range is None or rated is None:
            return value
        for axis, unit, k, deflection, limit in zip(
            AXES, LOAD_UNITS, value, unit_range, rated, strict=True
        ):
            if k * deflection > limit * (1.0 + 1e-9):
                raise ValueError(
                    f"along {axis} one unit carries {k * deflection:.4g} {unit} at its full "
                    f"deflection {deflection:g}, above its rated_load {limit:g} {unit}"
                )
        return value

    @property
    def unit_stiffness(self) -> tuple[float, ...]:
        """Diagonal stiffness of one unit (N/m ×3, N m/rad ×3)."""
        if self.stiffness is not None:
            return self.stiffness
        return tuple(f / d for f, d in zip(self.rated_load, self.range, strict=True))


class PatternSpec(Model):
    """Springs on a circle of radius r about the main axis, at (y, z) = r (cos θ, sin θ)."""

    radius: Positive = Field(description="r: distance of the springs from the main axis [m]")
    angles_deg: tuple[Finite, ...] = Field(
        min_length=1, description="θ of each spring of a ring in the yz-plane [deg], from y to z"
    )
    rings: Annotated[Integer, Field(ge=1, le=2)] = Field(
        2, description="2: one ring on each side of the moving flange, at x = -h and x = +h"
    )
    ring_offset: NonNegative = Field(
        0.0, description="h: axial position [m] where each ring acts on the moving flange"
    )
    ring_rotation_deg: Finite = Field(
        0.0, description="second ring turned about x against the first [deg]"
    )


class SpringStiffnessSpec(Model):
    """Stiffness of every external spring, at its attachment point."""

    axial: Positive = Field(description="sx: along the spring axis (parallel to x) [N/m]")
    lateral: NonNegative = Field(description="syz: in both directions across the axis [N/m]")


class SpringTargetsSpec(Model):
    """Design targets from which the spring stiffnesses are solved (generalised eq. 31-33).

    The axial stiffness sx is chosen so that the sensor carries `max_axial_force` along x at
    `max_deflection`, the lateral stiffness syz so that it carries `max_lateral_force` along y
    (and z). With `include_units: false` the springs alone carry it, as in the paper: for the
    2×3 layout sx = max_axial_force / (6 · max_deflection), eq. (31).
    """

    max_axial_force: Positive = Field(description="force along x at max_deflection [N]")
    max_lateral_force: Positive = Field(description="force along y and z at max_deflection [N]")
    max_deflection: Positive | None = Field(
        None, description="[m]; default: the sensor's measurable range along x (and y)"
    )
    include_units: bool = Field(
        False, description="count the units' inner springs towards the target (paper: no)"
    )
    max_tilt_torque: Positive | None = Field(
        None, description="checked: torque about y and z the sensor must carry in range [N m]"
    )
    max_twist_torque: Positive | None = Field(
        None, description="checked: torque about x the sensor must carry in range [N m]"
    )


class SpringsSpec(Model):
    """The external springs between the two flanges (§5): layout, stiffness, length."""

    pattern: PatternSpec | None = Field(None, description="a pattern on a circle")
    positions: tuple[Vec3, ...] | None = Field(
        None,
        min_length=1,
        description="or explicit attachment points on the moving flange, sensor frame [m]",
    )
    stiffness: SpringStiffnessSpec | None = Field(None, description="sx, syz given")
    targets: SpringTargetsSpec | None = Field(None, description="or sx, syz solved from targets")
    free_length: Positive = Field(description="unloaded length of one spring [m]")
    preload: Positive = Field(
        description="compression of each spring as installed, at zero deflection [m]"
    )
    max_compression: Positive | None = Field(
        None, description="allowed compression (spring catalogue) [m]; default free_length"
    )

    @model_validator(mode="after")
    def _one_way_each(self) -> SpringsSpec:
        for what, names in (
            ("layout", ("pattern", "positions")),
            ("stiffness", ("stiffness", "targets")),
        ):
            given = [n for n in names if getattr(self, n) is not None]
            if len(given) != 1:
                raise ValueError(
                    f"give the {what} exactly one way: {names[0]} or {names[1]} "
                    f"(got {', '.join(given) if given else 'none'})"
                )
        limit = self.max_compression if self.max_compression is not None else self.free_length
        if self.preload >= limit:
            raise ValueError(
                f"preload ({self.preload:g} m) must be below "
                f"{'max_compression' if self.max_compression is not None else 'free_length'} "
                f"({limit:g} m)"
            )
        return self


class ToolSpec(Model):
    """The end-effector hanging on the sensor's moving side."""

    mass: Positive = Field(description="[kg]")
    center_of_mass: Vec3 = Field(description="sensor frame [m]")
    gravity: Vec3 = Field(
        (9.81, 0.0, 0.0),
        description="gravity in the sensor frame [m/s²]; default: tool hanging along x",
    )


class TaskSpec(Model):
    """The loads of the task, checked against the measurable range."""

    desired_force: Vec3 = Field(
        description="force the robot exerts on the object at the tcp, sensor axes [N]"
    )
    desired_torque: Vec3 = Field(
        (0.0, 0.0, 0.0), description="torque the robot exerts on the object, sensor axes [N m]"
    )
    lever_arm: Vec3 = Field(description="d = ˢp_a: sensor centre to tcp, sensor frame [m]")
    margin: Annotated[Finite, Field(ge=0.0, lt=1.0)] = Field(
        0.2, description="fraction of the range kept free: loads may use up to (1 - margin)"
    )


class SensorDesignSpec(Model):
    """A large compliant sensor from measurement units and external springs (paper §5)."""

    name: str = "sensor"
    description: str = ""
    measurement_units: MeasurementUnitsSpec
    springs: SpringsSpec
    tool: ToolSpec
    task: TaskSpec
