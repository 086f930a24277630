"""Detection of point-surface contact, paper §4.1, for a general ˢT_a and 6×6 compliance.

In point-surface contact the tcp carries a force but no torque. The sensor then sees the
wrench (17)-(18), ms = d × f, and deflects by (19)-(20); at the tcp this is a translation and
a rotation, (23)-(24). The rotation is fully determined by the translation: the expected
rotational displacement φ0 = C_φp C_pp⁻¹ ᵃp_a', with C = ᵃX_s C_s ᵃX_sᵀ the compliance seen at
the tcp. For ˢR_a = I, d_y = 0 and a diagonal C_s this is the paper's (25)-(27) — except that
the printed (25) and (27) have their left-hand sides exchanged: the model gives
α0 = −c_α d_z y / (c_y + c_γ d_x² + c_α d_z²) and γ0 = c_γ d_x y / (…), i.e. (25) is the
expression for γ and (27) the one for α (a force along y with the lever (d_x, 0, d_z) puts the
moment (−d_z f_y, 0, d_x f_y) on the sensor). (26) for β follows from the model as printed.

Condition 1: no torque at the tcp, judged against the measurement noise, with the measured
rotation ᵃφ_a' near φ0 (within φ1). Condition 2: a Kalman filter estimates the object (surface)
orientation; the tcp orientation is a reading of it only when a torque says the faces are in
full contact. Point-surface contact is assumed when the estimate is uncertain (first touch is
usually at a single point) or far from the tcp orientation; that distinguishes the small
torque of the goal pose (6-DOF contact), which without it would make the controller swing
between controlling the orientation and dropping it. δ = condition 1 × condition 2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from fcctl.config.models import DetectionConfig


def expected_rotation(tcp_compliance: np.ndarray, translation_tcp: np.ndarray) -> np.ndarray:
    """φ0: rotational displacement at the tcp that a pure tcp force causes, given the
    translational displacement it causes (§4.1, model (17)-(24)).

    Args:
        tcp_compliance: 6×6 compliance at the tcp, tcp frame (f, m) → (p, φ), SI.
        translation_tcp: measured translational displacement ᵃp_a' [m], tcp frame.

    Returns:
        φ0 [rad], tcp frame.
    """
    return np.asarray(rotation_per_translation(tcp_compliance) @ translation_tcp)


def rotation_per_translation(tcp_compliance: np.ndarray) -> np.ndarray:
    """G = C_φp C_pp⁻¹ [rad/m]: φ0 = G ᵃp_a' (constant for a given compliance)."""
    C_pp, C_phi_p = tcp_compliance[:3, :3], tcp_compliance[3:, :3]
    return np.asarray(np.linalg.solve(C_pp.T, C_phi_p.T).T)


#: Condition 1: the low-passed tcp torque, in units of its threshold (the noise band), over
#: which "no torque" fades from 1 to 0.
NO_TORQUE_RAMP = (1.0, 2.0)
#: Condition 2: the same torque ratio over which a tcp orientation becomes a full reading of the
#: surface orientation (beyond the band of condition 1, so a torque there is the faces').
FULL_CONTACT_RAMP = (2.0, 4.0)
#: Condition 2: the change of the raw tcp torque within a cycle, in units of the threshold, over
#: which the tool stops counting as quasi-static (a ringing tool reads nothing).
RINGING_RAMP = (0.5, 1.0)


def ramp(value: float, low: float, high: float) -> float:
    """0 below `low`, 1 above `high`, linear in between."""
    return float(min(1.0, max(0.0, (value - low) / (high - low))))


@dataclass(frozen=True, slots=True)
class Detection:
    """Outcome of one detection cycle."""

    delta: float  # δ ∈ [0, 1]; 1: point-surface contact
    condition_torque: float  # condition 1 ∈ [0, 1]
    condition_orientation: float  # condition 2 ∈ [0, 1]
    phi0: np.ndarray  # expected rotation φ0 [rad], tcp frame
    rotation_error: float  # |ᵃφ_a' − φ0| [rad]
    object_rotation: np.ndarray  # surface orientation estimate, reference frame [rad]
    object_rotation_std: float  # its σ (largest) [rad]


class SurfaceOrientationFilter:
    """Kalman filter of the surface orientation (condition 2), a rotation vector x [rad].

    Model: a random walk x_k+1 = x_k + w, w ~ N(0, q I) (F = I, Q = q I), read directly
    z = x + v, v ~ N(0, r I) (H = I, R = r I). From P0 = p0 I every covariance stays a
    multiple of I, so the filter is three scalar recursions sharing one variance p:

        predict   p ← p + q
        update    K = p / (p + r),  x ← x + K (z − x),  p ← (1 − K) p

    This is filterpy's `KalmanFilter(dim_x=3, dim_z=3)` with those matrices, to rounding
    (tests/control/test_detection.py runs both side by side). It is written out because the
    general filter costs what matters here: `import filterpy` pulls in scipy.stats, 0.6 s in
    every sweep worker, and a predict + update with 3×3 matrices takes about 10 µs a cycle
    against well under 1 µs for these scalars.

    Args:
        initial_std: σ of P0 [rad]; process_variance: q per cycle [rad²].
    """

    __slots__ = ("p", "q", "x")

    def __init__(self, initial_std: float, process_variance: float) -> None:
        self.x = [0.0, 0.0, 0.0]
        self.p = initial_std**2
        self.q = process_variance

    def predict(self) -> None:
        self.p += self.q

    def update(self, z: list[float], variance: float) -> None:
        """Fold in a reading z with variance r = `variance` per axis."""
        gain = self.p / (self.p + variance)
        self.x = [x + gain * (zi - x) for x, zi in zip(self.x, z, strict=True)]
        self.p *= 1.0 - gain

    @property
    def std(self) -> float:
        """σ of the estimate per axis [rad]."""
        return math.sqrt(self.p)


class PointSurfaceDetector:
    """§4.1 detection with explicit state (the Kalman filter of the surface orientation).

    Args:
        config: detection parameters.
        tcp_compliance: 6×6 compliance of the sensor seen at the tcp (the sensor model, not
            the controller's assumed compliance for the desired offset).
        torque_noise: standard deviation of the measured tcp torque per axis [N m], from the
            sensor noise and resolution.
        period: controller period T0 [s].
    """

    def __init__(
        self,
        config: DetectionConfig,
        tcp_compliance: np.ndarray,
        torque_noise: np.ndarray,
        period: float,
    ) -> None:
        self.config = config
        self.C = np.asarray(tcp_compliance)
        self.G = rotation_per_translation(self.C)
        self.G_rows = self.G.tolist()  # rows of G as floats, for update
        self.torque_threshold = np.maximum(config.torque_sigmas * torque_noise, config.torque_floor)
        self.kf = SurfaceOrientationFilter(config.initial_std, config.process_std**2 * period)
        self.measurement_variance = config.measurement_std**2
        tau = config.torque_filter_time_constant
        self.torque_gain = 1.0 if tau == 0.0 else float(1.0 - np.exp(-period / tau))
        self.torque_list = [0.0, 0.0, 0.0]  # low-passed tcp torque [N m]
        self.last_torque: list[float] | None = None  # raw tcp torque of the previous cycle
        self.threshold_list = self.torque_threshold.tolist()

    def update(
        self,
        wrench_tcp: np.ndarray,
        translation_tcp: np.ndarray,
        rotation_tcp: np.ndarray,
        tcp_rotation_ref: np.ndarray,
    ) -> Detection:
        """One cycle.

        Args:
            wrench_tcp: measured wrench exerted by the robot at the tcp (tared), tcp frame.
            translation_tcp: measured ᵃp_a' [m]; rotation_tcp: measured ᵃφ_a' [rad].
            tcp_rotation_ref: orientation of the real tcp a' relative to the reference pose,
                rotation vector in the reference frame [rad] (a reading of the surface
                orientation when the faces are in full contact).
        """
        # Three-vectors as Python floats: at one cycle every T0, numpy's per-call overhead
        # on them would cost more than the Kalman filter.
        cfg = self.config
        # φ0 = G ᵃp_a' (expected_rotation with its constant gain), summed left to right in
        # floats: numpy's matmul may round otherwise (fused multiply-adds, depending on the
        # CPU's BLAS kernel), and the logs are to be the same wherever they are computed.
        t0, t1, t2 = translation_tcp.tolist()
        phi0 = np.array([g0 * t0 + g1 * t1 + g2 * t2 for g0, g1, g2 in self.G_rows])
        ex, ey, ez = (rotation_tcp - phi0).tolist()
        error = math.sqrt(ex * ex + ey * ey + ez * ez)
        # Condition 1: torque ≈ 0 against the noise, and ᵃφ_a' within φ1 of φ0. The torque is
        # low-passed: what persists is the contact's, the ringing of the tool is not.
        torque = wrench_tcp[3:].tolist()
        gain, threshold = self.torque_gain, self.threshold_list
        self.torque_list = [
            f + gain * (m - f) for f, m in zip(self.torque_list, torque, strict=True)
        ]
        torque_ratio = max(abs(f) / h for f, h in zip(self.torque_list, threshold, strict=True))
        no_torque = 1.0 - ramp(torque_ratio, *NO_TORQUE_RAMP)
        condition_torque = no_torque if error < cfg.phi1 else 0.0
        # Condition 2: the tcp orientation reads the surface only when a clear torque (beyond
        # the band of condition 1) says the faces are pressed together; the weight of the
        # reading grows with that torque.
        # Only a quasi-static tool makes the model (17)-(24) hold: a torque that changes by
        # more than the noise band within a cycle is the tool ringing (an impact), no reading.
        previous = torque if self.last_torque is None else self.last_torque
        change = max(abs(m - p) / h for m, p, h in zip(torque, previous, threshold, strict=True))
        self.last_torque = torque
        quasi_static = 1.0 - ramp(change, *RINGING_RAMP)
        kf = self.kf
        kf.predict()
        full_contact = ramp(torque_ratio, *FULL_CONTACT_RAMP) * quasi_static
        reference = tcp_rotation_ref.tolist()
        if full_contact > 0.0:
            kf.update(reference, self.measurement_variance / full_contact)
        std = kf.std
        estimate = kf.x
        deviation = max(abs(e - r) for e, r in zip(estimate, reference, strict=True))
        if cfg.orientation_check:
            condition_orientation = max(
                ramp(std, *cfg.uncertain_std), ramp(deviation, *cfg.deviation)
            )
        else:
            condition_orientation = 1.0
        return Detection(
            delta=condition_torque * condition_orientation,
            condition_torque=condition_torque,
            condition_orientation=condition_orientation,
            phi0=phi0,
            rotation_error=error,
            object_rotation=np.array(estimate),
            object_rotation_std=std,
        )


def torque_noise(
    sensor_stiffness: np.ndarray, noise_std: np.ndarray, quantization: np.ndarray, T_s_a: pin.SE3
) -> np.ndarray:
    """Standard deviation of the measured tcp torque [N m] per axis, from the deflection
    noise and the resolution (uniform, q/√12) mapped through K and the wrench transform."""
    sigma = np.sqrt(np.asarray(noise_std) ** 2 + np.asarray(quantization) ** 2 / 12.0)
    X = np.asarray(T_s_a.inverse().dualAction) @ sensor_stiffness
    covariance = X @ np.diag(sigma**2) @ X.T
    return np.sqrt(np.diag(covariance)[3:])
