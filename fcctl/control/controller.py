"""The force controller that runs every interface cycle T0 (DESIGN.md §4).

It sees only what the interface gives it: the sampled sensor deflection and the measured joint
positions. From them it computes a desired pose — never motion increments — and hands a
predictive trajectory segment to the robot (§2). Its model of the robot has its own
`pin.Data` (inside `ArmKinematics`).

Cycle: tare → x_a from forward kinematics → object pose (10)-(13) → desired offset (5)-(6)
→ desired pose (7)-(9) → [§4 detection and compensation] → smoothing → [§2.2 impedance]
→ segment.

A stationary reference (the paper's experiments) keeps the desired pose: the smoothed pose
and its own future are the segment. A moving reference (a tracked object, §2, or a
programmed move in contact, contour following) is extrapolated over the segment, and so is
the deviation x_d − x_r of the desired pose from it, "preferably" as §2 says: the smoothing
then acts on the deviation, the reference carries the motion. `controller.type: direct` is
the baseline instead: the force error turns into motion increments (fcctl.control.direct).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from fcctl.config.models import ExperimentConfig
from fcctl.control.compensation import (
    inhibit_rotation,
    inhibit_translation,
    nominal_orientation,
)
from fcctl.control.compliance import assumed_compliance
from fcctl.control.desired_pose import (
    desired_offset,
    desired_pose_all_sensed,
    desired_pose_point_surface,
    object_pose,
    select_sensed,
    tcp_displacement,
)
from fcctl.control.detection import Detection, PointSurfaceDetector, torque_noise
from fcctl.control.direct import DirectLaw, tool_natural_frequency, tune
from fcctl.control.impedance import ImpedanceAdaptation
from fcctl.control.reference import MovingReference, ObjectEstimate, deviation, displaced
from fcctl.experiment.record import PHASE_APPROACH, PHASE_CONTACT, PHASE_FREE, PHASE_TARE
from fcctl.experiment.task import Reference
from fcctl.plant.measurement import ObjectMeasurement
from fcctl.robot.arm import ArmKinematics, MountGeometry
from fcctl.robot.inner_loop import LazyKnots, Segment
from fcctl.spatial import deflection_to_se3, skew, tcp_compliance, wrench_transform


@dataclass
class CycleOutput:
    """What one controller cycle decided, for the interface and for the log."""

    time: float
    phase: int
    reference_pose: pin.SE3
    desired_pose: pin.SE3
    actual_pose: pin.SE3
    measured_wrench_tcp: np.ndarray
    desired_wrench_tcp: np.ndarray
    measured_rotation_tcp: np.ndarray
    detection: Detection | None
    segment: Segment
    nominal_wrench_tcp: np.ndarray | None = None  # §2.2: f_d before the adaptation
    explicit_modification: np.ndarray | None = None  # §2.2: ʳx_e(k)
    modification: np.ndarray | None = None  # §2.2: ʳx_d(k)


class ForceController:
    """Explicit force control with a compliant sensor, paper §3 (stage `none`)."""

    def __init__(
        self,
        config: ExperimentConfig,
        kinematics: ArmKinematics,
        reference: Reference,
        mount: MountGeometry,
        sensor_stiffness: np.ndarray,
    ) -> None:
        ctrl = config.controller
        self.kin = kinematics
        self.reference = reference
        self.period = config.interface.period
        self.horizon = config.interface.horizon_cycles
        self.knot_offsets = self.period * np.arange(1, self.horizon + 1)  # knot i at t + (i+1)T0
        self.T_s_a = mount.T_s_a
        self.T_a_s = mount.T_s_a.inverse()
        self.X_a_s_wrench = wrench_transform(self.T_a_s)
        self.K_s = np.array(sensor_stiffness)
        # The wrench the robot exerts, at the tcp, from a deflection: ᵃX_s* (−K_s δ).
        self.deflection_to_wrench_tcp = -(self.X_a_s_wrench @ self.K_s)
        self.C_s = np.linalg.inv(self.K_s)
        self.C = assumed_compliance(
            ctrl.compliance_model,
            self.K_s,
            mount.T_s_a,
            np.array(ctrl.environment_compliance),
            np.array(ctrl.robot_compliance),
        )
        self.wrench_goal = np.array(ctrl.desired_wrench, dtype=float)
        # The segment's wrench serves only the robot's force feed-forward (§2.1).
        self.force_feedforward = ctrl.force_feedforward
        self._no_wrench = np.zeros(6)
        self.point_surface_model = ctrl.contact_model == "point_surface"
        axes = ("x", "y", "z", "alpha", "beta", "gamma")
        self.sensed = np.array([a in ctrl.sensed_axes for a in axes])
        self.unsensed = not bool(self.sensed.all())
        self.threshold = ctrl.contact_threshold
        self.ramp = ctrl.force_ramp_time
        tau = ctrl.filter_time_constant
        self.gain = 1.0 if tau == 0.0 else float(1.0 - np.exp(-self.period / tau))
        self.keep = 1.0 - self.gain  # share of the remaining distance left after one cycle
        self.stage = ctrl.stage
        # §4.1 detection with the sensor model seen at the tcp, and the §4 band widths.
        self.detection_config = ctrl.detection
        self.C_tcp = tcp_compliance(self.C_s, mount.T_s_a)
        sensor = config.sensor
        self.torque_noise = torque_noise(
            self.K_s, np.array(sensor.noise_std), np.array(sensor.quantization), mount.T_s_a
        )
        # §4.1 detection; it runs from the first contact on.
        self.detector = PointSurfaceDetector(
            self.detection_config, self.C_tcp, self.torque_noise, self.period
        )
        # Inputs of (28)-(30), low-passed like the torque of the detection (see band_inputs);
        # (30) in particular turns the tool back by the static part of ᵃφ_a': fed back raw,
        # the tool's own ringing is amplified (a 50 Hz oscillation of ±80 N).
        tau_band = ctrl.detection.torque_filter_time_constant
        self.rotation_gain = (
            1.0 if tau_band == 0.0 else float(1.0 - np.exp(-self.period / tau_band))
        )
        self.band_state: np.ndarray | None = None
        force = self.wrench_goal[:3]
        norm = float(np.linalg.norm(force))
        self.pressing_tcp = force / norm if norm > 0.0 else np.array([0.0, 0.0, 1.0])
        self.pressing_sensor = self.T_s_a.rotation @ self.pressing_tcp
        # Tare: mean reading in free space and the sensor orientation it was taken at.
        self.tare_end = ctrl.tare.duration
        self.gravity_model = ctrl.tare.gravity_model
        self.tool_mass = config.tool.mass
        self.tool_com = np.array(config.tool.center_of_mass, dtype=float)
        self.gravity = np.array(config.plant.gravity, dtype=float)
        # C_s · [I; [c]×] · m: gravity vector in sensor axes → deflection (linear in g).
        self._gravity_map = self.C_s @ np.vstack((np.eye(3), skew(self.tool_com))) * self.tool_mass
        self._tare_gravity = np.zeros(6)
        self._tare_sum = np.zeros(6)
        self._tare_n = 0
        self.tare = np.zeros(6)
        self.R_w_s_tare = np.eye(3)
        # §2: direct control, a moving reference, impedance.
        self.direct = (
            DirectLaw(
                tune(
                    config,
                    self.C,
                    tool_natural_frequency(mount.tool_inertia.matrix(), self.K_s),
                )
            )
            if ctrl.type == "direct"
            else None
        )
        self.direct_axes = [i for i, a in enumerate("xyz") if a in ctrl.direct.axes]
        self.knot_delay = config.interface.latency_cycles + 1  # direct: target after arrival
        self.direct_increment = ctrl.direct.execution == "increment"
        self.extrapolate = ctrl.extrapolation == "deviation"
        self.tracking = (
            ObjectEstimate(config.tracking, self.extrapolate) if config.tracking.enabled else None
        )
        imp = ctrl.impedance
        self.impedance = (
            ImpedanceAdaptation(
                np.array(imp.stiffness),
                np.array(imp.damping),
                np.array(imp.inertia),
                imp.horizon_cycles,
                self.period,
            )
            if imp.enabled
            else None
        )
        self.impedance_horizon = imp.horizon_cycles
        # §2.2: f_d from ʳx_d with the assumed stiffness of each DOF alone (the others free of
        # load), 1/C_jj: what moving one DOF of the desired pose changes of its force. The
        # inverse of the coupled C would hold the other DOFs, which point contact does not.
        self.K_tcp = np.diag(1.0 / np.diag(self.C))
        moves_in_contact = any(m.start + m.duration > reference.start for m in config.task.moves)
        self.moving_reference = (
            self.tracking is not None or moves_in_contact or self.impedance is not None
        )
        # Explicit state.
        self.phase = PHASE_TARE
        self.contact_time: float | None = None
        self.T_w_r_contact: pin.SE3 | None = None
        self.T_w_d: pin.SE3 | None = None
        self.deviation: np.ndarray | None = None  # moving reference: smoothed ʳx (p, φ)
        self.modification = np.zeros(6)  # §2.2: ʳx_d(k−1), the past value of (1)-(3)

    # -- pieces of the cycle ------------------------------------------------------------
    def gravity_deflection(self, R_w_s: np.ndarray) -> np.ndarray:
        """Deflection the tool weight causes at sensor orientation R_w_s: C_s · w_g [m, rad].

        w_g = (f, c × f) with f = m ˢR_w g: the weight at the centre of mass c, sensor frame.
        """
        return np.asarray(self._gravity_map @ (R_w_s.T @ self.gravity))

    def contact_deflection(self, reading: np.ndarray, R_w_s: np.ndarray) -> np.ndarray:
        """Reading minus tare (and, with the mass model, minus the change of the weight load)."""
        deflection = reading - self.tare
        if self.gravity_model:
            deflection = deflection - (self.gravity_deflection(R_w_s) - self._tare_gravity)
        return np.asarray(deflection)

    def desired_wrench(self, t: float) -> np.ndarray:
        if self.contact_time is None:
            return np.zeros(6)
        s = 1.0 if self.ramp == 0.0 else min(1.0, (t - self.contact_time) / self.ramp)
        return np.asarray(s * self.wrench_goal)

    def predicted_segment(self, T_w_d: pin.SE3, raw: pin.SE3) -> Sequence[pin.SE3]:
        """Knots at t + i·T0 (i = 1..H): the smoothed desired pose approaching `raw`.

        For a stationary object the raw desired pose is maintained (§2); the segment is the
        filter's own response to it, so that consecutive segments join without the velocity
        jumps a plain hold would cause at every cycle.
        """
        twist = pin.log6(T_w_d.inverse() * raw).vector
        keep = self.keep
        return LazyKnots(self.horizon, lambda i: T_w_d * pin.exp6(twist * (1.0 - keep ** (i + 1))))

    def detect(
        self,
        wrench_tcp: np.ndarray,
        T_a_ap: pin.SE3,
        rotation_tcp: np.ndarray,
        T_w_ap: pin.SE3,
        T_w_r: pin.SE3,
    ) -> Detection:
        """§4.1 on this cycle's measurement ᵃT_a' (ᵃφ_a' = log₃ of its rotation), with the real
        tcp pose ʷT_a' = ʷT_a ᵃT_a' (the object pose of (10)); the detector starts at the first
        contact."""
        real_ref = pin.log3(T_w_r.actInv(T_w_ap).rotation)
        return self.detector.update(wrench_tcp, T_a_ap.translation, rotation_tcp, real_ref)

    def band_inputs(
        self,
        detection: Detection,
        deflection: np.ndarray,
        rotation_tcp: np.ndarray,
        T_w_r: pin.SE3,
        T_w_a: pin.SE3,
    ) -> tuple[float, float, np.ndarray]:
        """Low-passed inputs of (28)-(30): |ᵃφ_a' − φ0|, the lateral sensor deflection
        √(sx² + sy²) and ᵃφ_a' (in reference axes). The revisions act on the commanded pose
        every cycle, so the noise of these readings would go straight into the command
        (10 µrad against φ1 = 0.2 mrad, 1.4 µm against x1 = 20 µm) and shake the tool on the
        stiff contact near its 47 Hz mode; filtered like the torque of the detection, they
        carry what persists."""
        p_s = deflection[:3]
        lateral = p_s - float(p_s @ self.pressing_sensor) * self.pressing_sensor
        raw = np.empty(5)
        raw[0] = detection.rotation_error
        raw[1] = math.sqrt(float(lateral @ lateral))
        raw[2:] = T_w_r.rotation.T @ (T_w_a.rotation @ rotation_tcp)
        if self.band_state is None:
            self.band_state = raw
        else:
            self.band_state += self.rotation_gain * (raw - self.band_state)
        state = self.band_state
        return float(state[0]), float(state[1]), state[2:]

    def compensate_deviation(
        self, x: np.ndarray, delta: float, bands: tuple[float, float, np.ndarray]
    ) -> np.ndarray:
        """The configured stage's revision (28), (29), (30) of a deviation ʳx = (xd − xr,
        φd − φr) from the reference pose."""
        if self.stage == "none":
            return x
        cfg = self.detection_config
        error, lateral, rotation_ref = bands
        dp, dphi = x[:3], x[3:]
        if self.stage == "4.4":
            dphi = nominal_orientation(dphi, delta, error, cfg.phi1, rotation_ref)  # (30)
        else:
            dphi = inhibit_rotation(dphi, delta, error, cfg.phi1)  # (28)
        if self.stage in ("4.3", "4.4"):
            dp = inhibit_translation(dp, delta, lateral, cfg.x1, self.pressing_tcp)  # (29)
        return np.concatenate((dp, dphi))

    def compensate(
        self, T_w_d: pin.SE3, T_w_r: pin.SE3, delta: float, bands: tuple[float, float, np.ndarray]
    ) -> pin.SE3:
        """`compensate_deviation` on a pose."""
        if self.stage == "none":
            return T_w_d
        return displaced(T_w_r, self.compensate_deviation(deviation(T_w_r, T_w_d), delta, bands))

    def moving_reference_now(self, t: float) -> MovingReference:
        """x_r as known in this cycle: the path (approach held from contact on), moved with
        the object displacement estimated now and, with extrapolation, its velocity."""
        if self.tracking is None:
            shift, velocity = np.zeros(3), np.zeros(3)
        else:
            shift, velocity = self.tracking.displacement(t), self.tracking.rate.copy()
        return MovingReference(self.reference, self.contact_time, shift, velocity, t)

    def moving_contact(
        self,
        t: float,
        frame: MovingReference,
        T_w_r: pin.SE3,
        raw: pin.SE3,
        w_d: np.ndarray,
        T_w_a: pin.SE3,
        compensated: Callable[[np.ndarray], np.ndarray],
    ) -> tuple[pin.SE3, Sequence[pin.SE3], np.ndarray, np.ndarray | None, np.ndarray | None]:
        """Desired pose and segment against a moving reference (§2, §2.2).

        The smoothing acts on the deviation ʳx of the desired pose from the reference; the
        compensation (28)-(30) revises it as it revises the pose of a stationary reference.
        The explicit modification ʳx_e(k+i) is the smoothed deviation and its own future;
        with impedance, (1)-(3) turn it into ʳx_d(k..k+n) and f_d. The segment's knots are
        the reference at their time (extrapolated; held without extrapolation) displaced by
        the future modification.

        Returns:
            desired pose, segment knots, desired wrench (tcp), ʳx_e(k) and ʳx_d(k) (None
            without impedance).
        """
        previous = self.deviation if self.deviation is not None else np.zeros(6)
        smoothed = previous + self.gain * (deviation(T_w_r, raw) - previous)
        explicit = compensated(smoothed)
        target = compensated(deviation(T_w_r, raw))
        self.deviation = explicit
        period, keep = self.period, self.keep
        if self.impedance is not None:
            share = 1.0 - keep ** np.arange(self.impedance_horizon + 1)
            future = explicit[:, None] + share[None, :] * (target - explicit)[:, None]
            plan = self.impedance.solve(future, self.modification)
            now = plan[:, 0].copy()
            self.modification = now
            R_ra = T_w_r.rotation.T @ T_w_a.rotation  # reference → tcp axes (≈ I in contact)
            change = plan[:, 0] - explicit
            w_d = w_d + self.K_tcp @ np.concatenate((R_ra.T @ change[:3], R_ra.T @ change[3:]))
            last = self.impedance_horizon

            def modification(i: int) -> np.ndarray:
                return np.asarray(plan[:, min(i, last)])
        else:
            now = explicit

            def modification(i: int) -> np.ndarray:
                return np.asarray(explicit + (1.0 - keep**i) * (target - explicit))

        if self.extrapolate:
            knots = LazyKnots(
                self.horizon,
                lambda i: displaced(frame.pose(t + (i + 1) * period), modification(i + 1)),
            )
        else:  # the desired pose held over the segment (§2: as for a stationary object)
            knots = LazyKnots(self.horizon, lambda i: displaced(T_w_r, modification(i + 1)))
        explicit_out = explicit if self.impedance is not None else None
        now_out = now if self.impedance is not None else None
        return displaced(T_w_r, now), knots, w_d, explicit_out, now_out

    def direct_contact(
        self, t: float, T_w_r: pin.SE3, T_w_a: pin.SE3, wrench_tcp: np.ndarray, w_d: np.ndarray
    ) -> pin.SE3:
        """Direct control: the next commanded pose, x_r displaced by the integrated
        increments along the controlled tcp axes (the others hold the reference)."""
        assert self.direct is not None
        error = np.zeros(3)
        axes = self.direct_axes
        error[axes] = (w_d[:3] - wrench_tcp[:3])[axes]
        offset_tcp = self.direct.step(error)
        R_ra = T_w_r.rotation.T @ T_w_a.rotation
        return pin.SE3(T_w_r.rotation, T_w_r.translation + T_w_r.rotation @ (R_ra @ offset_tcp))

    # -- the cycle -------------------------------------------------------------------------
    def cycle(
        self,
        t: float,
        reading: np.ndarray,
        q_measured: np.ndarray,
        measurement: ObjectMeasurement | None = None,
    ) -> CycleOutput:
        """One interface cycle at time t [s] with the sampled deflection and joint positions,
        and the newest object measurement (tracking)."""
        T_w_a = self.kin.tcp_pose(q_measured)
        R_w_s = T_w_a.rotation @ self.T_a_s.rotation
        if self.tracking is not None and measurement is not None:
            self.tracking.update(measurement)
        frame = self.moving_reference_now(t) if self.moving_reference else None
        if frame is not None:
            T_w_r = frame.pose(t)
        elif self.phase == PHASE_CONTACT and self.T_w_r_contact is not None:
            T_w_r = self.T_w_r_contact  # stationary object: the pose where contact was made
        else:
            T_w_r = self.reference.pose(t)
        if self.phase == PHASE_TARE:
            self._tare_sum += reading
            self._tare_n += 1
            self.tare = self._tare_sum / self._tare_n
            self.R_w_s_tare = R_w_s
            self._tare_gravity = self.gravity_deflection(R_w_s)
            if t + 0.5 * self.period >= self.tare_end:
                self.phase = PHASE_FREE
        if self.phase == PHASE_FREE and t + 0.5 * self.period >= self.reference.start:
            self.phase = PHASE_APPROACH
        deflection = self.contact_deflection(reading, R_w_s)
        wrench_tcp = self.deflection_to_wrench_tcp @ deflection  # exerted by the robot
        T_s_sp = deflection_to_se3(deflection)
        T_a_ap = tcp_displacement(T_s_sp, self.T_s_a)  # (11): ᵃT_a'
        rotation_tcp = pin.log3(T_a_ap.rotation)  # ᵃφ_a'
        detection = None

        if self.phase == PHASE_APPROACH and float(np.linalg.norm(wrench_tcp[:3])) > self.threshold:
            self.phase = PHASE_CONTACT
            self.contact_time = t
            self.T_w_r_contact = T_w_r
            if frame is not None:  # from now on the approach is held
                frame = self.moving_reference_now(t)
        nominal = explicit_out = modification_out = None
        knot_times = t + self.knot_offsets
        if self.phase == PHASE_CONTACT and self.direct is not None:
            w_d = self.desired_wrench(t)
            if frame is not None:
                T_w_r = frame.pose(t)
            else:
                assert self.T_w_r_contact is not None
                T_w_r = self.T_w_r_contact
            T_w_d = self.direct_contact(t, T_w_r, T_w_a, wrench_tcp, w_d)
            # The target one period after it arrives: no prediction. With `increment`, a
            # second knot one more increment on gives the interpolator the increment's rate.
            knots: Sequence[pin.SE3] = [T_w_d]
            knot_times = np.array([t + self.knot_delay * self.period])
            previous = self.T_w_d if self.T_w_d is not None else T_w_r
            if self.direct_increment:
                knots = [T_w_d, T_w_d * (previous.inverse() * T_w_d)]
                knot_times = t + self.period * np.array([self.knot_delay, self.knot_delay + 1])
        elif self.phase == PHASE_CONTACT:
            assert self.T_w_r_contact is not None
            # The programmed pose stays where contact was made, or moves (frame).
            T_w_r = self.T_w_r_contact if frame is None else frame.pose(t)
            w_d = self.desired_wrench(t)
            T_w_o = object_pose(T_w_a, T_a_ap)  # (10), with ᵃT_a' of (11) from above
            T_o_d = desired_offset(self.C, w_d)  # (5)-(6)
            if self.point_surface_model:
                raw = desired_pose_point_surface(T_w_o, T_w_r, T_o_d.translation)  # (8)-(9)
            else:
                raw = desired_pose_all_sensed(T_w_o, T_o_d)  # (7), upper row
            if self.unsensed:
                raw = select_sensed(raw, T_w_r, self.sensed)  # (7), lower row
            detection = self.detect(wrench_tcp, T_a_ap, rotation_tcp, T_w_o, T_w_r)
            bands = (
                self.band_inputs(detection, deflection, rotation_tcp, T_w_r, T_w_a)
                if self.stage != "none"
                else (0.0, 0.0, np.zeros(3))
            )
            delta = detection.delta

            def compensated(T: pin.SE3) -> pin.SE3:
                return self.compensate(T, T_w_r, delta, bands)

            def compensated_deviation(x: np.ndarray) -> np.ndarray:
                return self.compensate_deviation(x, delta, bands)

            # (28)-(30) revise the commanded desired pose, i.e. the smoothed one: they contract
            # its deviation from the reference each cycle. Applied to the raw pose instead,
            # (29) would multiply a raw deviation of a fraction of a millimetre by s/x1 with
            # x1 = 20 µm, a gain that makes the loop oscillate at the Nyquist frequency.
            if frame is None:
                previous = self.T_w_d if self.T_w_d is not None else T_w_r
                smoothed = previous * pin.exp6(
                    self.gain * pin.log6(previous.inverse() * raw).vector
                )
                T_w_d = compensated(smoothed)
                knots = self.predicted_segment(T_w_d, compensated(raw))
            else:
                nominal = w_d
                T_w_d, knots, w_d, explicit_out, modification_out = self.moving_contact(
                    t, frame, T_w_r, raw, w_d, T_w_a, compensated_deviation
                )
        else:
            w_d = np.zeros(6)
            T_w_d = T_w_r
            # The programmed path is known ahead: the segment predicts it (§2).
            period = self.period
            if frame is None:
                reference = self.reference
                knots = LazyKnots(self.horizon, lambda i: reference.pose(t + (i + 1) * period))
            else:
                path = frame if self.extrapolate else self.path_with_held_object(frame)
                knots = LazyKnots(self.horizon, lambda i: path.pose(t + (i + 1) * period))
        self.T_w_d = T_w_d
        R_w_a = T_w_a.rotation
        segment = Segment(
            sent_at=t,
            knot_times=knot_times,
            poses=knots,
            wrench_world=np.concatenate((R_w_a @ w_d[:3], R_w_a @ w_d[3:]))
            if self.force_feedforward
            else self._no_wrench,
        )
        return CycleOutput(
            time=t,
            phase=self.phase,
            reference_pose=T_w_r,
            desired_pose=T_w_d,
            actual_pose=T_w_a,
            measured_wrench_tcp=wrench_tcp,
            desired_wrench_tcp=w_d,
            measured_rotation_tcp=np.asarray(rotation_tcp),
            detection=detection,
            segment=segment,
            nominal_wrench_tcp=nominal if self.impedance is not None else None,
            explicit_modification=explicit_out,
            modification=modification_out,
        )

    @staticmethod
    def path_with_held_object(frame: MovingReference) -> MovingReference:
        """The programmed path ahead with the object where it was measured last (no
        extrapolation of its motion)."""
        return MovingReference(
            frame.reference, frame.approach_until, frame.displacement, np.zeros(3), frame.at
        )
