"""The safety supervisor: each limit trips just above its value and not at or below it, reports
the value, the limit and the time, and ramps the command to a hold that is continuous in
position and velocity and ends within the configured time; the defaults are conservative;
a bad `safety` section is a located YAML error.

Every scenario runs the paper's arm (tests/drivers/test_sampler.py's `paper_robot`) for 40
robot cycles of 4 ms and changes one input so that one measured value rises through its limit;
all other limits are set out of reach, so that the one under test is the one that trips. The
value each cycle is computed here from its definition (a distance of two tcp positions, an
age, a force put into the reading), not read from the supervisor.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from fcctl.config import load_experiment
from fcctl.config.models import ExperimentConfig
from fcctl.config.safety import SafetyConfig
from fcctl.drivers.sampler import Target
from fcctl.drivers.supervisor import (
    FOLLOWING,
    STOPPED,
    STOPPING,
    Command,
    SafetyLimits,
    SensorLoad,
    Supervisor,
    watchdog_within_segment,
)
from fcctl.errors import ConfigError
from fcctl.ports import SensorReading
from fcctl.status import FAILED
from tests.conftest import CONFIGS
from tests.drivers.test_sampler import c1_metrics, paper_robot

CYCLE = 0.004  # the robot cycle [s]
CYCLES = 40
TRIP = 20  # the cycle whose value the limit is set at
RAMP = 0.05  # safety.ramp_time in the scenarios [s]
A1_STEP = 2e-4  # the base axis turns this much per cycle [rad] (0.37 mm of tcp per cycle)

#: Every limit out of reach: a scenario lowers the one it tests.
LOOSE = {
    "correction_speed": 1e3,
    "correction_angular_speed": 1e3,
    "max_deviation": 1e3,
    "max_rotation_deviation": 10.0,
    "max_force": 1e9,
    "max_torque": 1e9,
    "deflection_share": 1.0,
    "sensor_timeout": 1e3,
    "controller_timeout": 1e3,
    "joint_margin": 0.0,
    "ramp_time": RAMP,
}


@functools.cache
def stiffness() -> np.ndarray:
    config = paper_robot().config
    return SensorLoad.from_config(config).stiffness


@dataclass
class Cycle:
    """The inputs of one robot cycle."""

    now: float
    target: Target
    reference: pin.SE3
    deflection: np.ndarray
    reading_time: float
    saturated: np.ndarray
    arrival: float

    def target_pose(self) -> pin.SE3:
        return paper_robot().kin.tcp_pose(self.target.joint_positions)

    def reading(self) -> SensorReading:
        return SensorReading(self.reading_time, self.deflection, self.saturated)


@dataclass
class Scenario:
    """One limit's run: the option, how the option's setting follows from a threshold, the
    inputs and the value each cycle has."""

    option: str
    setting: Callable[[float], float]
    cycles: list[Cycle]
    values: np.ndarray
    start: np.ndarray  # the joints at the start


def base_cycles(q_start: np.ndarray, step: np.ndarray) -> list[Cycle]:
    """The robot moves at constant joint velocity step/cycle from q_start; fresh readings at
    zero deflection and fresh segments every cycle; the reference is the tcp itself."""
    kin = paper_robot().kin
    cycles = []
    for k in range(CYCLES):
        now = k * CYCLE
        q = q_start + (k + 1) * step
        target = Target(now + CYCLE, q, step / CYCLE, 0.0, now + 0.07)
        cycles.append(Cycle(now, target, kin.tcp_pose(q), np.zeros(6), now, np.zeros(6, bool), now))
    return cycles


def q_goal() -> np.ndarray:
    return paper_robot().q0


def a1_step() -> np.ndarray:
    """Turning A1 (about the vertical) turns the tool about gravity: its weight's load on the
    sensor does not change, so a force put into the reading is the force measured."""
    return A1_STEP * np.eye(6)[0]


def jump(joint: int, size: float) -> tuple[list[Cycle], list[pin.SE3]]:
    """The base motion with the target of cycle TRIP moved by `size` on one joint; the tcp
    poses of the start and of every target."""
    kin = paper_robot().kin
    cycles = base_cycles(q_goal(), a1_step())
    jumped = cycles[TRIP].target
    q = jumped.joint_positions + size * np.eye(6)[joint]
    cycles[TRIP].target = Target(jumped.time, q, jumped.joint_velocities, 0.0, jumped.segment_end)
    return cycles, [kin.tcp_pose(q_goal())] + [c.target_pose() for c in cycles]


def translation_jump() -> Scenario:
    """At TRIP the target jumps 0.01 rad on A2: a tcp step far above the others."""
    cycles, poses = jump(1, 0.01)
    values = [np.linalg.norm(b.translation - a.translation) for a, b in itertools.pairwise(poses)]
    return Scenario("correction_speed", lambda x: x / CYCLE, cycles, np.array(values), q_goal())


def rotation_jump() -> Scenario:
    """At TRIP the target turns 5 mrad more on A6."""
    cycles, poses = jump(5, 5e-3)
    values = [angle(a.rotation.T @ b.rotation) for a, b in itertools.pairwise(poses)]
    return Scenario(
        "correction_angular_speed", lambda x: x / CYCLE, cycles, np.array(values), q_goal()
    )


def drift_away() -> Scenario:
    """The reference stays at the start while the tcp moves on: the deviation grows."""
    kin = paper_robot().kin
    cycles = base_cycles(q_goal(), a1_step())
    reference = kin.tcp_pose(q_goal())
    for c in cycles:
        c.reference = reference
    values = [np.linalg.norm(c.target_pose().translation - reference.translation) for c in cycles]
    return Scenario("max_deviation", lambda x: x, cycles, np.array(values), q_goal())


def turn_away() -> Scenario:
    """A6 turns 1 mrad per cycle away from a reference that stays."""
    kin = paper_robot().kin
    cycles = base_cycles(q_goal(), 1e-3 * np.eye(6)[5])
    reference = kin.tcp_pose(q_goal())
    for c in cycles:
        c.reference = reference
    values = [angle(reference.rotation.T @ c.target_pose().rotation) for c in cycles]
    return Scenario("max_rotation_deviation", lambda x: x, cycles, np.array(values), q_goal())


def pressing(wrench_per_cycle: np.ndarray, option: str) -> Scenario:
    """A wrench (sensor frame) growing by `wrench_per_cycle` each cycle in the reading."""
    cycles = base_cycles(q_goal(), a1_step())
    for k, c in enumerate(cycles):
        c.deflection = np.linalg.solve(stiffness(), (k + 1) * wrench_per_cycle)
    part = slice(0, 3) if option == "max_force" else slice(3, 6)
    values = [np.linalg.norm((k + 1) * wrench_per_cycle[part]) for k in range(CYCLES)]
    return Scenario(option, lambda x: x, cycles, np.array(values), q_goal())


def deflecting() -> Scenario:
    """The deflection along the sensor's x grows by 0.04 mm per cycle (its range: 2 mm)."""
    cycles = base_cycles(q_goal(), a1_step())
    for k, c in enumerate(cycles):
        c.deflection = np.array([(k + 1) * 4e-5, 0.0, 0.0, 0.0, 0.0, 0.0])
    values = [(k + 1) * 4e-5 for k in range(CYCLES)]
    range_x = paper_robot().config.sensor.range[0]
    return Scenario("deflection_share", lambda x: x / range_x, cycles, np.array(values), q_goal())


def silent(field: str, option: str) -> Scenario:
    """Nothing new after cycle 5 (the reading's time or the segment's arrival stays that of
    cycle 4): the newest one ages."""
    cycles = base_cycles(q_goal(), a1_step())
    for c in cycles[5:]:
        setattr(c, field, cycles[4].now)
    values = [c.now - getattr(c, field) for c in cycles]
    return Scenario(option, lambda x: x, cycles, np.array(values), q_goal())


def silent_sensor() -> Scenario:
    return silent("reading_time", "sensor_timeout")


def silent_controller() -> Scenario:
    return silent("arrival", "controller_timeout")


def toward_a_joint_limit() -> Scenario:
    """A1 starts 0.02 rad inside its upper limit and turns toward it by 2e-4 rad per cycle."""
    upper = paper_robot().kin.upper[0]
    start = q_goal().copy()
    start[0] = upper - 0.02
    cycles = base_cycles(start, a1_step())
    values = [c.target.joint_positions[0] for c in cycles]
    return Scenario("joint_margin", lambda x: upper - x, cycles, np.array(values), start)


SCENARIOS: dict[str, Callable[[], Scenario]] = {
    "correction_speed": translation_jump,
    "correction_angular_speed": rotation_jump,
    "max_deviation": drift_away,
    "max_rotation_deviation": turn_away,
    "max_force": lambda: pressing(np.array([3.0, -4.0, 12.0, 0.0, 0.0, 0.0]), "max_force"),
    "max_torque": lambda: pressing(np.array([0.0, 0.0, 0.0, 1.0, 0.5, -2.0]), "max_torque"),
    "deflection_share": deflecting,
    "sensor_timeout": silent_sensor,
    "controller_timeout": silent_controller,
    "joint_margin": toward_a_joint_limit,
}


def angle(R: np.ndarray) -> float:
    """The rotation angle of R, from its trace (an independent formula)."""
    return float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))


def supervisor(config: ExperimentConfig, start: np.ndarray) -> Supervisor:
    robot = paper_robot()
    limits = SafetyLimits.from_config(config, CYCLE, robot.kin)
    load = SensorLoad.from_config(config)
    load.tare(np.zeros(6), robot.kin.tcp_pose(start).rotation)
    return Supervisor(limits, robot.kin, load, start, 0.0)


def run(scenario: Scenario, threshold: float) -> tuple[Supervisor, list[Command]]:
    settings = {**LOOSE, scenario.option: scenario.setting(threshold)}
    config = paper_robot().config.model_copy(update={"safety": SafetyConfig(**settings)})
    sup = supervisor(config, scenario.start)
    commands = []
    for c in scenario.cycles:
        commands.append(sup.step(c.now, c.target, c.reference, c.reading(), c.arrival))
    return sup, commands


@pytest.mark.parametrize("option", list(SCENARIOS))
def test_each_limit_trips_just_above_its_value_not_at_or_below(option: str) -> None:
    """Limit just above the largest value: the run follows every target. Limit just below the
    value of cycle TRIP: it trips at the first cycle whose value exceeds it, with that value,
    the limit and the time; the ramp from the last command sent is continuous in position and
    velocity (within A = 1.875 |q̇₀| / T, the minimum-jerk ramp's largest deceleration: the
    bounds of tests/drivers/test_sampler.py's `c1_metrics`) and holds from T on."""
    scenario = SCENARIOS[option]()
    values = scenario.values
    sup, commands = run(scenario, float(values.max()) * (1.0 + 1e-6))
    assert sup.violation is None and sup.status is None
    assert all(c.state == FOLLOWING for c in commands)
    for c, cycle in zip(commands, scenario.cycles, strict=True):
        np.testing.assert_array_equal(c.joint_positions, cycle.target.joint_positions)

    threshold = float(values[TRIP]) * (1.0 - 1e-6)
    sup, commands = run(scenario, threshold)
    trip = int(np.argmax(values > threshold))
    violation = sup.violation
    assert violation is not None and sup.status == FAILED
    assert violation.limit == option
    assert violation.value == pytest.approx(values[trip], rel=1e-9, abs=1e-12)
    assert violation.threshold == pytest.approx(threshold, rel=1e-12)
    assert violation.time == scenario.cycles[trip].now
    record = violation.record()
    assert record["status"] == FAILED and record["option"] == f"safety.{option}"
    assert {"value", "threshold", "unit", "time", "detail"} <= set(record)

    assert all(c.state == FOLLOWING for c in commands[:trip])
    last = commands[trip - 1] if trip else None
    v0 = np.abs(last.joint_velocities).max() if last else 0.0
    bound = 1.875 * v0 / RAMP
    samples = [Target(c.time, c.joint_positions, c.joint_velocities, 0.0, None) for c in commands]
    position, velocity = c1_metrics(samples[max(trip - 1, 0) :])
    assert position.max() <= bound * CYCLE**2 / 4.0 + 1e-15
    assert velocity.max() <= bound * CYCLE + 1e-15
    stop_start = last.time if last else 0.0
    for c in commands[trip:]:
        done = c.time >= stop_start + RAMP
        assert c.state == (STOPPED if done else STOPPING)
        if done:
            assert not np.any(c.joint_velocities)
            np.testing.assert_allclose(
                c.joint_positions,
                last.joint_positions + last.joint_velocities * RAMP / 2.0 if last else 0.0,
                rtol=0.0,
                atol=1e-12,
            )


def test_a_saturated_axis_trips_whatever_its_value() -> None:
    """Beyond its range a sensor's reading is no measurement (SensorReading.saturated)."""
    scenario = deflecting()
    scenario.cycles[3].saturated = np.array([False, False, False, False, True, False])
    sup, _ = run(scenario, paper_robot().config.sensor.range[0])  # all of the range: 2 mm
    assert sup.violation is not None and sup.violation.limit == "deflection_share"
    assert sup.violation.time == scenario.cycles[3].now
    assert "saturated" in sup.violation.detail and "β" in sup.violation.detail


def test_turning_the_tool_in_free_space_is_no_force() -> None:
    """The weight's load changes as the sensor turns (§5); the supervisor subtracts it: a
    reading of the weight alone at a tilted pose is no contact force. The weight's wrench at
    the sensor centre, sensor frame: f = m ˢR_w g, τ = c × f (c the centre of mass)."""
    robot = paper_robot()
    config = robot.config
    tool = config.tool
    kin = robot.kin
    q_tilted = robot.q0 + np.array([0.0, 0.1, -0.1, 0.2, 0.3, 0.0])
    T_s_a = pin.SE3(pin.exp3(np.array(tool.tcp_rotation)), np.array(tool.tcp_offset))

    def weight_deflection(q: np.ndarray) -> np.ndarray:
        R_w_s = kin.tcp_pose(q).rotation @ T_s_a.rotation.T
        f = tool.mass * R_w_s.T @ np.array(config.plant.gravity)
        wrench = np.concatenate((f, np.cross(tool.center_of_mass, f)))
        return np.linalg.solve(stiffness(), wrench)

    load = SensorLoad.from_config(config)
    load.tare(weight_deflection(robot.q0), kin.tcp_pose(robot.q0).rotation)
    wrench = load.wrench(weight_deflection(q_tilted), kin.tcp_pose(q_tilted).rotation)
    np.testing.assert_allclose(wrench, 0.0, atol=1e-9)
    tilted_weight = np.linalg.norm(
        stiffness() @ (weight_deflection(q_tilted) - weight_deflection(robot.q0))
    )
    assert tilted_weight > 50.0  # without the weight model this tilt would read as 50 N or more


def test_the_segment_running_out_trips_the_controller_watchdog() -> None:
    """The sampler reports a target past the newest segment's end: the run stops, even with
    the watchdog's time not yet up (a segment shorter than latency + controller_timeout)."""
    scenario = silent_controller()
    c = scenario.cycles[10]
    end = c.target.time - 0.001  # the command is 1 ms past the segment's last knot
    c.target = Target(c.target.time, c.target.joint_positions, c.target.joint_velocities, 0.0, end)
    sup, _ = run(scenario, 1e3)
    assert sup.violation is not None and sup.violation.limit == "segment_end"
    assert sup.violation.time == c.now
    assert sup.violation.value == pytest.approx(0.001) and sup.violation.threshold == 0.0
    assert sup.violation.record()["option"] == "safety.controller_timeout"


def test_a_robot_that_starts_outside_its_joint_limits_is_refused() -> None:
    robot = paper_robot()
    start = robot.q0.copy()
    start[0] = robot.kin.upper[0] - 0.05
    with pytest.raises(ValueError, match="starts outside its joint limits"):
        supervisor(robot.config, start)  # the default margin: 0.1 rad


def test_the_defaults_are_conservative() -> None:
    """The numbers, for the paper's set-up (docs/real-robots.md, "Safety limits"):

    - correction: 0.25 m/s (ISO 10218-1's reduced speed): 1 mm per 4 ms cycle, 3 mm per 12 ms,
      25 times the paper's approach speed; 0.5 rad/s: at the tool's 0.4 m lever 0.2 m/s;
    - deviation from the programmed path: 20 mm and 0.1 rad, four times the 5 mm overtravel;
      the paper's tilts are tens of mrad (Fig. 10), the uncompensated stage's drift inside;
    - force: four times the desired 100 N (the impact's peak is 1.9-2.5 times it in
      simulation, `test_the_default_force_limit_lets_the_papers_contact_transient_through`,
      up to 3.1 times in software in the loop); torque: that force on the 0.40 m lever;
    - deflection: 90 % of the range, before the sensor saturates and the controller is blind;
    - sensor watchdog: 30 ms, three controller periods; controller watchdog: 40 ms, so that it
      trips (plus the latency, one period and a 12 ms robot cycle) before the 80 ms segment
      runs out and the sampler decelerates onto its end;
    - the ramp to a hold: 50 ms; from the correction speed limit it stops within v T/2 =
      6.25 mm, with a peak deceleration of 1.875 v/T = 9.4 m/s²; the joint margin of 0.1 rad
      is four times the stop of a joint turning at 1 rad/s.
    """
    config = paper_robot().config
    defaults = SafetyConfig()
    assert config.safety == defaults  # the paper's config leaves the section out
    at4 = SafetyLimits.from_config(config, 0.004, paper_robot().kin)
    at12 = SafetyLimits.from_config(config, 0.012, paper_robot().kin)
    assert at4.translation_per_cycle == pytest.approx(1e-3)
    assert at12.translation_per_cycle == pytest.approx(3e-3)
    assert defaults.correction_speed >= 25 * config.task.approach.speed
    lever = np.linalg.norm(config.tool.tcp_offset)
    assert defaults.correction_angular_speed * lever <= defaults.correction_speed
    assert defaults.max_deviation >= 4 * config.task.approach.overtravel
    assert at4.force == pytest.approx(4 * np.linalg.norm(config.controller.desired_wrench[:3]))
    assert at4.torque == pytest.approx(at4.force * lever)
    np.testing.assert_allclose(at4.deflection, 0.9 * np.array(config.sensor.range))
    period = config.interface.period
    assert defaults.sensor_timeout <= 3 * period + 1e-12
    segment = config.interface.horizon_cycles * period
    latency = config.interface.latency_cycles * period
    assert defaults.controller_timeout + latency + period + 0.012 <= segment
    assert defaults.correction_speed * defaults.ramp_time / 2 <= 0.00625 + 1e-12
    assert 1.0 * defaults.ramp_time / 2 * 4 <= defaults.joint_margin + 1e-12


@pytest.mark.parametrize(
    ("yaml", "message"),
    [
        ("safety:\n  max_force: -5.0\n", "safety.max_force: Input should be greater than 0"),
        ("safety:\n  deflection_share: 1.5\n", "safety.deflection_share: Input should be less"),
        ("safety:\n  sensor_timeout: '0.03'\n", "safety.sensor_timeout: Input should be a valid"),
        ("safety:\n  ramp_tme: 0.05\n", "safety.ramp_tme: unknown key"),
    ],
)
def test_a_bad_safety_section_is_a_located_error_naming_the_option(
    tmp_path: Path, yaml: str, message: str
) -> None:
    path = tmp_path / "drive.yaml"
    base = CONFIGS / "paper" / "point_surface.yaml"
    path.write_text(f"extends: {base}\n{yaml}")
    with pytest.raises(ConfigError) as info:
        load_experiment(path)
    assert f"{path}:3:" in str(info.value)
    assert message in str(info.value)


def test_the_watchdog_must_trip_before_the_sampler_runs_out_of_the_segment() -> None:
    """The paper's 80 ms segment with one period of latency: 40 ms of watchdog, one period of
    deceleration and a 12 ms lead fit (72 ms); a 30 ms segment (packet_loss's comparison) does
    not, and the message names the option and what to change."""
    config = paper_robot().config
    assert watchdog_within_segment(config, 0.012) is None
    assert watchdog_within_segment(config, 0.020) is None  # 80 ms exactly
    short = config.model_copy(
        update={"interface": config.interface.model_copy(update={"horizon_cycles": 3})}
    )
    problem = watchdog_within_segment(short, 0.004)
    assert problem is not None
    assert "safety.controller_timeout" in problem and "interface.horizon_cycles" in problem


@pytest.mark.parametrize("stage", ["none", "4.2", "4.3", "4.4"])
def test_the_default_force_limit_lets_the_papers_contact_transient_through(stage: str) -> None:
    """The paper's approach (60 kg tool at 10 mm/s) meets the surface at 0.64 s with a
    sensor-force peak far above the desired force; the default limit must let it through
    with a margin, or the supervisor would stop the paper's own experiment. The peak is the
    supervisor's own measure (`SensorLoad`, tared at the start) of the plant's true
    deflection at every plant step."""
    from scipy.spatial.transform import Rotation

    from fcctl.config import load_experiment
    from fcctl.experiment.run_dir import stage_config
    from fcctl.experiment.runner import run_stage

    config = stage_config(load_experiment(None, ["task.duration=1.0"]).config, stage)
    record = run_stage(config).record
    load = SensorLoad.from_config(config)
    rotations = Rotation.from_quat(record.tcp_pose[:, 3:]).as_matrix()  # x, y, z, w
    load.tare(record.deflection[0], rotations[0])
    peak = max(
        float(np.linalg.norm(load.wrench(d, R)[:3]))
        for d, R in zip(record.deflection, rotations, strict=True)
    )
    desired = float(np.linalg.norm(config.controller.desired_wrench[:3]))
    limit = SafetyLimits.from_config(config, 0.004, paper_robot().kin).force
    assert 1.5 * desired < peak < limit / 1.15
