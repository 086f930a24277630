"""The arm as the robot controller knows it: URDF model, tcp kinematics and inverse kinematics."""

from __future__ import annotations

import contextlib
import io
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from fcctl.config.models import ExperimentConfig
from fcctl.errors import ConfigError
from fcctl.linalg import solve
from fcctl.spatial import se3, se3_from_config


@dataclass(frozen=True)
class MountGeometry:
    """Fixed transforms of the set-up: flange → sensor → nominal tcp, and the payload."""

    T_f_s: pin.SE3
    T_s_a: pin.SE3
    tool_inertia: pin.Inertia  # about the sensor origin, sensor axes, at zero deflection
    housing_mass: float

    @property
    def T_f_a(self) -> pin.SE3:
        return self.T_f_s * self.T_s_a

    @classmethod
    def from_config(cls, config: ExperimentConfig) -> MountGeometry:
        tool = config.tool
        ixx, iyy, izz, ixy, ixz, iyz = tool.inertia
        inertia_com = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        return cls(
            T_f_s=se3_from_config(config.sensor.flange_to_sensor),
            T_s_a=se3(tool.tcp_offset, tool.tcp_rotation),
            tool_inertia=pin.Inertia(tool.mass, np.array(tool.center_of_mass), inertia_com),
            housing_mass=config.sensor.housing_mass,
        )


def load_arm(urdf: str | Path, flange_frame: str, base: pin.SE3) -> tuple[pin.Model, int]:
    """Arm model from a URDF with its base placed at `base` (ʷT_b).

    Raises:
        ConfigError: the URDF cannot be read, is not a 6-joint serial arm, or lacks the flange.
    """
    source = str(urdf)
    if not Path(urdf).is_file():
        raise ConfigError.single(source, "URDF file not found", path="robot.urdf")
    captured = io.StringIO()
    try:
        with contextlib.redirect_stderr(captured), _quiet_fd2():
            model = pin.buildModelFromUrdf(source)
    except (RuntimeError, ValueError) as exc:
        raise ConfigError.single(source, f"cannot parse URDF: {exc}", path="robot.urdf") from None
    if model.nq != model.nv or model.nv < 1:
        raise ConfigError.single(
            source,
            "URDF must describe a serial arm of revolute/prismatic joints",
            path="robot.urdf",
        )
    if not model.existFrame(flange_frame):
        frames = ", ".join(f.name for f in model.frames if f.name != "universe")
        raise ConfigError.single(
            source, f"no frame named {flange_frame!r} (frames: {frames})", path="robot.flange_frame"
        )
    model.jointPlacements[1] = base * model.jointPlacements[1]
    for frame in model.frames:
        if frame.parentJoint == 0:
            frame.placement = base * frame.placement
    return model, model.getFrameId(flange_frame)


@contextlib.contextmanager
def _quiet_fd2() -> Iterator[None]:
    """Silence C++ warnings urdfdom prints straight to file descriptor 2 while parsing."""
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 2)
            yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


class ArmKinematics:
    """Forward and inverse kinematics of the nominal tcp `a` (fixed to the flange side).

    Owns its own `pin.Data`, so the controller's and the robot's models never share state.
    """

    def __init__(self, model: pin.Model, flange_id: int, T_f_a: pin.SE3) -> None:
        self.model = model
        self.data = model.createData()
        flange = model.frames[flange_id]
        self.joint_id = flange.parentJoint
        self.T_j_a = flange.placement * T_f_a  # nominal tcp in the last joint's frame
        self.T_a_j_action = np.asarray(self.T_j_a.inverse().action)
        self._damping = 1e-10 * np.eye(6)
        self.lower = np.asarray(model.lowerPositionLimit, dtype=float)
        self.upper = np.asarray(model.upperPositionLimit, dtype=float)

    def tcp_pose(self, q: np.ndarray) -> pin.SE3:
        """ʷT_a for joint positions q."""
        pin.forwardKinematics(self.model, self.data, q)
        return self.data.oMi[self.joint_id] * self.T_j_a

    def tcp_jacobian(self, q: np.ndarray) -> np.ndarray:
        """6×nv Jacobian of the nominal tcp, in the world-aligned frame at the tcp."""
        J = pin.computeJointJacobian(self.model, self.data, q, self.joint_id)  # local joint frame
        T_w_a = self.data.oMi[self.joint_id] * self.T_j_a
        X = pin.SE3(T_w_a.rotation, np.zeros(3)) * self.T_j_a.inverse()
        return np.asarray(X.action @ J)

    def tcp_jacobian_local(self, q: np.ndarray) -> np.ndarray:
        """6×nv Jacobian of the nominal tcp in its own (local) frame."""
        J = pin.computeJointJacobian(self.model, self.data, q, self.joint_id)
        return np.asarray(self.T_a_j_action @ J)

    def inverse(
        self, T_w_a: pin.SE3, q_seed: np.ndarray, *, tol: float = 1e-10, max_iter: int = 50
    ) -> np.ndarray:
        """Joint positions that put the nominal tcp at T_w_a (damped least squares).

        Raises:
            ValueError: no solution within `max_iter` iterations (target out of reach).
        """
        q = np.array(q_seed, dtype=float)
        for _ in range(max_iter):
            T = self.tcp_pose(q)
            err_local = pin.log6(T.inverse() * T_w_a).vector  # in the tcp frame
            size = float(err_local @ err_local)
            if size < tol * tol:
                return q
            J_a = self.tcp_jacobian_local(q)
            # Gauss-Newton on the tcp-local error (Jlog6 ≈ I for the small steps of a warm
            # start); damped least squares keeps it defined near singular poses.
            q = q + J_a.T @ solve(J_a @ J_a.T + self._damping, err_local)
            if size < 1e-12:  # |err| < 1e-6: the step leaves an error of order |err|² < tol
                return q
        raise ValueError(
            f"inverse kinematics did not converge for target position {T_w_a.translation} m"
        )
