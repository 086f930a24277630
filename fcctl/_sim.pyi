"""Types of the compiled simulation kernels (fcctl/csrc)."""

from typing import Any

import numpy as np

from fcctl.config.models import ContactConfig, PlantConfig
from fcctl.plant.contact import ObjectState
from fcctl.robot.inner_loop import JointServo

class Plant:
    q: np.ndarray
    v: np.ndarray
    time: float
    nq: int
    nv: int
    step_deflection: np.ndarray
    tip_pose7: np.ndarray
    contact_wrench_world: np.ndarray
    in_contact: bool
    normal_force: float
    penetration: float
    object_pose7: np.ndarray
    deflection: np.ndarray
    def __init__(
        self,
        joints: list[dict[str, Any]],
        gravity: np.ndarray,
        armature: np.ndarray,
        tcp_joint: int,
        tcp_placement: np.ndarray,
        n_arm: int,
        K: np.ndarray,
        D: np.ndarray,
        plant: PlantConfig,
        ideal: bool,
        contact: ContactConfig,
        object_frame: ObjectState,
        prestress: np.ndarray = ...,
    ) -> None: ...
    def check(self, limit: np.ndarray) -> int: ...
    def aba(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray: ...
    def energy(self) -> float: ...
    def bind_servo(self, servo: JointServo) -> None: ...
    def bind_record(
        self,
        joint_position: np.ndarray,
        joint_velocity: np.ndarray,
        joint_effort: np.ndarray,
        deflection: np.ndarray,
        tcp_pose: np.ndarray,
        contact_wrench: np.ndarray,
        object_pose: np.ndarray | None,
    ) -> None: ...
    def step(self, tau_arm: np.ndarray, arm_motion: np.ndarray | None = None) -> None: ...
    def advance(
        self, first: int, count: int, command_torque: np.ndarray, plan: np.ndarray
    ) -> None: ...

class Robot:
    coeffs: np.ndarray
    plan: np.ndarray
    feedforward: np.ndarray
    command_torque: np.ndarray
    def __init__(
        self,
        arm: list[dict[str, Any]],
        arm_gravity: np.ndarray,
        payload: list[dict[str, Any]],
        payload_gravity: np.ndarray,
        payload_armature: np.ndarray,
        joint: int,
        T_j_a: np.ndarray,
        servo: JointServo,
        period: float,
        step: float,
        steps: int,
        q0: np.ndarray,
    ) -> None: ...
    def inverse(
        self, target: np.ndarray, q_seed: np.ndarray, tol: float, max_iter: int
    ) -> tuple[bool, np.ndarray]: ...
    def knot_velocity(
        self,
        q_i: np.ndarray,
        before: np.ndarray,
        at: np.ndarray,
        after: np.ndarray,
        span: float,
        first: bool,
    ) -> np.ndarray: ...
    def replan(
        self, s: float, target: np.ndarray, v_target: np.ndarray, tau_contact: np.ndarray
    ) -> None: ...
