"""The `robot` section: the arm, where its flange is, and its joint position servo."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from fcctl.config.common import PoseConfig
from fcctl.schema import FileName, Finite, Model, NonNegative, Positive


class ServoConfig(Model):
    """Joint position servo of the robot on the interpolated command, plus RNEA feed-forward.

    `pd`: Kp = M ω², Kd = 2ζ M ω (finite static stiffness: a contact force bends the pose).
    `pid`: triple pole at ω, Kp = 3 M ω², Kd = 3 M ω, Ki = M ω³ (no static error, like the
    integrating position/velocity cascade of an industrial drive). M: joint inertia incl. the
    payload and the armature at the start pose.
    """

    type: Literal["pd", "pid"] = Field("pid", description="control law per joint")
    bandwidth: Positive = Field(12.0, description="closed-loop natural frequency per joint [Hz]")
    damping_ratio: Positive = Field(1.0, description="pd only: damping ratio per joint [-]")
    feedforward: bool = Field(True, description="RNEA feed-forward of the commanded motion")


class RobotConfig(Model):
    """The arm: a URDF, where its flange is, and how it follows commands."""

    urdf: FileName = Field(
        "robots/kr210_r2700.urdf", description="URDF path (relative: to the config)"
    )
    flange_frame: str = "flange"
    base_pose: PoseConfig = PoseConfig()
    mode: Literal["servo", "ideal"] = Field(
        "servo", description="servo: PD + feed-forward, finite bandwidth; ideal: x_a = x_d exactly"
    )
    servo: ServoConfig = ServoConfig()
    armature: tuple[NonNegative, ...] | None = Field(
        None, description="reflected motor inertia J_rotor·n² per joint [kg m²]; null: none"
    )
    ik_seed: tuple[Finite, ...] | None = Field(
        None, description="joint angles [rad] that pick the IK branch (elbow, wrist)"
    )
