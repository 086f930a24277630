"""The safety supervisor: between the controller's segment and every robot driver.

Every robot cycle the driver hands the supervisor the target the sampler made of the newest
segment, the newest sensor reading, when the newest segment arrived and the programmed
reference pose; the supervisor answers with the command to send. While every limit holds, the
command is the target. The first limit exceeded is recorded (`Violation`: the limit's option
name, its value, the limit and the time) and from then on the command ramps from the last one
sent to a hold: its velocity goes to zero along a minimum-jerk profile within `ramp_time`, so
position and velocity stay continuous (no jump, whatever the controller or the sensor does
after the violation), and the run ends as `failed` (fcctl.status) with the violation's record
in its summary.

The supervisor is pure: the time comes in with each call, it reads no clock, starts no thread
and does no I/O, so that the real-time path calls it once per robot cycle (its cost:
benchmarks/bench_supervisor.py). The limits and their defaults: fcctl/config/safety.py and
docs/real-robots.md, "Safety limits".
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from fcctl.config.models import ExperimentConfig
from fcctl.config.sensor import given_stiffness
from fcctl.drivers.sampler import Target
from fcctl.model.arm import ArmKinematics, MountGeometry
from fcctl.motion import minimum_jerk, minimum_jerk_integral
from fcctl.ports import SensorReading
from fcctl.spatial import skew
from fcctl.status import FAILED

#: `Command.state`: the target is sent; the command ramps to a hold; it holds (the run is over).
FOLLOWING, STOPPING, STOPPED = "following", "stopping", "stopped"

#: The least force limit the default takes [N]: the inertial load of the paper's 60 kg tool in
#: free-space moves (≈ 1 m/s²) is well below it.
MIN_DEFAULT_FORCE = 100.0

#: The default force limit in desired forces: the paper's approach (60 kg tool, 10 mm/s)
#: meets the surface with a short sensor-force peak of 1.9-2.5 times the desired force in
#: fcctl simulate (stages none to 4.4; tests/drivers/test_supervisor.py measures it) and of
#: up to 3.1 times in software in the loop, where the supervisor sees every 4 ms reading of
#: robot-sim's servo at the impact; a limit of twice the desired force stopped the paper's
#: own experiment.
DEFAULT_FORCE_FACTOR = 4.0


@dataclass(frozen=True)
class Violation:
    """The limit that stopped the run.

    Attributes:
        limit: the option of the `safety` section it exceeded, or `segment_end`: the
            sampler ran past the newest segment's last knot (the controller watchdog's other
            trip, option `controller_timeout`).
        value: what was measured; threshold: the limit it exceeded (SI, in `unit`).
        time: when (the clock the driver passes in) [s].
        detail: one line for a person (which axis, joint or direction).
    """

    limit: str
    value: float
    threshold: float
    unit: str
    time: float
    detail: str

    def record(self) -> dict[str, Any]:
        """The run summary's record of the stop (JSON-ready)."""
        return {
            "status": FAILED,
            "limit": self.limit,
            "option": f"safety.{_OPTION.get(self.limit, self.limit)}",
            "value": self.value,
            "threshold": self.threshold,
            "unit": self.unit,
            "time": self.time,
            "detail": self.detail,
        }


@dataclass(frozen=True)
class SafetyLimits:
    """The resolved limits of one drive, SI (fcctl/config/safety.py says what each means).

    The per-cycle correction limits are the configured speeds times the robot cycle; the
    deflection limits the configured share of the sensor's range per axis; the joint limits
    the model's, `joint_margin` inside.
    """

    robot_cycle: float
    translation_per_cycle: float
    rotation_per_cycle: float
    deviation: float
    rotation_deviation: float
    force: float
    torque: float
    deflection: np.ndarray
    sensor_timeout: float
    controller_timeout: float
    joint_lower: np.ndarray
    joint_upper: np.ndarray
    ramp_time: float

    @classmethod
    def from_config(
        cls, config: ExperimentConfig, robot_cycle: float, kinematics: ArmKinematics
    ) -> SafetyLimits:
        """The limits of `config.safety` for a robot cycle [s] and the robot's model.

        Default force: `DEFAULT_FORCE_FACTOR` times the desired force, at least
        `MIN_DEFAULT_FORCE`; default torque:
        that force on the tcp's lever arm about the sensor centre (|tool.tcp_offset|) plus
        twice the desired torque.
        """
        safety = config.safety
        wrench = np.array(config.controller.desired_wrench)
        force = safety.max_force
        if force is None:
            force = max(DEFAULT_FORCE_FACTOR * float(np.linalg.norm(wrench[:3])), MIN_DEFAULT_FORCE)
        torque = safety.max_torque
        if torque is None:
            lever = float(np.linalg.norm(config.tool.tcp_offset))
            torque = force * lever + 2.0 * float(np.linalg.norm(wrench[3:]))
        margin = safety.joint_margin
        return cls(
            robot_cycle=robot_cycle,
            translation_per_cycle=safety.correction_speed * robot_cycle,
            rotation_per_cycle=safety.correction_angular_speed * robot_cycle,
            deviation=safety.max_deviation,
            rotation_deviation=safety.max_rotation_deviation,
            force=force,
            torque=torque,
            deflection=safety.deflection_share * np.array(config.sensor.range),
            sensor_timeout=safety.sensor_timeout,
            controller_timeout=safety.controller_timeout,
            joint_lower=kinematics.lower + margin,
            joint_upper=kinematics.upper - margin,
            ramp_time=safety.ramp_time,
        )


def watchdog_within_segment(config: ExperimentConfig, lead: float) -> str | None:
    """Why the controller watchdog would trip only after the sampler has run out of the
    newest segment; None if it trips before.

    The sampler follows a segment sent at t at full speed until its execution time reaches
    its second last knot, t + (H − 1) T0 (then it decelerates onto the last one), i.e. until
    the driver's clock reaches t + (H − 1) T0 − lead; the watchdog trips at t + latency +
    controller_timeout. So latency + controller_timeout + T0 + lead ≤ H T0 must hold. Not a
    check of the config on load: the shipped comparisons shorten the segment for simulations
    that never drive a robot; `fcctl drive` checks it for its robot's lead.

    Args:
        lead: execution time minus the packet's arrival (`execution_time` − arrival) [s].
    """
    interface = config.interface
    period = interface.period
    segment = interface.horizon_cycles * period
    needed = interface.latency_cycles * period + config.safety.controller_timeout + period + lead
    if needed <= segment + 1e-12:
        return None
    return (
        f"safety.controller_timeout {config.safety.controller_timeout:g} s trips after the "
        f"sampler has run out of the {segment * 1e3:g} ms segment (latency, timeout, one "
        f"period and the robot's lead of {lead * 1e3:g} ms need {needed * 1e3:g} ms): lower "
        "it or lengthen the segment (interface.horizon_cycles)"
    )


class SensorLoad:
    """The wrench on the sensor beyond its free-space load, from a deflection.

    w = K (δ − δ₀) − (w_g(R) − w_g(R₀)): the spring wrench K δ at the sensor centre, sensor
    frame, less the one of the free-space reading δ₀ (the tool's weight, the sensor's bias)
    and less the change of the tool weight's wrench w_g = (f, c × f), f = m ˢR_w g, since then
    (the sensor turns with the tool: §5 warns that the weight's load changes with it). The
    supervisor's own tare, as the controller's with its mass model: it does not trust the
    controller's.

    Args:
        stiffness: K, 6×6, sensor frame; tool_mass [kg]; tool_com: c, sensor frame [m];
        gravity: world frame [m/s²]; T_s_a: the tcp in the sensor frame.
    """

    def __init__(
        self,
        stiffness: np.ndarray,
        tool_mass: float,
        tool_com: np.ndarray,
        gravity: np.ndarray,
        T_s_a: pin.SE3,
    ) -> None:
        self.stiffness = np.array(stiffness, dtype=float)
        self._weight_map = np.vstack((np.eye(3), skew(np.asarray(tool_com)))) * tool_mass
        self.gravity = np.array(gravity, dtype=float)
        self.R_a_s = np.array(T_s_a.rotation.T)
        self._free = np.zeros(6)  # K δ₀ − w_g(R₀)

    @classmethod
    def from_config(cls, config: ExperimentConfig) -> SensorLoad:
        """The sensor's stiffness (resolved: `load_experiment` reads a `design`), the tool."""
        sensor = config.sensor
        stiffness = given_stiffness(sensor.stiffness_matrix, sensor.stiffness_diagonal)
        if stiffness is None:
            raise ValueError(
                "sensor.design must be resolved (load the config with load_experiment)"
            )
        tool = config.tool
        return cls(
            stiffness,
            tool.mass,
            np.array(tool.center_of_mass),
            np.array(config.plant.gravity),
            MountGeometry.from_config(config).T_s_a,
        )

    def weight(self, R_w_a: np.ndarray) -> np.ndarray:
        """The tool weight's wrench at the sensor centre, sensor frame, with the tcp at
        orientation R_w_a [N, N m]."""
        R_w_s = R_w_a @ self.R_a_s
        return np.asarray(self._weight_map @ (R_w_s.T @ self.gravity))

    def tare(self, deflection: np.ndarray, R_w_a: np.ndarray) -> None:
        """Take a free-space reading (robot at rest, no contact) as the zero."""
        self._free = self.stiffness @ deflection - self.weight(R_w_a)

    def wrench(self, deflection: np.ndarray, R_w_a: np.ndarray) -> np.ndarray:
        """(force [N], torque about the sensor centre [N m]) beyond the free-space load,
        sensor frame."""
        return np.asarray(self.stiffness @ deflection - self.weight(R_w_a) - self._free)


@dataclass(frozen=True)
class Command:
    """What the driver sends for one robot cycle.

    Attributes:
        time: the execution time [s]; joint_positions [rad], joint_velocities [rad/s];
        tcp_pose: its forward kinematics ʷT_a (for a Cartesian interface);
        state: FOLLOWING, STOPPING or STOPPED.
    """

    time: float
    joint_positions: np.ndarray
    joint_velocities: np.ndarray
    tcp_pose: pin.SE3
    state: str


class Supervisor:
    """Checks every target against the limits and ramps to a hold on the first violation.

    Args:
        limits: the resolved limits; kinematics: the robot's model, with a `pin.Data` of its
            own (not the sampler's: the two may run on different threads);
        load: the sensor's wrench model, tared in free space (`SensorLoad.tare`);
        q0: the joints the robot stands at, at rest, when the drive starts;
        start: the time the drive starts [s]: the watchdogs count from it until the first
            reading and the first segment.

    Raises:
        ValueError: q0 is outside the joint limits with their margin.
    """

    def __init__(
        self,
        limits: SafetyLimits,
        kinematics: ArmKinematics,
        load: SensorLoad,
        q0: np.ndarray,
        start: float,
    ) -> None:
        self.limits = limits
        self.kin = kinematics
        self.load = load
        self.start = start
        self.violation: Violation | None = None
        q0 = np.array(q0, dtype=float)
        outside = self._joint_violation(q0, start)
        if outside is not None:
            raise ValueError(f"the robot starts outside its joint limits: {outside.detail}")
        self._last = Command(start, q0, np.zeros_like(q0), kinematics.tcp_pose(q0), FOLLOWING)
        self._stop_from = self._last
        self._ending = False

    def end(self) -> None:
        """Ramp to a hold from the last command sent, as after a violation but without one
        (the drive's end: the controller has finished); every later `step` follows the ramp."""
        if self.violation is None and not self._ending:
            self._ending = True
            self._stop_from = self._last

    @property
    def status(self) -> str | None:
        """`fcctl.status.FAILED` once a limit was exceeded, None while none was."""
        return None if self.violation is None else FAILED

    def step(
        self,
        now: float,
        target: Target,
        reference: pin.SE3,
        reading: SensorReading | None,
        segment_arrival: float | None,
    ) -> Command:
        """The command for one robot cycle.

        Args:
            now: the driver's clock, the controller's time base [s] (the watchdogs use it).
            target: the sampler's target at the execution time.
            reference: the programmed tcp pose ʷT_r at the execution time.
            reading: the newest sensor reading (None: none yet).
            segment_arrival: when the newest segment arrived (None: none yet) [s].
        """
        if self.violation is None and not self._ending:
            q = target.joint_positions
            pose = self.kin.tcp_pose(q)
            violation = self._check(now, target, pose, reference, reading, segment_arrival)
            if violation is None:
                self._last = Command(target.time, q, target.joint_velocities, pose, FOLLOWING)
                return self._last
            self.violation = violation
            self._stop_from = self._last
        return self._stop(target.time)

    def _stop(self, t: float) -> Command:
        """The ramp from the last command sent: q̇(τ) = q̇₀ (1 − mj(τ/T)), q(τ) = q₀ + ∫q̇,
        C¹ where it starts and where it ends at rest, q₀ + q̇₀ T/2 (mj: minimum jerk)."""
        last, T = self._stop_from, self.limits.ramp_time
        tau = max(t - last.time, 0.0)
        u = tau / T
        q = last.joint_positions + last.joint_velocities * (tau - T * minimum_jerk_integral(u))
        v = last.joint_velocities * (1.0 - minimum_jerk(u))
        state = STOPPED if u >= 1.0 else STOPPING
        return Command(t, q, v, self.kin.tcp_pose(q), state)

    def _check(
        self,
        now: float,
        target: Target,
        pose: pin.SE3,
        reference: pin.SE3,
        reading: SensorReading | None,
        segment_arrival: float | None,
    ) -> Violation | None:
        """The first limit the cycle exceeds, in the order: watchdogs, sensor, joints,
        correction, deviation; None if all hold (a value at its limit holds)."""
        lim = self.limits
        age = now - (self.start if segment_arrival is None else segment_arrival)
        if age > lim.controller_timeout:
            return Violation(
                "controller_timeout", age, lim.controller_timeout, "s", now,
                "no new segment from the controller",
            )  # fmt: skip
        if target.segment_end is not None and target.time > target.segment_end:
            return Violation(
                "segment_end", target.time - target.segment_end, 0.0, "s", now,
                "the command passed the newest segment's last knot before the watchdog "
                "tripped: the segment is shorter than the latency, controller_timeout, one "
                "period and the robot's lead (watchdog_within_segment)",
            )  # fmt: skip
        age = now - (self.start if reading is None else reading.time)
        if age > lim.sensor_timeout:
            return Violation("sensor_timeout", age, lim.sensor_timeout, "s", now, "no reading")
        if reading is not None:
            found = self._sensor_violation(reading, pose, now)
            if found is not None:
                return found
        found = self._joint_violation(target.joint_positions, now)
        if found is not None:
            return found
        last = self._last.tcp_pose
        p, R = pose.translation, pose.rotation
        return _first_exceeded(
            now,
            ("correction_speed", _norm(p - last.translation), lim.translation_per_cycle, "m",
             "tcp translation in one robot cycle"),
            ("correction_angular_speed", _angle(last.rotation.T @ R), lim.rotation_per_cycle,
             "rad", "tcp rotation in one robot cycle"),
            ("max_deviation", _norm(p - reference.translation), lim.deviation, "m",
             "tcp translation from the programmed reference"),
            ("max_rotation_deviation", _angle(reference.rotation.T @ R), lim.rotation_deviation,
             "rad", "tcp rotation from the programmed reference"),
        )  # fmt: skip

    def _sensor_violation(
        self, reading: SensorReading, pose: pin.SE3, now: float
    ) -> Violation | None:
        lim = self.limits
        deflection = reading.deflection
        if reading.saturated.any() or (np.abs(deflection) > lim.deflection).any():
            if reading.saturated.any():
                axis = int(np.argmax(reading.saturated))
            else:
                axis = int(np.argmax(np.abs(deflection) / lim.deflection))
            return Violation(
                "deflection_share",
                float(abs(reading.deflection[axis])),
                float(lim.deflection[axis]),
                "m" if axis < 3 else "rad",
                now,
                f"sensor deflection along {_AXES[axis]}"
                + (" (the sensor is saturated there)" if reading.saturated[axis] else ""),
            )
        wrench = self.load.wrench(deflection, pose.rotation)
        return _first_exceeded(
            now,
            ("max_force", _norm(wrench[:3]), lim.force, "N",
             "sensor force beyond its free-space load"),
            ("max_torque", _norm(wrench[3:]), lim.torque, "N m",
             "torque about the sensor centre beyond its free-space load"),
        )  # fmt: skip

    def _joint_violation(self, q: np.ndarray, now: float) -> Violation | None:
        lim = self.limits
        if not ((q < lim.joint_lower).any() or (q > lim.joint_upper).any()):
            return None
        below, above = lim.joint_lower - q, q - lim.joint_upper
        j = int(np.argmax(np.maximum(below, above)))
        if below[j] <= 0.0 and above[j] <= 0.0:
            return None
        side, bound = (
            ("below", lim.joint_lower[j]) if below[j] > 0.0 else ("above", lim.joint_upper[j])
        )
        return Violation(
            "joint_margin", float(q[j]), float(bound), "rad", now,
            f"joint {self.kin.model.names[j + 1]} {side} its limit with the margin",
        )  # fmt: skip


_AXES = ("x", "y", "z", "α", "β", "γ")
#: The option of a limit whose name is not one.
_OPTION = {"segment_end": "controller_timeout"}


def _first_exceeded(now: float, *checks: tuple[str, float, float, str, str]) -> Violation | None:
    """The first of (limit, value, threshold, unit, detail) whose value exceeds its threshold."""
    for limit, value, threshold, unit, detail in checks:
        if value > threshold:
            return Violation(limit, value, threshold, unit, now, detail)
    return None


def _norm(v: np.ndarray) -> float:
    """|v| (math.sqrt of the dot product: a fraction of np.linalg.norm's cost per call)."""
    return math.sqrt(float(v @ v))


def _angle(R: np.ndarray) -> float:
    """The rotation angle of R [rad]."""
    return _norm(pin.log3(R))
