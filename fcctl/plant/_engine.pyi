"""Types of the compiled plant engine (fcctl/plant/_engine.cpp)."""

from typing import Any

import numpy as np

class Engine:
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
        step: float,
        substeps: int,
        ideal: bool,
        contact: dict[str, Any],
        object: dict[str, Any],
    ) -> None: ...
    def aba(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray: ...
    def energy(self) -> float: ...
    def bind_servo(
        self,
        kp: np.ndarray,
        kd: np.ndarray,
        ki: np.ndarray,
        integral: np.ndarray,
        servo_step: float,
    ) -> None: ...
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
