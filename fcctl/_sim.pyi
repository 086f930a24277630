"""Types of the compiled simulation kernels (fcctl/_sim.cpp)."""

from typing import Any

import numpy as np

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
        step: float,
        substeps: int,
        ideal: bool,
        contact: dict[str, Any],
        object: dict[str, Any],
    ) -> None: ...
    def check(self, limit: np.ndarray) -> int: ...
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
        kp: np.ndarray,
        kd: np.ndarray,
        feedforward: bool,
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

class Detector:
    def __init__(
        self,
        G: np.ndarray,
        threshold: np.ndarray,
        torque_gain: float,
        phi1: float,
        initial_std: float,
        process_variance: float,
        measurement_variance: float,
        orientation_check: bool,
        uncertain_low: float,
        uncertain_high: float,
        deviation_low: float,
        deviation_high: float,
    ) -> None: ...
    def update(
        self,
        wrench: np.ndarray,
        translation: np.ndarray,
        rotation: np.ndarray,
        reference: np.ndarray,
    ) -> tuple[float, float, float, np.ndarray, float, np.ndarray, float]: ...
