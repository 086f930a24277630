"""The `contact` section: contact at the tool tip, friction, and the object (yielding, moving,
with a step in its surface)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from fcctl.config.common import PoseConfig
from fcctl.schema import Finite, Model, NonNegative, Positive, Vec3


class FrictionConfig(Model):
    """Regularised Coulomb friction: a stick spring that slips at μ·f_n (elasto-plastic)."""

    coefficient: NonNegative = Field(0.15, description="Coulomb coefficient μ [-]")
    stick_stiffness: Positive = Field(2e6, description="tangential stiffness while sticking [N/m]")
    stick_damping: NonNegative = Field(2e3, description="tangential damping while sticking [N s/m]")


class ConveyorConfig(Model):
    """A conveyor carrying the object (a car body, §2): constant speed or stop-and-go.

    The speed follows a minimum-jerk profile up and down (no jerk into the car body), so the
    position is smooth: ramp up, cruise, ramp down, stand still, and again (stop_and_go); or
    ramp up once and keep going (constant).
    """

    velocity: Vec3 = Field(description="velocity while running at full speed, world frame [m/s]")
    profile: Literal["constant", "stop_and_go"] = Field(
        "constant", description="constant: keeps going once started; stop_and_go: runs and stops"
    )
    start: NonNegative = Field(0.0, description="the conveyor starts moving at this time [s]")
    ramp_duration: NonNegative = Field(
        0.2, description="speed-up and slow-down, each (minimum-jerk speed profile) [s]"
    )
    run_duration: Positive = Field(
        1.0, description="stop_and_go: moving time per cycle, ramps included [s]"
    )
    stop_duration: Positive = Field(0.5, description="stop_and_go: standing time per cycle [s]")

    @model_validator(mode="after")
    def _ramps_fit(self) -> ConveyorConfig:
        if self.profile == "stop_and_go" and 2.0 * self.ramp_duration > self.run_duration:
            raise ValueError(
                f"run_duration ({self.run_duration} s) must hold both ramps "
                f"(2 × ramp_duration = {2.0 * self.ramp_duration} s)"
            )
        return self


class ObjectConfig(Model):
    """The object the tool touches; it may yield (a car body on its suspension) and move."""

    offset: PoseConfig = Field(
        PoseConfig(), description="object contact frame relative to task.goal_pose (tcp frame)"
    )
    stiffness: Positive | None = Field(
        None, description="suspension stiffness along the surface normal [N/m]; null: rigid"
    )
    damping: NonNegative = Field(0.0, description="suspension damping [N s/m]")
    mass: Positive = Field(300.0, description="effective mass moving on the suspension [kg]")
    velocity: Vec3 = Field((0.0, 0.0, 0.0), description="conveyor velocity, world frame [m/s]")
    conveyor: ConveyorConfig | None = Field(
        None, description="a conveyor with a speed profile (instead of the constant `velocity`)"
    )

    @model_validator(mode="after")
    def _one_motion(self) -> ObjectConfig:
        if self.conveyor is not None and any(v != 0.0 for v in self.velocity):
            raise ValueError(
                "give the motion one way: velocity (constant from t = 0) or conveyor, not both"
            )
        return self

    @property
    def moves(self) -> bool:
        """True if the object moves with a conveyor."""
        return self.conveyor is not None or any(v != 0.0 for v in self.velocity)


class SurfaceStepConfig(Model):
    """A step in the surface height along one tangential axis of the object frame (contour
    following, §2.2).

    The surface rises toward the tool by `height` over `width`, with a smooth (C¹, cubic)
    edge that starts at `position`. Height field model: the penetration is measured along the
    object normal z and the slope h'(u) turns the normal force into a tangential push
    −f_n·h'; valid for small slopes (checked: at most 0.5).
    """

    height: Finite = Field(description="rise toward the tool [m]; negative: the surface falls")
    position: Finite = Field(description="start of the edge along `axis`, object frame [m]")
    width: Positive = Field(0.005, description="length of the edge along `axis` [m]")
    axis: Literal["x", "y"] = Field("y", description="tangential object axis the step runs along")

    @model_validator(mode="after")
    def _small_slope(self) -> SurfaceStepConfig:
        slope = 1.5 * abs(self.height) / self.width  # steepest point of the cubic edge
        if slope > 0.5:
            raise ValueError(
                f"the edge is too steep for the height-field contact model: largest slope "
                f"1.5 |height| / width = {slope:.3g} (at most 0.5; make width longer)"
            )
        return self


class ContactConfig(Model):
    """Contact at the tool tip. Frame o: z along the surface normal, into the object."""

    type: Literal["none", "point_surface", "form_fit", "full"] = "point_surface"
    stiffness: Positive = Field(1e7, description="normal contact stiffness [N/m]")
    damping: NonNegative = Field(2e3, description="normal contact damping [N s/m]")
    friction: FrictionConfig = FrictionConfig()
    backlash: NonNegative = Field(0.5e-3, description="form_fit: radial play in the hole [m]")
    lateral_stiffness: Positive = Field(1e7, description="form_fit: wall stiffness [N/m]")
    hole_depth: Positive = Field(0.02, description="form_fit: depth over which the wall acts [m]")
    tilt_stiffness: Positive = Field(5e5, description="full: face stiffness against tilt [N m/rad]")
    tilt_damping: NonNegative = Field(200.0, description="full: [N m s/rad]")
    face_radius: Positive = Field(0.1, description="full: radius of the contact face [m]")
    object: ObjectConfig = ObjectConfig()
    surface_step: SurfaceStepConfig | None = Field(
        None, description="point_surface, form_fit: a step in the surface (contour following)"
    )
