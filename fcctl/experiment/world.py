"""The simulated world behind the controller's ports: arm, servo, sensor, tool, contact, object.

`SimulatedWorld` implements the robot port (`SimulatedRobot`: the arm's measured joints in,
the segment out to the robot's own controller, with the configured packet losses) and the
sensor port (`SimulatedSensor`: the plant's true deflection, late by the sensor latency,
through the sensor's readout), and, for a tracked object, the object sensor. A real robot's
driver implements the same ports (fcctl.ports) and replaces this module; the controller does
not change.

Ground truth is the plant's: it writes its state at every plant step into the plant-rate
arrays of the record it is bound to. The controller never reads it; what it assumes of the
plant is `controller_model` (`ControllerModel`), the plant's values unless the config says
otherwise.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from fcctl.config.models import ExperimentConfig, interface_cycles
from fcctl.control.reference import Reference
from fcctl.control.world_model import ControllerModel
from fcctl.errors import ConfigError, SimulationError
from fcctl.model.arm import ArmKinematics, MountGeometry, load_arm
from fcctl.plant.measurement import ObjectTracker, SensorReadout
from fcctl.plant.multibody import Plant, sensor_stiffness
from fcctl.ports import ObjectMeasurement, RobotState, Segment, SensorReading
from fcctl.robot.inner_loop import InnerLoop, JointServo, payload_model
from fcctl.robot.interface import PacketSchedule
from fcctl.signals import StageRecord
from fcctl.spatial import se3_from_config


class Clock:
    """The world's time, at interface instants: cycle k begins at plant step k·ratio."""

    def __init__(self, plant_step: float, steps_per_cycle: int) -> None:
        self.plant_step = plant_step
        self.steps_per_cycle = steps_per_cycle
        self.cycle = 0
        self.step = 0
        self.time = 0.0

    def begin(self, cycle: int) -> None:
        self.cycle = cycle
        self.step = cycle * self.steps_per_cycle
        self.time = self.step * self.plant_step


class SimulatedRobot:
    """The robot port: the plant's arm, run by the robot's own controller (`InnerLoop`).

    A segment is handed to the interface, which delivers it (or loses it, or delivers it
    late) by the packet schedule; then the robot plans its servo period from the newest
    segment it has.
    """

    def __init__(
        self, plant: Plant, inner: InnerLoop, packets: PacketSchedule, clock: Clock
    ) -> None:
        self.plant = plant
        self.inner = inner
        self.packets = packets
        self.clock = clock
        self.n_arm = plant.ids.n_arm
        self.joint_positions = plant.q[: self.n_arm].copy()

    def receive(self) -> RobotState:
        self.joint_positions = self.plant.q[: self.n_arm].copy()
        return RobotState(self.clock.time, self.joint_positions)

    def send(self, segment: Segment) -> None:
        """Raises SimulationError: the robot's IK cannot reach a commanded pose."""
        clock = self.clock
        self.inner.send(segment, self.packets.delay_cycles(clock.cycle))
        try:
            self.inner.tick(clock.time, self.joint_positions)
        except ValueError as exc:
            raise SimulationError(str(exc), time=clock.time, quantity="joint target") from None

    @property
    def packet_status(self) -> int:
        """The fate of this cycle's packet (`PACKET_*` of fcctl.robot.interface)."""
        return int(self.packets.status[self.clock.cycle])


class SimulatedSensor:
    """The sensor port: the plant's true deflection, `latency` late, through the readout."""

    def __init__(
        self,
        plant: Plant,
        readout: SensorReadout,
        true_deflection: np.ndarray,
        latency_steps: int,
        clock: Clock,
    ) -> None:
        self.plant = plant
        self.readout = readout
        self.true_deflection = true_deflection  # the plant-rate ground truth, (n_p, 6)
        self.latency_steps = latency_steps
        self.clock = clock

    def read(self) -> SensorReading:
        i, t = self.clock.step, self.clock.time
        k = max(i - self.latency_steps, 0)
        true = self.true_deflection[k] if k < i else self.plant.deflection
        deflection, saturated = self.readout.read(true, t)
        return SensorReading(t, deflection, saturated)


class SimulatedObjectSensor:
    """The object sensor: vision / distance measurements of the plant's object (§2)."""

    def __init__(
        self, tracker: ObjectTracker, positions: np.ndarray, origin: np.ndarray, clock: Clock
    ) -> None:
        self.tracker = tracker
        self.positions = positions  # the object's position at every plant step so far
        self.origin = origin
        self.clock = clock

    def read(self) -> ObjectMeasurement:
        i = self.clock.step
        return self.tracker.read(self.clock.time, self.positions[: i + 1], self.origin)


def start_joints(config: ExperimentConfig, kinematics: ArmKinematics) -> np.ndarray:
    """The joints of the programmed path's start (its reference pose at t = 0), by the
    robot's inverse kinematics from `robot.ik_seed` (default: the arm's neutral joints).

    Raises:
        ConfigError: the seed has the wrong length, or the start pose is out of reach.
    """
    arm = kinematics.model
    seed = np.array(config.robot.ik_seed) if config.robot.ik_seed is not None else pin.neutral(arm)
    if len(seed) != arm.nq:
        raise ConfigError.single(
            config.robot.urdf,
            f"robot.ik_seed has {len(seed)} values, the arm has {arm.nq} joints",
            path="robot.ik_seed",
        )
    try:
        return np.asarray(kinematics.inverse(Reference(config).pose(0.0), seed))
    except ValueError as exc:
        raise ConfigError.single(
            config.robot.urdf, f"start pose unreachable: {exc}", path="task.goal_pose"
        ) from None


class SimulatedWorld:
    """Everything of one stage that is not the controller, built from a resolved config."""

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
        self.sensor_stiffness = sensor_stiffness(config)
        # What the controller assumes (controller_model), the plant's values by default. The
        # robot's tool frame is the controller's tcp: one tool definition for both, so the
        # robot runs the poses the controller commands for the tcp it assumes, and a tcp
        # error is one between that definition and the real tool.
        self.controller_model = ControllerModel.from_config(
            config, self.sensor_stiffness, self.mount
        )
        robot_kin = ArmKinematics(arm, flange_id, self.controller_model.mount.T_f_a)
        self.q0 = start_joints(config, robot_kin)  # the robot stands at the path's start
        T_w_goal = se3_from_config(config.task.goal_pose)
        self.T_w_o = T_w_goal * se3_from_config(config.contact.object.offset)
        self.plant = Plant(config, arm, flange_id, self.mount, self.T_w_o)
        self.plant.set_arm(self.q0)
        self.servo = JointServo(
            config, payload_model(arm, flange_id, self.mount), self.q0, config.plant.step
        )
        self.inner = InnerLoop(config, robot_kin, self.servo, self.q0)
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
        step = config.plant.step
        self.clock = Clock(step, round(config.interface.period / step))
        self.n_steps = round(config.task.duration / step)
        self.robot = SimulatedRobot(self.plant, self.inner, self.packets, self.clock)
        self.sensor: SimulatedSensor | None = None
        self.object_sensor: SimulatedObjectSensor | None = None
        self.object_poses: np.ndarray | None = None

    def bind(self, record: StageRecord, record_object: bool) -> None:
        """Write the ground truth into `record`'s plant-rate arrays from now on, and take the
        sensor's latency and the object's measurements from them."""
        config = self.config
        self.plant.bind(self.servo, record, record_object)
        record.plant_time[:] = np.arange(self.n_steps) * config.plant.step  # steps' beginnings
        latency_steps = round(config.sensor.latency / config.plant.step)
        self.sensor = SimulatedSensor(
            self.plant, self.readout, record.deflection, latency_steps, self.clock
        )
        self.object_poses = record.object_pose if record_object else None
        if self.tracker is not None:
            self.object_sensor = SimulatedObjectSensor(
                self.tracker,
                record.object_pose[:, :3],
                self.plant.object_pose7[:3].copy(),
                self.clock,
            )

    def begin_cycle(self, cycle: int) -> None:
        """Move the clock to interface cycle `cycle`; check the plant's last steps.

        Raises:
            SimulationError: the state diverged or the sensor left its range.
        """
        self.clock.begin(cycle)
        if self.object_poses is not None:  # ground truth at the step's beginning (tracker)
            self.object_poses[self.clock.step] = self.plant.object_pose7
        self.plant.check()

    def advance(self) -> None:
        """The robot's servo steps of this interface period, ground truth at each beginning."""
        i = self.clock.step
        count = min(self.clock.steps_per_cycle, self.n_steps - i)
        self.plant.advance(i, count, self.inner.command_torque, self.inner.plan)
