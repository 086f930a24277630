"""fcctl's simulated cell as the robot side of a correction interface, cycle by cycle in real time.

`fcctl robot-sim` (issue 10, requirement 8) stands in for a real robot controller so that
`fcctl drive` can be tested end to end on one machine: every robot cycle (4 or 12 ms for KUKA
RSI, 4 ms for ABB EGM) the robot sends its measured state, waits for the answer until the
cycle's deadline, adds the correction to its programmed position (`CorrectionLoop`: its own
interpolation and servo), and its servo moves the arm, sensor, tool and contact of the same
plant `fcctl simulate` uses. A cycle without an answer holds the last target, as RSI does, and
the robot stops when more than `max_missed` answers in a row are missing, as RSI's timeout
does.

`RobotSimulator` knows no wire format: a `RobotSide` sends the state and receives the answer
(the RSI and EGM ones over UDP are in `fcctl.drivers`), and a `RealTime` clock paces it (the
tests pass a simulated one, so that they never sleep).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import pinocchio as pin

from fcctl.compiled import engine_in_use
from fcctl.config.models import ExperimentConfig
from fcctl.errors import SimulationError
from fcctl.experiment.world import SimulatedWorld
from fcctl.plant.measurement import SensorReadout
from fcctl.robot.correction_loop import CorrectionLoop
from fcctl.signals import StageRecord
from fcctl.status import COMPLETE, FAILED

#: How a robot simulation ended besides COMPLETE and FAILED: the robot stopped itself because
#: its answers stayed out (RSI's timeout).
STOPPED = "stopped"


@dataclass(frozen=True)
class RobotCycleState:
    """What the robot reports at the start of a cycle (RSI's Rob packet, EGM's EgmRobot).

    Attributes:
        cycle: the cycle's number from 0 (RSI's IPOC counts its milliseconds: 1000·time).
        time: the robot's time at the cycle's start [s], 0 at the first.
        joints: measured joint positions [rad] (AIPos, feedBack joints).
        joints_commanded: the servo's command at this instant [rad] (ASPos, planned joints).
        pose: the measured pose of the robot's tool, ʷT_a (RIst, feedBack cartesian).
        pose_commanded: the commanded one (RSol, planned cartesian).
        late: answers that missed their cycle so far (RSI's Delay).
    """

    cycle: int
    time: float
    joints: np.ndarray
    joints_commanded: np.ndarray
    pose: pin.SE3
    pose_commanded: pin.SE3
    late: int


@dataclass(frozen=True)
class JointTarget:
    """An answer that gives the joints to reach by the end of the cycle [rad], absolute."""

    joints: np.ndarray


@dataclass(frozen=True)
class PoseTarget:
    """An answer that gives the tool pose ʷT_a to reach by the end of the cycle, absolute."""

    pose: pin.SE3


class RobotSide(Protocol):
    """A wire format's robot side: the state out, the answer (made absolute) in."""

    def send(self, state: RobotCycleState) -> None:
        """Send the cycle's robot packet."""
        ...

    def receive(self, deadline: float) -> JointTarget | PoseTarget | None:
        """The answer to the last packet, waiting until `deadline` (the clock's time) at
        most; None when none came in time (or only wrong ones)."""
        ...


class SensorSide(Protocol):
    """A sensor's wire format: each robot cycle's reading out (the Net F/T one is in
    fcctl.experiment.robot_sides)."""

    def publish(self, deflection: np.ndarray, saturated: np.ndarray) -> None:
        """Send the sensor's reading of this cycle: its deflection [m, rad] and the axes
        beyond its range."""
        ...


class RealTime(Protocol):
    """The clock the robot's cycles run on [s]."""

    def now(self) -> float: ...

    def sleep_until(self, instant: float) -> None: ...


class MonotonicClock:
    """The machine's monotonic clock: the robot cycles in real time."""

    def now(self) -> float:
        return time.monotonic()

    def sleep_until(self, instant: float) -> None:
        delay = instant - time.monotonic()
        if delay > 0.0:
            time.sleep(delay)


@dataclass(frozen=True)
class RobotSimOutcome:
    """How a robot simulation ended.

    Attributes:
        status: COMPLETE (the configured duration), STOPPED (answers missing) or FAILED (a
            target out of reach, a diverged plant).
        cycles: robot cycles run.
        late: cycles without an answer in time.
        overruns: cycles that began after their due time (the simulation did not keep up).
        message: what happened, with the time, for a stop or a failure.
        record: the plant's ground truth at every servo step run.
        largest_step: the largest change of the joint target from one cycle to the next
            [rad] (on any joint).
        largest_velocity_change: the largest change of the target's velocity (its step over
            the cycle) from one cycle to the next [rad/s]: what a jump in the commanded path,
            or a hold of a moving target, shows as.
    """

    status: str
    cycles: int
    late: int
    overruns: int
    message: str
    record: StageRecord
    largest_step: float = 0.0
    largest_velocity_change: float = 0.0


class RobotSimulator:
    """The cell of an experiment config, its robot run by one target per robot cycle.

    Args:
        config: the experiment (arm, servo, sensor, tool, contact, task duration).
        cycle: the robot cycle [s], a whole multiple of plant.step.
        max_missed: answers that may be missing in a row; one more stops the robot.
        answer_window: how long after sending its packet the robot waits for the answer [s]
            (at most the cycle; by default the whole cycle).
    """

    def __init__(
        self,
        config: ExperimentConfig,
        cycle: float,
        *,
        max_missed: int,
        answer_window: float | None = None,
    ) -> None:
        window = cycle if answer_window is None else answer_window
        if not 0.0 < window <= cycle:
            raise ValueError(f"the answer window {window} s must be within the cycle {cycle} s")
        if max_missed < 0:
            raise ValueError(f"max_missed must be 0 or more, got {max_missed}")
        self.config = config
        self.world = world = SimulatedWorld(config)
        self.cycle, self.window, self.max_missed = cycle, window, max_missed
        compiled = engine_in_use(config.plant.engine) == "compiled"
        self.loop = CorrectionLoop(
            world.inner.kin, world.servo, world.q0, cycle, config.plant.step, compiled=compiled
        )
        self.cycles = world.n_steps // self.loop.steps_per_cycle
        self.record = StageRecord.allocate("robot-sim", world.joint_names, 0, world.n_steps)
        world.bind(self.record, False)
        # The sensor's readout at the robot cycle (its own noise stream, after the world's).
        rng = np.random.default_rng([config.seed, 1])
        self.readout = SensorReadout(config.sensor, rng, self.cycles)
        self._steps = TargetSteps(len(world.q0))

    def state(self, cycle: int) -> RobotCycleState:
        """The robot's report at the start of `cycle` (the plant as it is now)."""
        kin, n = self.world.inner.kin, self.world.plant.ids.n_arm
        joints = self.world.plant.q[:n].copy()
        commanded = self.loop.plan[-1, 0].copy() if cycle else self.world.q0.copy()
        return RobotCycleState(
            cycle=cycle,
            time=cycle * self.cycle,
            joints=joints,
            joints_commanded=commanded,
            pose=kin.tcp_pose(joints),
            pose_commanded=kin.tcp_pose(commanded),
            late=self.loop.missed,
        )

    def run(
        self, side: RobotSide, clock: RealTime, sensor: SensorSide | None = None
    ) -> RobotSimOutcome:
        """Run the cycles of the config's task.duration against `side`, paced by `clock`;
        with a `sensor`, each cycle's sensor reading (the config's readout of the plant's
        deflection at the cycle's end) goes out through it."""
        loop, plant, n = self.loop, self.world.plant, self.loop.steps_per_cycle
        start = clock.now()
        overruns = 0
        for k in range(self.cycles):
            due = start + k * self.cycle
            if clock.now() > due:
                overruns += 1
            clock.sleep_until(due)
            side.send(self.state(k))
            answer = side.receive(clock.now() + self.window)
            t = k * self.cycle
            before = loop.q_target
            try:
                loop.tick(t, self._joints(answer))
            except ValueError as exc:
                return self._outcome(FAILED, k, overruns, f"at t = {t:.3f} s: {exc}")
            self._steps.see(loop.q_target - before, self.cycle)
            if loop.missed_in_a_row > self.max_missed:
                message = (
                    f"the robot stopped at t = {t:.3f} s: {loop.missed_in_a_row} answers "
                    f"missing in a row (at most {self.max_missed} allowed)"
                )
                return self._outcome(STOPPED, k, overruns, message)
            plant.advance(k * n, n, loop.command_torque, loop.plan)
            try:
                plant.check()
            except SimulationError as exc:
                return self._outcome(FAILED, k + 1, overruns, str(exc))
            if sensor is not None:
                sensor.publish(*self.readout.read(plant.deflection, t + self.cycle))
        return self._outcome(COMPLETE, self.cycles, overruns, "")

    def _joints(self, answer: JointTarget | PoseTarget | None) -> np.ndarray | None:
        if answer is None:
            return None
        if isinstance(answer, JointTarget):
            return np.asarray(answer.joints, dtype=float)
        return self.loop.joints_of(answer.pose)

    def _outcome(self, status: str, cycles: int, overruns: int, message: str) -> RobotSimOutcome:
        steps = self._steps
        return RobotSimOutcome(
            status,
            cycles,
            self.loop.missed,
            overruns,
            message,
            self.record,
            steps.largest_step,
            steps.largest_velocity_change,
        )


class TargetSteps:
    """The largest step of the joint target between two cycles, and the largest change of
    its velocity (the step over the cycle) between two cycles."""

    def __init__(self, joints: int) -> None:
        self.largest_step = 0.0
        self.largest_velocity_change = 0.0
        self._velocity = np.zeros(joints)

    def see(self, step: np.ndarray, cycle: float) -> None:
        velocity = step / cycle
        self.largest_step = max(self.largest_step, float(np.abs(step).max()))
        change = float(np.abs(velocity - self._velocity).max())
        self.largest_velocity_change = max(self.largest_velocity_change, change)
        self._velocity = velocity
