"""The force controller that runs every interface cycle T0 (DESIGN.md §4).

It sees only what the interface gives it: the sampled sensor deflection and the measured joint
positions. From them it computes a desired pose — never motion increments — and hands a
predictive trajectory segment to the robot (§2). Its model of the robot has its own
`pin.Data` (inside `ArmKinematics`).

Cycle: tare → x_a from forward kinematics → object pose (10)-(13) → desired offset (5)-(6)
→ desired pose (7)-(9) → [§4 detection and compensation] → smoothing → segment.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from fcctl.config.models import ExperimentConfig
from fcctl.control.compliance import assumed_compliance
from fcctl.control.desired_pose import (
    desired_offset,
    desired_pose_all_sensed,
    desired_pose_point_surface,
    object_pose,
    tcp_displacement,
)
from fcctl.experiment.record import PHASE_APPROACH, PHASE_CONTACT, PHASE_FREE, PHASE_TARE
from fcctl.experiment.task import Reference
from fcctl.robot.arm import ArmKinematics, MountGeometry
from fcctl.robot.inner_loop import LazyKnots, Segment
from fcctl.spatial import deflection_to_se3, skew, wrench_transform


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
    delta: float
    phi0: np.ndarray
    contact_detected: bool
    segment: Segment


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
        self.T_s_a = mount.T_s_a
        self.T_a_s = mount.T_s_a.inverse()
        self.X_a_s_wrench = wrench_transform(self.T_a_s)
        self.K_s = np.array(sensor_stiffness)
        self.C_s = np.linalg.inv(self.K_s)
        self.C = assumed_compliance(
            ctrl.compliance_model,
            self.K_s,
            mount.T_s_a,
            np.array(ctrl.environment_compliance),
            np.array(ctrl.robot_compliance),
        )
        self.wrench_goal = np.array(ctrl.desired_wrench, dtype=float)
        self.point_surface_model = ctrl.contact_model == "point_surface"
        self.threshold = ctrl.contact_threshold
        self.ramp = ctrl.force_ramp_time
        tau = ctrl.filter_time_constant
        self.gain = 1.0 if tau == 0.0 else float(1.0 - np.exp(-self.period / tau))
        self.keep = 1.0 - self.gain  # share of the remaining distance left after one cycle
        self.stage = ctrl.stage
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
        # Explicit state.
        self.phase = PHASE_TARE
        self.contact_time: float | None = None
        self.T_w_r_contact: pin.SE3 | None = None
        self.T_w_d: pin.SE3 | None = None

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

    # -- the cycle -------------------------------------------------------------------------
    def cycle(self, t: float, reading: np.ndarray, q_measured: np.ndarray) -> CycleOutput:
        """One interface cycle at time t [s] with the sampled deflection and joint positions."""
        T_w_a = self.kin.tcp_pose(q_measured)
        R_w_s = T_w_a.rotation @ self.T_a_s.rotation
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
        wrench_sensor = -(self.K_s @ deflection)  # exerted by the robot, at the sensor
        wrench_tcp = self.X_a_s_wrench @ wrench_sensor
        T_s_sp = deflection_to_se3(deflection)
        rotation_tcp = pin.log3(tcp_displacement(T_s_sp, self.T_s_a).rotation)  # ᵃφ_a'

        if self.phase == PHASE_APPROACH and float(np.linalg.norm(wrench_tcp[:3])) > self.threshold:
            self.phase = PHASE_CONTACT
            self.contact_time = t
            self.T_w_r_contact = T_w_r
        if self.phase == PHASE_CONTACT:
            assert self.T_w_r_contact is not None
            T_w_r = self.T_w_r_contact  # the programmed pose stays where contact was made
            w_d = self.desired_wrench(t)
            T_w_o = object_pose(T_w_a, T_s_sp, self.T_s_a)  # (10)-(11)
            T_o_d = desired_offset(self.C, w_d)  # (5)-(6)
            if self.point_surface_model:
                raw = desired_pose_point_surface(T_w_o, T_w_r, T_o_d.translation)  # (8)-(9)
            else:
                raw = desired_pose_all_sensed(T_w_o, T_o_d)  # (7)
            previous = self.T_w_d if self.T_w_d is not None else T_w_r
            T_w_d = previous * pin.exp6(self.gain * pin.log6(previous.inverse() * raw).vector)
            knots = self.predicted_segment(T_w_d, raw)
        else:
            w_d = np.zeros(6)
            T_w_d = T_w_r
            # The programmed path is known ahead: the segment predicts it (§2).
            reference, period = self.reference, self.period
            knots = LazyKnots(self.horizon, lambda i: reference.pose(t + (i + 1) * period))
        self.T_w_d = T_w_d
        R_w_a = T_w_a.rotation
        segment = Segment(
            sent_at=t,
            knot_times=t + self.period * np.arange(1, self.horizon + 1),
            poses=knots,
            wrench_world=np.concatenate((R_w_a @ w_d[:3], R_w_a @ w_d[3:])),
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
            delta=0.0,
            phi0=np.zeros(3),
            contact_detected=False,
            segment=segment,
        )
