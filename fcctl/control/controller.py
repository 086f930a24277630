"""The force controller that runs every interface cycle T0 (docs/design.md §4).

It sees only what the ports give it (fcctl.ports): the robot's measured joint positions and
the sensor's sampled deflection, and the newest object measurement when an object is tracked.
From them it computes a desired pose — never motion increments — and hands the robot a
predictive trajectory segment (§2). Its model of the robot has its own `pin.Data` (inside
`ArmKinematics`).

Each job is a part with its own state: the tare (`Tare`), the phases and the force ramp
(`PhaseMachine`, `ForceRamp`), the §4.1 detection (`PointSurfaceDetector`), the stage's
compensation (`StageCompensation`), the smoothing and its segment (`PoseSmoothing`), a moving
reference with tracking and impedance (`MovingContact`), and the baseline of direct control
(`DirectContact`). `ForceController.cycle` strings them together in the paper's order.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from fcctl.config.models import ExperimentConfig
from fcctl.control.compensation import NO_BAND_INPUTS, StageCompensation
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
from fcctl.control.direct import DirectContact, DirectLaw, tool_natural_frequency, tune
from fcctl.control.impedance import ImpedanceAdaptation
from fcctl.control.moving import MovingContact
from fcctl.control.phases import ForceRamp, PhaseMachine
from fcctl.control.reference import MovingReference, ObjectEstimate, Reference
from fcctl.control.smoothing import PoseSmoothing
from fcctl.control.tare import Tare
from fcctl.control.world_model import ControllerModel
from fcctl.model.arm import ArmKinematics
from fcctl.ports import LazyKnots, ObjectMeasurement, RobotState, Segment, SensorReading
from fcctl.spatial import deflection_to_se3, tcp_compliance, wrench_transform

AXES = ("x", "y", "z", "alpha", "beta", "gamma")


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


@dataclass(slots=True)  # made every cycle: no frozen __init__ on the hot path
class Measured:
    """This cycle's measurement, as the controller reads it.

    Attributes:
        T_w_a: x_a, forward kinematics of the nominal tcp from the measured joints.
        deflection: the tared sensor deflection (x, y, z, α, β, γ), sensor frame [m, rad].
        wrench_tcp: the wrench the robot exerts, at the tcp, tcp frame [N, N m].
        T_a_ap: ᵃT_a', the measured displacement of the real tcp, eq. (11).
        rotation_tcp: ᵃφ_a' = log₃ of its rotation [rad].
    """

    T_w_a: pin.SE3
    deflection: np.ndarray
    wrench_tcp: np.ndarray
    T_a_ap: pin.SE3
    rotation_tcp: np.ndarray


class ForceController:
    """Explicit force control with a compliant sensor (§3), the §4 compensation of the
    configured stage, and the §2 variants (moving reference, impedance, direct control)."""

    def __init__(
        self,
        config: ExperimentConfig,
        kinematics: ArmKinematics,
        reference: Reference,
        model: ControllerModel,
    ) -> None:
        """Args:
        config: the experiment (the controller's and the interface's sections, the task).
        kinematics: the arm's tcp kinematics, with the tcp of `model`.
        reference: the programmed path x_r.
        model: what the controller assumes about sensor, tool and compliances
            (`controller_model`); it reads nothing of the plant's sections.
        """
        ctrl = config.controller
        mount = model.mount
        self.kin = kinematics
        self.reference = reference
        self.period = period = config.interface.period
        self.horizon = config.interface.horizon_cycles
        self.knot_offsets = period * np.arange(1, self.horizon + 1)  # knot i at t + (i+1)T0
        self.T_s_a = mount.T_s_a
        self.R_a_s = mount.T_s_a.inverse().rotation
        K_s = model.sensor_stiffness
        # The wrench the robot exerts, at the tcp, from a deflection: ᵃX_s* (−K_s δ).
        self.deflection_to_wrench_tcp = -(wrench_transform(mount.T_s_a.inverse()) @ K_s)
        C_s = model.sensor_compliance
        self.C = assumed_compliance(
            ctrl.compliance_model,
            K_s,
            mount.T_s_a,
            model.environment_compliance,
            model.robot_compliance,
        )
        self.point_surface_model = ctrl.contact_model == "point_surface"
        self.sensed = np.array([a in ctrl.sensed_axes for a in AXES])
        self.unsensed = not bool(self.sensed.all())
        # The segment's wrench serves only the robot's force feed-forward (§2.1).
        self.force_feedforward = ctrl.force_feedforward
        self._no_wrench = np.zeros(6)

        self.tare = Tare(
            C_s,
            model.tool_mass,
            model.tool_center_of_mass,
            np.array(config.plant.gravity, dtype=float),
            ctrl.tare.gravity_model,
        )
        self.phases = PhaseMachine(
            period,
            ctrl.tare.duration,
            reference.start,
            ctrl.contact_threshold,
            ctrl.contact_force == "approach",
        )
        self.ramp = ForceRamp(np.array(ctrl.desired_wrench, dtype=float), ctrl.force_ramp_time)
        # §4.1 detection with the sensor model seen at the tcp; it runs from the first contact.
        sensor = config.sensor
        self.detector = PointSurfaceDetector(
            ctrl.detection,
            tcp_compliance(C_s, mount.T_s_a),
            torque_noise(
                K_s, np.array(sensor.noise_std), np.array(sensor.quantization), mount.T_s_a
            ),
            period,
        )
        force = self.ramp.goal[:3]
        norm = float(np.linalg.norm(force))
        self.compensation = StageCompensation(
            ctrl.stage,
            ctrl.detection.phi1,
            ctrl.detection.x1,
            force / norm if norm > 0.0 else np.array([0.0, 0.0, 1.0]),
            mount.T_s_a.rotation,
            period,
            ctrl.detection.torque_filter_time_constant if ctrl.band_inputs == "low_pass" else 0.0,
        )
        self.smoothing = PoseSmoothing(period, ctrl.filter_time_constant, self.horizon)
        self.compensate_raw = ctrl.compensation_input == "raw"
        self.hold_segment = ctrl.segment == "hold"
        self.T_w_d: pin.SE3 | None = None  # the previous cycle's desired pose

        self.direct = (
            DirectContact(
                DirectLaw(
                    tune(config, self.C, tool_natural_frequency(mount.tool_inertia.matrix(), K_s))
                ),
                [i for i, a in enumerate("xyz") if a in ctrl.direct.axes],
                period,
                config.interface.latency_cycles + 1,
                ctrl.direct.execution == "increment",
            )
            if ctrl.type == "direct"
            else None
        )
        extrapolate = ctrl.extrapolation == "deviation"
        tracking = ObjectEstimate(config.tracking, extrapolate) if config.tracking.enabled else None
        imp = ctrl.impedance
        impedance = (
            ImpedanceAdaptation(
                np.array(imp.stiffness),
                np.array(imp.damping),
                np.array(imp.inertia),
                imp.horizon_cycles,
                period,
            )
            if imp.enabled
            else None
        )
        moves_in_contact = any(m.start + m.duration > reference.start for m in config.task.moves)
        self.moving = (
            MovingContact(
                reference,
                self.smoothing,
                period,
                extrapolate,
                tracking,
                impedance,
                # §2.2: f_d from ʳx_d with the assumed stiffness of each DOF alone (the others
                # free of load), 1/C_jj: what moving one DOF of the desired pose changes of its
                # force. The inverse of the coupled C would hold the other DOFs, which point
                # contact does not.
                np.diag(1.0 / np.diag(self.C)),
            )
            if tracking is not None or moves_in_contact or impedance is not None
            else None
        )

    @property
    def tracking(self) -> ObjectEstimate | None:
        """The estimate of a tracked object's motion, if any."""
        return self.moving.tracking if self.moving is not None else None

    def measured_wrench(self, joint_positions: np.ndarray, reading: np.ndarray) -> np.ndarray:
        """The wrench the robot exerts at the tcp, tcp frame [N, N m], from a sensor reading
        at the measured joints, with the tare as it stands now: what a cycle would measure
        (the wrench of a reading between two cycles, e.g. each robot packet of a drive)."""
        R_w_s = self.kin.tcp_pose(joint_positions).rotation @ self.R_a_s
        return np.asarray(self.deflection_to_wrench_tcp @ self.tare.deflection(reading, R_w_s))

    # -- the cycle -------------------------------------------------------------------------
    def cycle(
        self,
        robot: RobotState,
        sensor: SensorReading,
        measurement: ObjectMeasurement | None = None,
    ) -> CycleOutput:
        """One interface cycle: the robot's state and the sensor's reading in, the decision out.

        Args:
            robot: measured joint positions at the cycle's time t.
            sensor: the deflection sample of this cycle.
            measurement: the newest object measurement (tracking), if any.
        """
        t, phases, moving = robot.time, self.phases, self.moving
        T_w_a = self.kin.tcp_pose(robot.joint_positions)  # x_a, forward kinematics
        R_w_s = T_w_a.rotation @ self.R_a_s
        frame = None
        if moving is not None:
            moving.measure(measurement)
            frame = moving.frame(t, phases.contact_time)
        T_w_r = self.reference_pose(t, frame)
        if phases.in_tare:
            self.tare.add(sensor.deflection, R_w_s)  # tare
        phases.advance(t)
        deflection = self.tare.deflection(sensor.deflection, R_w_s)
        T_a_ap = tcp_displacement(deflection_to_se3(deflection), self.T_s_a)  # (11): ᵃT_a'
        measured = Measured(
            T_w_a,
            deflection,
            self.deflection_to_wrench_tcp @ deflection,
            T_a_ap,
            np.asarray(pin.log3(T_a_ap.rotation)),
        )
        if phases.touch(t, measured.wrench_tcp[:3], T_w_r) and moving is not None:
            frame = moving.frame(t, phases.contact_time)  # from now on the approach is held
        if not phases.in_contact:
            return self.free_space(t, T_w_r, frame, measured)
        if self.direct is not None:
            return self.direct_contact(t, frame, measured)
        return self.force_control(t, frame, measured)

    def reference_pose(self, t: float, frame: MovingReference | None) -> pin.SE3:
        """x_r now: moving, held where contact was made (a stationary object), or programmed."""
        if frame is not None:
            return frame.pose(t)
        if self.phases.in_contact and self.phases.T_w_r_contact is not None:
            return self.phases.T_w_r_contact
        return self.reference.pose(t)

    def force_control(
        self, t: float, frame: MovingReference | None, measured: Measured
    ) -> CycleOutput:
        """In contact: (10), (5)-(6), (7) or (8)-(9), §4.1, the stage's compensation,
        smoothing and segment."""
        T_w_contact = self.phases.T_w_r_contact
        assert T_w_contact is not None
        T_w_r = T_w_contact if frame is None else frame.pose(t)
        T_w_a, T_a_ap = measured.T_w_a, measured.T_a_ap
        w_d = self.ramp.at(t, self.phases.contact_time)
        T_w_o = object_pose(T_w_a, T_a_ap)  # (10), with ᵃT_a' of (11)
        T_o_d = desired_offset(self.C, w_d)  # (5)-(6)
        if self.point_surface_model:
            raw = desired_pose_point_surface(T_w_o, T_w_r, T_o_d.translation)  # (8)-(9)
        else:
            raw = desired_pose_all_sensed(T_w_o, T_o_d)  # (7), upper row
        if self.unsensed:
            raw = select_sensed(raw, T_w_r, self.sensed)  # (7), lower row
        # §4.1 on ᵃT_a', with the real tcp pose ʷT_a' = ʷT_o relative to the reference.
        detection = self.detector.update(
            measured.wrench_tcp,
            T_a_ap.translation,
            measured.rotation_tcp,
            pin.log3(T_w_r.actInv(T_w_o).rotation),
        )
        compensation, delta = self.compensation, detection.delta
        bands = (
            compensation.inputs(
                detection.rotation_error, measured.deflection, measured.rotation_tcp, T_w_r, T_w_a
            )
            if compensation.active
            else NO_BAND_INPUTS
        )
        # (28)-(30) revise the commanded desired pose, i.e. the smoothed one: they contract
        # its deviation from the reference each cycle (compensation_input: raw revises the
        # raw pose before the smoothing; tests/experiment/test_claims.py compares the two).
        if frame is None:
            previous = self.T_w_d if self.T_w_d is not None else T_w_r
            revised = compensation.pose(raw, T_w_r, delta, bands)
            if self.compensate_raw:  # (28)-(30) on the raw pose, then the smoothing
                T_w_d = self.smoothing.step(previous, revised)
            else:
                T_w_d = compensation.pose(self.smoothing.step(previous, raw), T_w_r, delta, bands)
            if self.hold_segment:  # every knot the new desired pose
                knots = LazyKnots(self.horizon, lambda _: T_w_d)
            else:
                knots = self.smoothing.segment(T_w_d, revised)
            return self.output(t, T_w_r, T_w_d, measured, w_d, knots, detection=detection)
        assert self.moving is not None
        decision = self.moving.contact(
            t,
            frame,
            T_w_r,
            raw,
            w_d,
            T_w_a,
            lambda x: compensation.deviation(x, delta, bands),
        )
        impedance = self.moving.impedance is not None
        return self.output(
            t,
            T_w_r,
            decision.desired_pose,
            measured,
            decision.desired_wrench_tcp,
            decision.knots,
            detection=detection,
            nominal_wrench_tcp=w_d if impedance else None,
            explicit_modification=decision.explicit_modification,
            modification=decision.modification,
        )

    def direct_contact(
        self, t: float, frame: MovingReference | None, measured: Measured
    ) -> CycleOutput:
        """In contact under direct control: the force error turns into motion increments."""
        assert self.direct is not None
        T_w_contact = self.phases.T_w_r_contact
        assert T_w_contact is not None
        T_w_r = frame.pose(t) if frame is not None else T_w_contact
        w_d = self.ramp.at(t, self.phases.contact_time)
        previous = self.T_w_d if self.T_w_d is not None else T_w_r
        T_w_d, knots, knot_times = self.direct.step(
            t, T_w_r, measured.T_w_a, measured.wrench_tcp, w_d, previous
        )
        return self.output(t, T_w_r, T_w_d, measured, w_d, knots, knot_times=knot_times)

    def free_space(
        self, t: float, T_w_r: pin.SE3, frame: MovingReference | None, measured: Measured
    ) -> CycleOutput:
        """Before contact the programmed path is known ahead: the segment predicts it (§2)."""
        period = self.period
        path = (
            self.reference if frame is None or self.moving is None else self.moving.free_path(frame)
        )
        knots = LazyKnots(self.horizon, lambda i: path.pose(t + (i + 1) * period))
        return self.output(t, T_w_r, T_w_r, measured, np.zeros(6), knots)

    def output(
        self,
        t: float,
        T_w_r: pin.SE3,
        T_w_d: pin.SE3,
        measured: Measured,
        w_d: np.ndarray,
        knots: Sequence[pin.SE3],
        *,
        knot_times: np.ndarray | None = None,
        detection: Detection | None = None,
        nominal_wrench_tcp: np.ndarray | None = None,
        explicit_modification: np.ndarray | None = None,
        modification: np.ndarray | None = None,
    ) -> CycleOutput:
        """The cycle's decision: the segment for the robot, the rest for the log."""
        self.T_w_d = T_w_d
        R_w_a = measured.T_w_a.rotation
        segment = Segment(
            sent_at=t,
            knot_times=t + self.knot_offsets if knot_times is None else knot_times,
            poses=knots,
            wrench_world=np.concatenate((R_w_a @ w_d[:3], R_w_a @ w_d[3:]))
            if self.force_feedforward
            else self._no_wrench,
        )
        return CycleOutput(
            time=t,
            phase=self.phases.phase,
            reference_pose=T_w_r,
            desired_pose=T_w_d,
            actual_pose=measured.T_w_a,
            measured_wrench_tcp=measured.wrench_tcp,
            desired_wrench_tcp=w_d,
            measured_rotation_tcp=measured.rotation_tcp,
            detection=detection,
            segment=segment,
            nominal_wrench_tcp=nominal_wrench_tcp,
            explicit_modification=explicit_modification,
            modification=modification,
        )
