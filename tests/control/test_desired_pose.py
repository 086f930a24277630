"""Eq. (4)-(16) of the paper: the general implementation against the printed special cases."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fcctl.control.compliance import assumed_compliance
from fcctl.control.desired_pose import (
    desired_offset,
    desired_pose_all_sensed,
    desired_pose_point_surface,
    object_pose,
    select_sensed,
    tcp_displacement,
)
from fcctl.spatial import skew, tcp_compliance
from tests.conftest import random_poses

small = st.floats(-2e-3, 2e-3)
vec3 = st.tuples(small, small, small).map(np.array)
lever = st.tuples(st.floats(-0.6, 0.6), st.floats(-0.6, 0.6), st.floats(-0.6, 0.6)).map(np.array)


@settings(max_examples=60, deadline=None)
@given(p=vec3, phi=vec3, d=lever)
def test_eq11_reduces_to_eq12_and_13_for_parallel_frames(p, phi, d) -> None:
    """(12): ᵃp_o = ˢp_s' + (ˢR_s' − I)·ˢp_a and (13): ᵃR_o = ˢR_s', for ˢR_a = I (paper §3.1)."""
    T_s_sp = pin.SE3(pin.exp3(phi), p)
    T_s_a = pin.SE3(np.eye(3), d)
    T_a_o = tcp_displacement(T_s_sp, T_s_a)
    R = T_s_sp.rotation
    np.testing.assert_allclose(T_a_o.translation, p + (R - np.eye(3)) @ d, atol=1e-15)
    np.testing.assert_allclose(T_a_o.rotation, R, atol=1e-15)


@settings(max_examples=60, deadline=None)
@given(p=vec3, phi=vec3, d=lever, axis=vec3, pa=vec3, phr=vec3)
def test_point_surface_desired_pose_is_eq15_and_16(p, phi, d, axis, pa, phr) -> None:
    """(15) p_d = p_a + R_a ˢp_s' + R_a (ˢR_s' − I) ˢp_a + R_r C_p ftd, (16) R_d = R_r."""
    T_w_a = pin.SE3(pin.exp3(100 * axis), 100 * pa)
    T_w_r = T_w_a * pin.SE3(pin.exp3(phr), np.zeros(3))
    T_s_sp = pin.SE3(pin.exp3(phi), p)
    T_s_a = pin.SE3(np.eye(3), d)
    Cp = np.diag([1e-6, 2e-6, 3e-6])
    ftd = np.array([3.0, -5.0, 100.0])
    T_w_o = object_pose(T_w_a, tcp_displacement(T_s_sp, T_s_a))  # (10)-(11)
    T_d = desired_pose_point_surface(T_w_o, T_w_r, Cp @ ftd)  # (8)-(9)
    R_a, R = T_w_a.rotation, T_s_sp.rotation
    p15 = T_w_a.translation + R_a @ p + R_a @ (R - np.eye(3)) @ d + T_w_r.rotation @ Cp @ ftd
    np.testing.assert_allclose(T_d.translation, p15, atol=1e-12)
    np.testing.assert_allclose(T_d.rotation, T_w_r.rotation, atol=1e-15)


def test_all_sensed_desired_pose_is_object_pose_times_offset() -> None:
    """(7) upper row with (5)-(6): T_d = T_o · ᵒT_d, ᵒp_d = Cp ftd, ᵒφ_d = Cφ mtd."""
    T_w_o = random_poses(1, seed=20)[0]
    C = np.diag([1e-6, 2e-6, 3e-6, 1e-5, 2e-5, 3e-5])
    wrench = np.array([1.0, 2.0, 100.0, 0.5, -0.3, 0.1])
    T_o_d = desired_offset(C, wrench)
    np.testing.assert_allclose(T_o_d.translation, C[:3, :3] @ wrench[:3])
    np.testing.assert_allclose(pin.log3(T_o_d.rotation), C[3:, 3:] @ wrench[3:], atol=1e-15)
    T_d = desired_pose_all_sensed(T_w_o, T_o_d)
    assert T_d.isApprox(T_w_o * T_o_d)


def test_lower_row_of_eq7_replaces_unsensed_components_by_the_reference() -> None:
    T_w_r = random_poses(1, seed=21)[0]
    offset = np.array([1e-3, -2e-3, 3e-3, 4e-3, -5e-3, 6e-3])
    T_sensed = T_w_r * pin.SE3(pin.exp3(offset[3:]), offset[:3])
    mask = np.array([True, False, True, False, True, False])
    T_d = select_sensed(T_sensed, T_w_r, mask)
    rel = T_w_r.inverse() * T_d
    np.testing.assert_allclose(rel.translation, offset[:3] * mask[:3], atol=1e-15)
    np.testing.assert_allclose(pin.log3(rel.rotation), offset[3:] * mask[3:], atol=1e-15)
    assert select_sensed(T_sensed, T_w_r, np.ones(6, dtype=bool)) is T_sensed


@pytest.mark.parametrize("d", [np.array([0.35, 0.0, 0.2]), np.array([0.1, -0.3, 0.5])])
def test_tcp_compliance_translational_block_is_cp_minus_d_cphi_d(d: np.ndarray) -> None:
    """docs/design.md §1 reading note: for ˢR_a = I the tcp's translational compliance is
    Cp − [d]× Cφ [d]×, the rotational one Cφ, and the coupling Cφ [d]×."""
    rng = np.random.default_rng(3)
    A = rng.normal(size=(6, 6))
    K = A @ A.T + 6 * np.diag([1e6, 1e6, 1e6, 1e4, 1e4, 1e4])
    C_s = np.linalg.inv(K)
    C_a = tcp_compliance(C_s, pin.SE3(np.eye(3), d))
    D = skew(d)
    Cp, Cpf, Cfp, Cf = C_s[:3, :3], C_s[:3, 3:], C_s[3:, :3], C_s[3:, 3:]
    np.testing.assert_allclose(C_a[:3, :3], Cp - D @ Cfp + Cpf @ D - D @ Cf @ D, rtol=1e-12)
    np.testing.assert_allclose(C_a[3:, 3:], Cf, rtol=1e-12)
    np.testing.assert_allclose(C_a[3:, :3], Cfp + Cf @ D, rtol=1e-12, atol=1e-20)


def test_tcp_compliance_matches_a_finite_displacement_of_the_rigid_tool() -> None:
    """A wrench at the tcp, moved to the sensor (17)-(18), deflects it by C_s w_s; the exact
    motion of the tcp frame then approaches C_a w_a as the wrench shrinks."""
    K = np.diag([1.95e6, 1.05e6, 1.05e6, 3.643e4, 3.62e4, 3.62e4])
    T_s_a = pin.SE3(pin.exp3(np.array([0.1, -0.2, 0.3])), np.array([0.35, 0.05, 0.2]))
    C_a = tcp_compliance(np.linalg.inv(K), T_s_a)
    w_a = np.array([10.0, -20.0, 100.0, 3.0, -1.0, 2.0])
    errors = []
    for scale in (1.0, 0.1, 0.01):
        w_s = T_s_a.dualAction @ (scale * w_a)  # wrench at the sensor
        delta = np.linalg.solve(K, w_s)
        T_s_sp = pin.SE3(pin.exp3(delta[3:]), delta[:3])
        motion = pin.log6(tcp_displacement(T_s_sp, T_s_a)).vector  # exact, tcp frame
        linear = C_a @ (scale * w_a)
        errors.append(np.linalg.norm(motion - linear) / np.linalg.norm(linear))
    assert errors[0] < 5e-3
    assert errors[1] < errors[0] / 5 and errors[2] < errors[1] / 5  # second order


def test_assumed_compliance_models_differ_as_documented() -> None:
    K = np.diag([1.95e6, 1.05e6, 1.05e6, 3.643e4, 3.62e4, 3.62e4])
    T_s_a = pin.SE3(np.eye(3), np.array([0.35, 0.0, 0.2]))
    C_a = tcp_compliance(np.linalg.inv(K), T_s_a)
    paper = assumed_compliance("paper", K, T_s_a)
    np.testing.assert_allclose(np.diag(paper), 1 / np.diag(K))
    diagonal = assumed_compliance("tcp_diagonal", K, T_s_a)
    np.testing.assert_allclose(diagonal, np.diag(np.diag(C_a)))
    # c_z at the tcp: sensor c_z plus c_β d_x² from the tilt through the lever arm.
    assert diagonal[2, 2] == pytest.approx(1 / 1.05e6 + 0.35**2 / 3.62e4, rel=1e-12)
    decoupled = assumed_compliance("tcp_decoupled", K, T_s_a)
    assert decoupled[0, 2] == pytest.approx(-0.35 * 0.2 / 3.62e4, rel=1e-12)
    assert np.all(decoupled[:3, 3:] == 0.0)
    coupled = assumed_compliance("tcp_coupled", K, T_s_a, environment=np.full(6, 1e-7))
    np.testing.assert_allclose(coupled, C_a + 1e-7 * np.eye(6), rtol=1e-12, atol=1e-20)
