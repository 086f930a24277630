"""The closed loop: plant, sensor readout, controller and robot inner loop, stepped in time.

One stage is one simulation of the configured experiment with one compensation stage. The
loop records into preallocated `StageRecord` buffers; logs and plots are written afterwards
from the record. A failure (divergence) or an interruption ends the loop early and returns
the truncated record with its status, so that nothing recorded is lost and nothing looks
complete that is not.
"""

from __future__ import annotations

import time as wallclock
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from fcctl.config.models import ExperimentConfig, interface_cycles
from fcctl.control.controller import ForceController
from fcctl.control.direct import DirectGains
from fcctl.control.reference import Reference
from fcctl.errors import ConfigError, RunInterrupted, SimulationError
from fcctl.experiment.record import COMPLETE, FAILED, INTERRUPTED, StageRecord
from fcctl.model.arm import ArmKinematics, MountGeometry, load_arm
from fcctl.plant.measurement import ObjectTracker, SensorReadout
from fcctl.plant.multibody import Plant, sensor_stiffness
from fcctl.ports import RobotState, SensorReading
from fcctl.robot.inner_loop import InnerLoop, JointServo, payload_model
from fcctl.robot.interface import PacketSchedule
from fcctl.spatial import pose7, poses_from_deflections, rotate_inverse, se3_from_config

StopCheck = Callable[[], str | None]


@dataclass(frozen=True)
class InterfaceCounts:
    """What happened on the interface during a stage (§2).

    Attributes:
        sent, lost, late: packets the controller sent, that never arrived, that arrived late.
        stale: late packets dropped on arrival, a newer segment having arrived before them.
        starved_ticks: robot ticks past the end of its segment (holding the last knot).
    """

    sent: int = 0
    lost: int = 0
    late: int = 0
    stale: int = 0
    starved_ticks: int = 0


@dataclass
class StageOutcome:
    """A finished, failed or interrupted stage: its record and what the loop measured."""

    record: StageRecord
    error: SimulationError | RunInterrupted | None = None
    controller_seconds: np.ndarray = field(default_factory=lambda: np.zeros(0))
    wall_seconds: float = 0.0
    starved_ticks: int = 0
    interface: InterfaceCounts = InterfaceCounts()
    direct_gains: DirectGains | None = None


def record_groups(config: ExperimentConfig) -> frozenset[str]:
    """The optional record groups (and log topics) a config's features produce."""
    groups = set()
    if config.interface.packets.active or config.controller.type == "direct":
        groups.add("interface")
    if config.contact.object.moves or config.tracking.enabled:
        groups.add("object")
    if config.tracking.enabled:
        groups.add("tracking")
    if config.controller.impedance.enabled:
        groups.add("impedance")
    if config.controller.force_feedforward:
        groups.add("feedforward")
    return frozenset(groups)


class Setup:
    """Everything one stage needs, built from a resolved config."""

    def __init__(self, config: ExperimentConfig) -> None:
        self.config = config
        self.mount = MountGeometry.from_config(config)
        arm, flange_id = load_arm(
            config.robot.urdf, config.robot.flange_frame, se3_from_config(config.robot.base_pose)
        )
        if config.robot.armature is not None:
            if len(config.robot.armature) != arm.nv:
                raise ConfigError.single(
                    config.robot.urdf,
                    f"{len(config.robot.armature)} values for {arm.nv} joints",
                    path="robot.armature",
                )
            arm.armature = np.array(config.robot.armature, dtype=float)
        self.arm = arm
        self.flange_id = flange_id
        self.joint_names = tuple(arm.names[i] for i in range(1, arm.njoints))
        self.reference = Reference(config)
        self.K = sensor_stiffness(config)
        robot_kin = ArmKinematics(arm, flange_id, self.mount.T_f_a)
        seed = (
            np.array(config.robot.ik_seed) if config.robot.ik_seed is not None else pin.neutral(arm)
        )
        if len(seed) != arm.nq:
            raise ConfigError.single(
                config.robot.urdf,
                f"robot.ik_seed has {len(seed)} values, the arm has {arm.nq} joints",
                path="robot.ik_seed",
            )
        try:
            self.q0 = robot_kin.inverse(self.reference.pose(0.0), seed)
        except ValueError as exc:
            raise ConfigError.single(
                config.robot.urdf, f"start pose unreachable: {exc}", path="task.goal_pose"
            ) from None
        T_w_goal = se3_from_config(config.task.goal_pose)
        self.T_w_o = T_w_goal * se3_from_config(config.contact.object.offset)
        self.plant = Plant(config, arm, flange_id, self.mount, self.T_w_o)
        self.plant.set_arm(self.q0)
        self.servo = JointServo(
            config, payload_model(arm, flange_id, self.mount), self.q0, config.plant.step
        )
        self.inner = InnerLoop(config, robot_kin, self.servo, self.q0)
        self.controller = ForceController(
            config,
            ArmKinematics(arm, flange_id, self.mount.T_f_a),
            self.reference,
            self.mount,
            self.K,
        )
        cycles = interface_cycles(config)
        # One generator for the run, drawn in a fixed order: sensor noise, packets, tracking.
        rng = np.random.default_rng(config.seed)
        self.readout = SensorReadout(config.sensor, rng, cycles)
        packets = config.interface.packets
        self.packets = (
            PacketSchedule.draw(packets, cycles, rng)
            if packets.active
            else PacketSchedule.none(cycles)
        )
        self.tracker = (
            ObjectTracker(config.tracking, config.plant.step, config.task.duration, rng)
            if config.tracking.enabled
            else None
        )


def run_stage(config: ExperimentConfig, *, should_stop: StopCheck | None = None) -> StageOutcome:
    """Simulate one stage of the experiment.

    Args:
        config: resolved experiment config (its controller.stage is the stage run).
        should_stop: polled every interface cycle; returns a signal name to stop the run.

    Returns:
        The stage's record (truncated and marked if the run failed or was interrupted).

    Raises:
        ConfigError: the set-up cannot be built (URDF, unreachable pose, ...).
    """
    setup = Setup(config)
    plant, inner, controller, readout = setup.plant, setup.inner, setup.controller, setup.readout
    ids = plant.ids
    n = ids.n_arm
    step = config.plant.step
    ratio = round(config.interface.period / step)
    n_steps = round(config.task.duration / step)
    n_cycles = (n_steps + ratio - 1) // ratio
    latency_steps = round(config.sensor.latency / step)
    groups = record_groups(config)
    rec = StageRecord.allocate(
        config.controller.stage, setup.joint_names, n_cycles, n_steps, groups
    )
    packets, tracker = setup.packets, setup.tracker
    record_interface = "interface" in groups
    record_object = "object" in groups
    record_tracking = "tracking" in groups
    record_impedance = "impedance" in groups
    record_feedforward = "feedforward" in groups
    object_origin = plant.object_pose7[:3].copy()
    object_positions = rec.object_pose[:, :3]
    cycle_seconds = np.zeros(n_cycles)
    T_f_s, T_s_a = setup.mount.T_f_s, setup.mount.T_s_a
    T_w_b = se3_from_config(config.robot.base_pose)
    T_b_w, T_a_f = T_w_b.inverse(), (T_f_s * T_s_a).inverse()
    rec.tf[:, 0] = pose7(T_w_b)  # the fixed links of the chain
    rec.tf[:, 2] = pose7(T_f_s)
    rec.tf[:, 3] = pose7(T_s_a)
    readings = np.zeros((n_cycles, 6))

    plant.bind(setup.servo, rec, record_object)
    rec.plant_time[:] = np.arange(n_steps) * step  # each step's beginning

    error: SimulationError | RunInterrupted | None = None
    i_cycle = 0
    i = 0
    start = wallclock.perf_counter()
    try:
        for i_cycle in range(n_cycles):
            i = i_cycle * ratio
            t = i * step
            if record_object:  # ground truth at the beginning of the step, for the tracker
                rec.object_pose[i] = plant.object_pose7
            plant.check()
            if should_stop is not None:
                signal_name = should_stop()
                if signal_name is not None:
                    raise RunInterrupted(signal_name, t)
            k = max(i - latency_steps, 0)
            true_deflection = rec.deflection[k] if k < i else plant.deflection
            reading, saturated = readout.read(true_deflection, t)
            q_measured = plant.q[:n].copy()
            measurement = (
                tracker.read(t, object_positions[: i + 1], object_origin)
                if tracker is not None
                else None
            )
            c0 = wallclock.perf_counter()
            out = controller.cycle(
                RobotState(t, q_measured), SensorReading(t, reading, saturated), measurement
            )
            cycle_seconds[i_cycle] = wallclock.perf_counter() - c0
            inner.send(out.segment, packets.delay_cycles(i_cycle))
            try:
                inner.tick(t, q_measured)
            except ValueError as exc:  # the robot's IK: a commanded pose out of reach
                raise SimulationError(str(exc), time=t, quantity="joint target") from None
            if record_interface:
                rec.packet_status[i_cycle] = packets.status[i_cycle]
                rec.segment_age[i_cycle] = inner.segment_age
                rec.starved[i_cycle] = inner.starved
            if record_tracking and measurement is not None:
                estimate = controller.tracking
                assert estimate is not None
                rec.object_measured[i_cycle] = measurement.displacement
                rec.object_measurement_age[i_cycle] = t - measurement.time
                rec.object_estimate[i_cycle] = estimate.displacement(t)
                rec.object_velocity_estimate[i_cycle] = estimate.velocity
            if record_impedance:
                if out.explicit_modification is not None:
                    rec.explicit_modification[i_cycle] = out.explicit_modification
                    rec.impedance_modification[i_cycle] = out.modification
                if out.nominal_wrench_tcp is not None:
                    rec.nominal_wrench_tcp[i_cycle] = out.nominal_wrench_tcp
            if record_feedforward:
                active = inner.active
                if active is not None:
                    rec.feedforward_wrench[i_cycle] = active.wrench_world
                rec.feedforward_torque[i_cycle] = inner.tau_contact
            rec.controller_time[i_cycle] = t
            rec.reference_pose[i_cycle] = pose7(out.reference_pose)
            rec.desired_pose[i_cycle] = pose7(out.desired_pose)
            rec.actual_pose[i_cycle] = pose7(out.actual_pose)
            readings[i_cycle] = reading  # to measured_deflection in bulk after the loop
            rec.saturated[i_cycle] = saturated
            rec.measured_wrench_tcp[i_cycle] = out.measured_wrench_tcp
            rec.desired_wrench_tcp[i_cycle] = out.desired_wrench_tcp
            rec.measured_rotation_tcp[i_cycle] = out.measured_rotation_tcp
            rec.phase[i_cycle] = out.phase
            detection = out.detection
            if detection is not None:
                rec.delta[i_cycle] = detection.delta
                rec.phi0[i_cycle] = detection.phi0
                rec.contact_detected[i_cycle] = detection.delta > 0.5
                rec.condition_torque[i_cycle] = detection.condition_torque
                rec.condition_orientation[i_cycle] = detection.condition_orientation
                rec.object_rotation[i_cycle] = detection.object_rotation
                rec.object_rotation_std[i_cycle] = detection.object_rotation_std
            # base → flange from the measured joints, through the controller's forward
            # kinematics of the nominal tcp a (fixed to the flange): ᵇT_f = ᵇT_w ʷT_a ᵃT_f.
            rec.tf[i_cycle, 1] = pose7(T_b_w * out.actual_pose * T_a_f)
            # The robot's servo steps of this period, ground truth recorded at each beginning.
            plant.advance(i, min(ratio, n_steps - i), inner.command_torque, inner.plan)
        else:
            i_cycle, i = n_cycles, n_steps
    except (SimulationError, RunInterrupted) as exc:
        error = exc
    wall = wallclock.perf_counter() - start
    rec.measured_deflection[:i_cycle] = poses_from_deflections(readings[:i_cycle])
    n_rec = n_steps if error is None else i
    wrench, quat = rec.contact_wrench_tcp[:n_rec], rec.tcp_pose[:n_rec, 3:]
    wrench[:, :3] = rotate_inverse(quat, wrench[:, :3])  # world → real tcp frame, in bulk
    wrench[:, 3:] = rotate_inverse(quat, wrench[:, 3:])
    counts = InterfaceCounts(
        inner.sent_packets,
        inner.lost_packets,
        inner.late_packets,
        inner.stale_packets,
        inner.starved_ticks,
    )
    gains = controller.direct.gains if controller.direct is not None else None
    if error is None:
        return StageOutcome(rec, None, cycle_seconds, wall, inner.starved_ticks, counts, gains)
    record = rec.truncated(i_cycle, i)
    record.status = INTERRUPTED if isinstance(error, RunInterrupted) else FAILED
    record.message = str(error)
    return StageOutcome(
        record, error, cycle_seconds[:i_cycle], wall, inner.starved_ticks, counts, gains
    )


__all__ = [
    "COMPLETE",
    "InterfaceCounts",
    "Setup",
    "StageOutcome",
    "record_groups",
    "run_stage",
]
