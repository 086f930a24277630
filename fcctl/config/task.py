"""The `task` section: what the robot does (tare, approach, contact, hold) and extra moves."""

from __future__ import annotations

from pydantic import Field

from fcctl.config.common import PoseConfig
from fcctl.schema import Model, NonNegative, Positive, Vec6


class MoveConfig(Model):
    """A programmed free-space motion of the reference, minimum-jerk profile."""

    start: NonNegative = Field(description="[s]")
    duration: Positive = Field(description="[s]")
    displacement: Vec6 = Field(description="(translation [m], rotation vector [rad]), tcp frame")


class ApproachConfig(Model):
    """The programmed approach to the goal pose along the tcp z axis.

    Contact detection is armed from the start of the approach; free-space moves before it
    cannot trip it with the tool's inertial forces.
    """

    start: NonNegative | None = Field(
        None, description="start of the approach [s]; null: right after the tare"
    )
    distance: NonNegative = Field(0.004, description="start this far before the goal [m]")
    speed: Positive = Field(0.02, description="approach speed [m/s]")
    overtravel: NonNegative = Field(
        0.005, description="the programmed path goes this far past the goal if no contact [m]"
    )


class TaskConfig(Model):
    """What the robot does: tare in free space, approach, contact, hold."""

    duration: Positive = Field(12.0, description="[s]")
    goal_pose: PoseConfig = Field(description="programmed tcp pose at contact, world frame")
    approach: ApproachConfig = ApproachConfig()
    moves: tuple[MoveConfig, ...] = Field((), description="extra free-space motions")
    force_tolerance: Positive = Field(
        0.2,
        description="a completed stage is flagged (not failed) when its mean normal force over "
        "the final 2 s is off the desired one by more than this share of |f_d| [-]",
    )
