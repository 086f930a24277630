"""Desired pose from the sensor deflection: paper §3.1, eq. (4)-(16), for a general ˢT_a.

Sign convention: the wrench w = (f, m) is the one the robot exerts on the object. Under it the
real tcp a' is pushed back, ᵃT_a' ≈ exp(−C w), and the desired nominal pose lies beyond the
object by the desired offset ᵒT_d ≈ exp(+C w_d).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def object_pose(T_w_a: pin.SE3, T_a_ap: pin.SE3) -> pin.SE3:
    """Object (contact) pose T_o = T_a · ᵃT_o, eq. (10), with ᵃT_o = ᵃT_a' the measured tcp
    displacement of (11) (`tcp_displacement`, which the controller also needs on its own).

    Args:
        T_w_a: actual nominal tcp pose from forward kinematics (x_a).
        T_a_ap: measured tcp displacement ᵃT_a' (from the tared deflection).
    """
    return T_w_a * T_a_ap


def tcp_displacement(T_s_sp: pin.SE3, T_s_a: pin.SE3) -> pin.SE3:
    """ᵃT_a' = ˢT_a⁻¹ · ˢT_s' · ˢT_a, eq. (11): the measured displacement at the tcp."""
    return T_s_a.inverse() * T_s_sp * T_s_a


def desired_offset(compliance: np.ndarray, desired_wrench: np.ndarray) -> pin.SE3:
    """ᵒT_d from the desired tcp wrench: ᵒp_d = Cp·ftd (5), ᵒφ_d = Cφ·mtd (6).

    With a coupled 6×6 compliance both parts take the whole wrench.
    """
    offset = compliance @ desired_wrench
    return pin.SE3(pin.exp3(offset[3:]), offset[:3].copy())


def desired_pose_all_sensed(T_w_o: pin.SE3, T_o_d: pin.SE3) -> pin.SE3:
    """T_d = T_o · ᵒT_d, upper row of (7): every component is sensed."""
    return T_w_o * T_o_d


def desired_pose_point_surface(T_w_o: pin.SE3, T_w_r: pin.SE3, p_o_d: np.ndarray) -> pin.SE3:
    """Point-surface contact, orientation not measurable.

    p_d = p_o + R_d·ᵒp_d (8), R_d = R_r (9).
    """
    R_d = T_w_r.rotation
    return pin.SE3(R_d.copy(), T_w_o.translation + R_d @ p_o_d)


def select_sensed(T_sensed: pin.SE3, T_w_r: pin.SE3, sensed: np.ndarray) -> pin.SE3:
    """Lower row of (7): components not sensed (False in `sensed`, reference frame axes, order
    x, y, z, α, β, γ) are replaced by the programmed reference pose T_r."""
    if bool(np.all(sensed)):
        return T_sensed
    R_r = T_w_r.rotation
    dp = R_r.T @ (T_sensed.translation - T_w_r.translation)
    dphi = pin.log3(R_r.T @ T_sensed.rotation)
    dp[~sensed[:3]] = 0.0
    dphi[~sensed[3:]] = 0.0
    return pin.SE3(R_r @ pin.exp3(dphi), T_w_r.translation + R_r @ dp)
