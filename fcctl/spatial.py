"""Poses, twists, wrenches and compliances in the paper's frames (docs/design.md §2).

`T_x_y` is the paper's ˣT_y (maps coordinates in y into x), a `pin.SE3`. 6-vectors are
(translation, rotation) or (force, torque). Rotations go through `pin.exp3` / `pin.log3`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np
import pinocchio as pin

AXES = ("x", "y", "z", "α", "β", "γ")


def se3(position: np.ndarray | Sequence[float], rotvec: np.ndarray | Sequence[float]) -> pin.SE3:
    """SE3 from a translation [m] and a rotation vector [rad]."""
    return pin.SE3(pin.exp3(np.asarray(rotvec, dtype=float)), np.asarray(position, dtype=float))


class PoseValues(Protocol):
    """A pose as a config gives it (`fcctl.config.models.PoseConfig`)."""

    @property
    def position(self) -> Sequence[float]:
        """Translation [m]."""
        ...

    @property
    def rotvec(self) -> Sequence[float]:
        """Rotation vector [rad]."""
        ...


def se3_from_config(pose: PoseValues) -> pin.SE3:
    """SE3 from a config's pose (position [m], rotation vector [rad])."""
    return se3(pose.position, pose.rotvec)


def deflection_to_se3(deflection: np.ndarray) -> pin.SE3:
    """A sensor deflection (p [m], φ [rad]) as the transform ˢT_s' (moving side in sensor frame)."""
    return pin.SE3(pin.exp3(deflection[3:]), deflection[:3].copy())


def se3_to_deflection(transform: pin.SE3) -> np.ndarray:
    """Inverse of `deflection_to_se3`: (p, log3 R)."""
    return np.concatenate([transform.translation, pin.log3(transform.rotation)])


def pose7(transform: pin.SE3) -> np.ndarray:
    """(x, y, z, qx, qy, qz, qw), the layout of geometry_msgs Pose."""
    return np.asarray(pin.SE3ToXYZQUAT(transform), dtype=float)


def rotation_error(T_ref: pin.SE3, T: pin.SE3) -> np.ndarray:
    """Rotation vector of ʳR_x = R_refᵀ R, in the reference frame [rad]."""
    return np.asarray(pin.log3(T_ref.rotation.T @ T.rotation))


def translation_error(T_ref: pin.SE3, T: pin.SE3) -> np.ndarray:
    """Position of T relative to T_ref, in the reference frame [m]."""
    return np.asarray(T_ref.rotation.T @ (T.translation - T_ref.translation))


def motion_transform(T_a_b: pin.SE3) -> np.ndarray:
    """6×6 map of a small displacement (p, φ) of a body from frame b to frame a (ᵃX_b)."""
    return np.asarray(T_a_b.action)


def wrench_transform(T_a_b: pin.SE3) -> np.ndarray:
    """6×6 map of a wrench (f, m) from frame b to frame a (ᵃX_b*, the dual action)."""
    return np.asarray(T_a_b.dualAction)


def tcp_compliance(sensor_compliance: np.ndarray, T_s_a: pin.SE3) -> np.ndarray:
    """Compliance seen at the tcp from the sensor's: C_a = ᵃX_s C_s ᵃX_sᵀ.

    A wrench w_a at the tcp is w_s = ᵃX_sᵀ w_a at the sensor (wrench equations (17)-(18) for
    ˢR_a = I) and the deflection δ_s = C_s w_s moves the tcp by δ_a = ᵃX_s δ_s (twist
    equations (23)-(24)). For ˢR_a = I the translational block is Cp − [d]× Cφ [d]×.
    """
    X = motion_transform(T_s_a.inverse())
    return np.asarray(X @ sensor_compliance @ X.T)


def skew(v: np.ndarray) -> np.ndarray:
    """[v]×, so that skew(a) @ b = a × b."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def rotate_inverse(quaternions: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Rows Rᵢᵀ vᵢ for unit quaternions (qx, qy, qz, qw) of Rᵢ, vectorised over rows.

    v' = v + 2w (u × v) + 2 u × (u × v) with u = −(qx, qy, qz): the conjugate rotation.
    """
    u = -quaternions[:, :3]
    w = quaternions[:, 3:4]
    t = 2.0 * np.cross(u, vectors)
    return np.asarray(vectors + w * t + np.cross(u, t))


def relative_quaternions(reference: np.ndarray, quaternions: np.ndarray) -> np.ndarray:
    """Rows of q_refᵢ* ⊗ qᵢ (the rotation R_refᵀ R) for quaternions (qx, qy, qz, qw)."""
    u, w = -reference[:, :3], reference[:, 3:4]  # the conjugate of the reference
    v, s = quaternions[:, :3], quaternions[:, 3:4]
    vector = w * v + s * u + np.cross(u, v)
    scalar = w * s - np.sum(u * v, axis=1, keepdims=True)
    return np.concatenate((vector, scalar), axis=1)


def rotation_vectors(quaternions: np.ndarray) -> np.ndarray:
    """Rows of log₃ R [rad] for unit quaternions (qx, qy, qz, qw), vectorised: angle in
    [0, π] about the unit axis, as `pin.log3`."""
    v, w = quaternions[:, :3], quaternions[:, 3]
    flip = w < 0.0  # q and −q are the same rotation; take the one with the angle ≤ π
    v = np.where(flip[:, None], -v, v)
    w = np.abs(w)
    norm = np.linalg.norm(v, axis=1)
    angle = 2.0 * np.arctan2(norm, w)
    # angle / |v| → 2 / w as |v| → 0 (the first neglected term is of relative order |v|²).
    small = norm < 1e-8
    scale = np.where(small, 2.0 / np.where(small, w, 1.0), angle / np.where(small, 1.0, norm))
    return np.asarray(v * scale[:, None])


def quaternions_from_rotation_vectors(rotvecs: np.ndarray) -> np.ndarray:
    """Rows (qx, qy, qz, qw) of exp₃ φ for rotation vectors φ [rad], vectorised; qw ≥ 0 for
    angles up to π."""
    angle = np.linalg.norm(rotvecs, axis=1)
    half = 0.5 * angle
    # sin(θ/2)/θ → 1/2 − θ²/48 as θ → 0 (next term θ⁴/3840, below 1e-17 for θ < 1e-4).
    small = angle < 1e-4
    scale = np.where(small, 0.5 - angle**2 / 48.0, np.sin(half) / np.where(small, 1.0, angle))
    return np.concatenate((rotvecs * scale[:, None], np.cos(half)[:, None]), axis=1)


def poses_from_deflections(deflections: np.ndarray) -> np.ndarray:
    """Rows (x, y, z, qx, qy, qz, qw) of sensor deflections (p [m], φ [rad]): the transforms
    ˢT_s' of `deflection_to_se3`, vectorised."""
    return np.concatenate(
        (deflections[:, :3], quaternions_from_rotation_vectors(deflections[:, 3:])), axis=1
    )
