"""§4.1: the expected rotation φ0, the detection factor δ, and the compensations (28)-(30)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from fcctl.config.models import DetectionConfig
from fcctl.control.compensation import inhibit_rotation, inhibit_translation, nominal_orientation
from fcctl.control.desired_pose import tcp_displacement
from fcctl.control.detection import (
    PointSurfaceDetector,
    SurfaceOrientationFilter,
    expected_rotation,
)
from fcctl.spatial import tcp_compliance

positive = st.floats(1e-7, 1e-3)
lever = st.floats(0.05, 0.8)
small = st.floats(-1e-3, 1e-3)


def _printed(c: tuple[float, ...], dx: float, dz: float, x: float, y: float, z: float):
    """The paper's (25)-(27), as printed (dy = 0, diagonal compliance, ˢR_a = I)."""
    cx, cy, cz, ca, cb, cg = c
    den_y = cy + dx * dx * cg + dz * dz * ca
    eq25 = dx * cg * y / den_y  # printed as α
    eq26 = (cb * cz * dz * x - cb * cx * dx * z) / (cx * cz + dz * dz * cb * cz + dx * dx * cb * cx)
    eq27 = -dz * ca * y / den_y  # printed as γ
    return eq25, eq26, eq27


def _term_scale(c: tuple[float, ...], dx: float, dz: float, x: float, y: float, z: float):
    """The size of the largest term of (25)-(27) before their numerators cancel: the scale of
    the rounding error of any evaluation of them. The results alone are no scale: (26) is
    exactly 0 for c_x = c_z, d_x = d_z, x = z, where the model rounds to ~1e-24."""
    cx, cy, cz, ca, cb, cg = c
    den_y = cy + dx * dx * cg + dz * dz * ca
    den_26 = cx * cz + dz * dz * cb * cz + dx * dx * cb * cx
    terms = (
        abs(dx * cg * y) / den_y,
        abs(cb * cz * dz * x) / den_26,
        abs(cb * cx * dx * z) / den_26,
        abs(dz * ca * y) / den_y,
    )
    return max(*terms, 1e-300)


@settings(max_examples=200, deadline=None)
@given(c=st.tuples(*[positive] * 6), dx=lever, dz=lever, x=small, y=small, z=small)
@example(  # (26) cancels to exactly 0 as printed; the model rounds to -1.3e-24 (found by CI)
    c=(3.747277247576912e-4, 1e-3, 3.747277247576912e-4, 5.108459901170155e-4, 1e-7, 1.757934e-4),
    dx=0.5,
    dz=0.5,
    x=4.5556497616978074e-4,
    y=0.0,
    z=4.5556497616978074e-4,
)
def test_phi0_against_the_printed_closed_forms(c, dx, dz, x, y, z) -> None:
    """For d_y = 0 and C_s = diag(c): (26) follows from the model (17)-(24) as printed; the
    printed (25) and (27) have their left-hand sides exchanged — (25) is the model's γ0 and
    (27) its α0 (a force along y with the lever (d_x, 0, d_z) puts the moment
    (−d_z f_y, 0, d_x f_y) on the sensor)."""
    C_a = tcp_compliance(np.diag(c), pin.SE3(np.eye(3), np.array([dx, 0.0, dz])))
    alpha0, beta0, gamma0 = expected_rotation(C_a, np.array([x, y, z]))
    eq25, eq26, eq27 = _printed(c, dx, dz, x, y, z)
    scale = _term_scale(c, dx, dz, x, y, z)
    assert beta0 == pytest.approx(eq26, rel=1e-9, abs=1e-12 * scale)
    assert gamma0 == pytest.approx(eq25, rel=1e-9, abs=1e-12 * scale)
    assert alpha0 == pytest.approx(eq27, rel=1e-9, abs=1e-12 * scale)


def test_the_printed_eq25_is_not_the_models_alpha() -> None:
    c = (1 / 1.95e6, 1 / 1.05e6, 1 / 1.05e6, 1 / 3.643e4, 1 / 3.629e4, 1 / 3.629e4)
    C_a = tcp_compliance(np.diag(c), pin.SE3(np.eye(3), np.array([0.35, 0.0, 0.2])))
    alpha0, _, gamma0 = expected_rotation(C_a, np.array([0.0, 1e-4, 0.0]))
    eq25, _, eq27 = _printed(c, 0.35, 0.2, 0.0, 1e-4, 0.0)
    assert alpha0 < 0.0 < eq25  # opposite signs: (25) as printed cannot be α0
    assert alpha0 == pytest.approx(eq27) and gamma0 == pytest.approx(eq25)


def _spd(rng: np.random.Generator) -> np.ndarray:
    A = rng.normal(size=(6, 6))
    return A @ A.T + np.diag([2e6, 1e6, 1e6, 3e4, 3e4, 3e4])


@pytest.mark.parametrize("seed", range(5))
def test_phi0_against_the_exact_transforms_for_a_general_set_up(seed: int) -> None:
    """General ˢR_a, full 6×6 compliance: a pure tcp force, moved to the sensor exactly
    (17)-(18), deflects it by an exact ˢT_s' = exp(C_s w_s); the exact tcp displacement (11)
    has the translation p and rotation φ. φ0(p) approaches φ as the force shrinks (the twist
    approximation of (23)-(24) is first order)."""
    rng = np.random.default_rng(seed)
    K = _spd(rng)
    T_s_a = pin.SE3(pin.exp3(rng.normal(size=3) * 0.5), rng.normal(size=3) * 0.3)
    C_a = tcp_compliance(np.linalg.inv(K), T_s_a)
    force = rng.normal(size=3) * 100.0
    errors = []
    for scale in (1.0, 0.1, 0.01):
        w_s = T_s_a.dualAction @ np.concatenate((scale * force, np.zeros(3)))
        delta = np.linalg.solve(K, w_s)
        T_a_ap = tcp_displacement(pin.SE3(pin.exp3(delta[3:]), delta[:3]), T_s_a)
        phi = pin.log3(T_a_ap.rotation)
        phi0 = expected_rotation(C_a, T_a_ap.translation)
        errors.append(np.linalg.norm(phi0 - phi) / np.linalg.norm(phi))
    assert errors[0] < 0.05
    assert errors[1] < errors[0] / 5 and errors[2] < errors[1] / 5


#: The default set-up: the sensor's stiffness at its centre (sensor frame, SI: N/m, N m/rad)
#: and the tcp's lever from that centre, d = ˢp_a [m] (ˢR_a = I), tool.tcp_offset.
K_SENSOR = np.diag([1.95e6, 1.05e6, 1.05e6, 3.643e4, 3.629e4, 3.629e4])
LEVER = np.array([0.35, 0.0, 0.2])


def _detector(**changes: object) -> PointSurfaceDetector:
    C_a = tcp_compliance(np.linalg.inv(K_SENSOR), pin.SE3(np.eye(3), LEVER))
    config = DetectionConfig(**changes)  # type: ignore[arg-type]
    return PointSurfaceDetector(config, C_a, np.full(3, 0.8), 0.01)


def _point_contact_reading() -> tuple[np.ndarray, ...]:
    """The reading when a surface pushes the tip back with 100 N along tcp z, from the statics
    of the contact, not from the detector's compliance: the force f at the tcp puts f and the
    moment d × f on the sensor centre, which deflects by δ = K⁻¹ (f, d × f); the tcp, rigidly
    d from the centre, moves by p = δ_p + δ_φ × d and turns by δ_φ (small deflections)."""
    f = np.array([0.0, 0.0, -100.0])  # on the tool [N], tcp frame = sensor frame axes
    delta = np.linalg.solve(K_SENSOR, np.concatenate((f, np.cross(LEVER, f))))
    p = delta[:3] + np.cross(delta[3:], LEVER)
    phi = delta[3:]
    # 35 N m about y: the tool tilts by 35 / 3.629e4 = 0.96 mrad and the tip moves 0.19 mm
    # along x with it (0.96e-3 · 0.2 m).
    assert phi[1] == pytest.approx(35.0 / 3.629e4) and p[0] == pytest.approx(0.2 * phi[1])
    return np.array([0.0, 0.0, 100.0, 0.0, 0.0, 0.0]), p, phi


def test_point_surface_contact_is_detected() -> None:
    """No torque and ᵃφ_a' = φ0, with the surface orientation never read: δ = 1."""
    detector = _detector()
    wrench, p, phi = _point_contact_reading()
    for _ in range(200):
        result = detector.update(wrench, p, phi, np.zeros(3))
    assert result.delta == 1.0 and result.condition_orientation == 1.0
    assert result.rotation_error < 1e-12
    assert result.object_rotation_std > 0.04  # still the uncertainty of the first touch


def test_full_contact_with_a_small_torque_is_not_taken_for_point_contact() -> None:
    """A clear torque: condition 1 fails and the tcp orientation is read as the surface's;
    once aligned, the torque is small again, but the estimate is certain and agrees with the
    tcp: condition 2 keeps δ at 0. Without condition 2, δ would return to 1."""
    surface = np.array([0.0, 0.002, 0.0])
    for check, expected in ((True, 0.0), (False, 1.0)):
        detector = _detector(orientation_check=check)
        wrench, p, phi = _point_contact_reading()
        torque = np.array([0.0, 0.0, 100.0, 0.0, 12.0, 0.0])
        for _ in range(100):
            result = detector.update(torque, p, phi, surface)
        assert result.delta == 0.0 and result.condition_torque == 0.0
        for _ in range(100):  # aligned: no torque any more
            result = detector.update(wrench, p, phi, surface)
        np.testing.assert_allclose(result.object_rotation, surface, atol=1e-5)
        assert result.delta == expected


def test_the_ringing_after_an_impact_is_no_reading_of_the_surface() -> None:
    """A torque that swings from cycle to cycle (the tool ringing) leaves the estimate
    uncertain, so point contact is still assumed afterwards."""
    detector = _detector()
    wrench, p, phi = _point_contact_reading()
    for k in range(30):
        ringing = wrench.copy()
        ringing[4] = 40.0 * (-1) ** k * np.exp(-k / 10)
        detector.update(ringing, p, phi, np.array([0.0, 0.001 * (-1) ** k, 0.0]))
    for _ in range(50):
        result = detector.update(wrench, p, phi, np.zeros(3))
    assert result.object_rotation_std > 0.04
    assert result.delta == 1.0


def test_the_surface_filter_is_filterpys_kalman_filter_on_the_same_model() -> None:
    """The scalar recursions equal filterpy's KalmanFilter with F = H = I, P0 = p0 I, Q = q I
    and R = r I per reading (Joseph-form covariance there), over predictions with and without
    readings of varying weight."""
    from filterpy.kalman import KalmanFilter

    rng = np.random.default_rng(5)
    p0, q = 0.05, 1e-8
    reference = KalmanFilter(dim_x=3, dim_z=3)
    reference.x, reference.F, reference.H = np.zeros(3), np.eye(3), np.eye(3)
    reference.P, reference.Q = np.eye(3) * p0**2, np.eye(3) * q
    scalar = SurfaceOrientationFilter(p0, q)
    for k in range(400):
        reference.predict()
        scalar.predict()
        if k % 3:  # two cycles in three carry a reading
            z = 0.002 * rng.normal(size=3)
            r = 1e-6 / rng.uniform(0.01, 1.0)
            reference.update(z, R=np.eye(3) * r)
            scalar.update(z.tolist(), r)
        np.testing.assert_allclose(scalar.x, np.ravel(reference.x), rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(np.diag(reference.P), scalar.p, rtol=1e-9)
        assert np.allclose(reference.P, np.eye(3) * scalar.p, rtol=1e-9, atol=0.0)
    assert scalar.std == pytest.approx(math.sqrt(float(reference.P[0, 0])), rel=1e-9)


DP = np.array([3e-3, 1e-3, 4e-4])  # xd − xr [m]
DPHI = np.array([0.001, 0.05, -0.002])  # φd − φr [rad]


def test_eq28_inhibits_the_rotation_inside_the_band() -> None:
    np.testing.assert_allclose(inhibit_rotation(DPHI, 1.0, 0.0, 2e-4), 0.0, atol=1e-15)
    np.testing.assert_allclose(inhibit_rotation(DPHI, 1.0, 1e-4, 2e-4), 0.5 * DPHI)
    np.testing.assert_array_equal(inhibit_rotation(DPHI, 0.0, 0.0, 2e-4), DPHI)
    assert inhibit_rotation(DPHI, 1.0, 3e-4, 2e-4) is DPHI  # outside the band: unchanged


def test_eq30_turns_the_tool_back_by_its_deflection() -> None:
    deflection = np.array([0.0, 1e-3, 0.0])
    np.testing.assert_allclose(
        nominal_orientation(DPHI, 1.0, 0.0, 2e-4, deflection), -deflection, atol=1e-15
    )
    half = nominal_orientation(DPHI, 1.0, 1e-4, 2e-4, deflection)
    np.testing.assert_allclose(half, 0.5 * DPHI - 0.5 * deflection)
    assert nominal_orientation(DPHI, 1.0, 5e-4, 2e-4, deflection) is DPHI


def test_eq29_inhibits_the_lateral_drift_only() -> None:
    held = inhibit_translation(DP, 1.0, 5e-6, 2e-5, np.array([0.0, 0.0, 1.0]))
    np.testing.assert_allclose(held, [0.25 * DP[0], 0.25 * DP[1], DP[2]], atol=1e-15)
    assert inhibit_translation(DP, 1.0, 3e-5, 2e-5, np.array([0.0, 0.0, 1.0])) is DP
    tilted = np.array([0.0, 0.6, 0.8])  # pressing direction across two axes
    moved = inhibit_translation(DP, 1.0, 0.0, 2e-5, tilted)
    np.testing.assert_allclose(moved, float(DP @ tilted) * tilted, atol=1e-15)


def test_a_revised_deviation_round_trips_to_a_pose() -> None:
    from fcctl.control.reference import deviation, displaced

    T_r = pin.SE3(pin.exp3(np.array([0.0, 1.5707963, 0.0])), np.array([1.85, 0.0, 0.45]))
    x = np.concatenate((DP, DPHI))
    np.testing.assert_allclose(deviation(T_r, displaced(T_r, x)), x, atol=1e-15)
