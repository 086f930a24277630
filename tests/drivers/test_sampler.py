"""From a predictive segment to one target per robot cycle: the command stays C¹ when the
10 ms knots and the 4 or 12 ms robot cycles are not multiples, when segments replace each other,
when controller cycles are late or missing, and past the segment's end; a constant lead shifts
the sampled path by exactly that lead.

The segments are the tcp poses (forward kinematics) of a known smooth joint path q(t), so the
joints the sampler should command are known without fcctl's interpolation: q(t) itself, whose
curvature |q̈| ≤ a = A ω² max|w| bounds the command's.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import pytest

from fcctl.config import load_experiment
from fcctl.config.models import ExperimentConfig
from fcctl.drivers.mailbox import Mailbox
from fcctl.drivers.sampler import (
    JointKnots,
    KnotJoints,
    RobotClock,
    SegmentSampler,
    Target,
    execution_time,
)
from fcctl.model.arm import ArmKinematics, MountGeometry, load_arm
from fcctl.ports import Segment
from fcctl.robot.inner_loop import InnerLoop, JointServo, payload_model
from fcctl.spatial import se3_from_config
from tests.conftest import CONFIGS

T0 = 0.010  # the controller period: the knots' spacing
H = 8  # knots per segment, as the paper's config
AMPLITUDE, OMEGA = 0.02, 2.0 * np.pi * 2.0  # joint path: up to 0.04 rad at 2 Hz
WEIGHTS = np.array([1.0, -0.7, 0.5, 0.9, -0.6, 0.8])  # per joint
START = 0.05  # the path leaves the start pose, at rest, then [s]
CURVATURE = AMPLITUDE * OMEGA**2  # a: the path's largest joint acceleration [rad/s²]


@dataclass(frozen=True)
class PaperRobot:
    config: ExperimentConfig
    kin: ArmKinematics
    q0: np.ndarray  # the joints at the paper's goal pose


@functools.cache
def paper_robot() -> PaperRobot:
    """The paper's arm and tool (configs/paper/point_surface.yaml), at its goal pose."""
    config = load_experiment(CONFIGS / "paper" / "point_surface.yaml").config
    arm, flange = load_arm(
        config.robot.urdf, config.robot.flange_frame, se3_from_config(config.robot.base_pose)
    )
    kin = ArmKinematics(arm, flange, MountGeometry.from_config(config).T_f_a)
    assert config.robot.ik_seed is not None
    q0 = kin.inverse(se3_from_config(config.task.goal_pose), np.array(config.robot.ik_seed))
    return PaperRobot(config, kin, q0)


def in_joints(seg: Segment) -> JointKnots:
    """The segment's knots in joints (the controller's side of the sampler), passed through
    the float64 arrays a mailbox carries to the process that answers the robot."""
    knots = KnotJoints(paper_robot().kin, paper_robot().q0, T0)(seg)
    return JointKnots.from_arrays({k: v.copy() for k, v in knots.arrays().items()})


def joint_path(t: float, offset: float = 0.0) -> np.ndarray:
    """q(t): the joints at the goal pose until START, then every joint swinging,
    A (1 − cos ω(t − START)) w: C¹ at START, |q̈| ≤ A ω² everywhere; plus an offset."""
    swing = AMPLITUDE * (1.0 - np.cos(OMEGA * max(t - START, 0.0))) * WEIGHTS
    return paper_robot().q0 + swing + offset


def segment(k: int, offset: float = 0.0, knots: int = H) -> Segment:
    """The segment of controller cycle k: knots at (k + 1 + i) T0 on q(t) + offset."""
    kin = paper_robot().kin
    times = (k + 1 + np.arange(knots)) * T0
    poses = [kin.tcp_pose(joint_path(float(t), offset)) for t in times]
    return Segment(k * T0, times, poses, np.zeros(6))


def drive(
    cycle: float,
    duration: float,
    offsets: dict[int, float] | None = None,
    missing: frozenset[int] = frozenset(),
    late: dict[int, int] | None = None,
    lead: float | None = None,
) -> list[Target]:
    """Samples of a sampler fed as a driver feeds it: the controller sends segment k at k T0,
    it arrives one period later (the paper's latency), `late` ones `late[k]` periods later
    still, `missing` ones never; `offsets[k]` moves the path of segment k on. Each robot
    cycle (now = j·cycle) takes the segments arrived by then and samples at now + lead
    (default: one robot cycle, `execution_time` with no round trip and no robot delay)."""
    offsets, late = offsets or {}, late or {}
    lead = cycle if lead is None else lead
    sampler = SegmentSampler(joint_path(0.0), T0)
    arrivals = sorted(
        ((k + 1 + late.get(k, 0)) * T0, k)
        for k in range(round(duration / T0) + 1)
        if k not in missing
    )
    offset_of = [0.0]
    for k in range(1, round(duration / T0) + 2):
        offset_of.append(offsets.get(k, offset_of[-1]))
    samples, n = [], 0
    for j in range(round(duration / cycle)):
        now = j * cycle
        while n < len(arrivals) and arrivals[n][0] <= now + 1e-12:
            k = arrivals[n][1]
            sampler.receive(in_joints(segment(k, offset_of[k])))
            n += 1
        samples.append(sampler.sample(now + lead))
    return samples


def c1_metrics(samples: list[Target]) -> tuple[np.ndarray, np.ndarray]:
    """Per step between samples k and k + 1, Δ apart: the position jump
    |q_{k+1} − q_k − Δ (q̇_k + q̇_{k+1})/2| and the velocity jump |q̇_{k+1} − q̇_k| (largest
    joint).

    For a C¹ command whose velocity is A-Lipschitz (|q̈| ≤ A), the first is at most A Δ²/4 (the
    trapezoid rule's error for an A-Lipschitz integrand: the tent is the worst case) and the
    second at most A Δ; a jump of the position by J or of the velocity by V adds J or V.
    """
    t = np.array([s.time for s in samples])
    q = np.array([s.joint_positions for s in samples])
    v = np.array([s.joint_velocities for s in samples])
    dt = np.diff(t)[:, None]
    position = np.abs(np.diff(q, axis=0) - dt * (v[1:] + v[:-1]) / 2.0).max(axis=1)
    velocity = np.abs(np.diff(v, axis=0)).max(axis=1)
    return position, velocity


def acceleration_bound(step: float = 0.0) -> float:
    """A, the bound of the command's |q̈| on a path of curvature a with segment switches that
    move the knots by `step` (joint space):

    - between knots the command is the cubic Hermite spline of the knots with central
      difference tangents; on each piece q̈ is linear, and at its ends q̈ T0² = 2 Δ²q_i −
      Δ²q_{i+1} (second differences of the knots, each at most a T0²): |q̈| ≤ 3 a;
    - a switch piece runs from the command at time s to a knot D ∈ [T0, 2 T0) ahead; the
      command's velocity there is off the path's by at most ≈ a T0/4 at each end, which adds
      (4 + 2)(a T0/4)/D ≤ 1.5 a, and the knots' step adds 6 step / D² ≤ 6 step / T0²;
    - the first knot's one-sided tangent is off by a T0/2, within the same margin.

    So A = 5 a + 6 step / T0² (a margin over 4.5 a).
    """
    return 5.0 * CURVATURE + 6.0 * step / T0**2


def assert_c1(samples: list[Target], bound: float) -> None:
    position, velocity = c1_metrics(samples)
    dt = float(np.diff([s.time for s in samples]).max())
    assert position.max() <= bound * dt**2 / 4.0, (position.max(), bound * dt**2 / 4.0)
    assert velocity.max() <= bound * dt, (velocity.max(), bound * dt)


@pytest.mark.parametrize("cycle", [0.004, 0.012])
def test_the_command_follows_the_path_and_stays_c1_at_4_and_12_ms(cycle: float) -> None:
    """10 ms knots sampled every 4 or 12 ms (not multiples): the spline through the knots,
    q(t) to within the spline's error (a T0²/8 ≈ 4e-5 rad here), C¹ within A = 5 a."""
    samples = drive(cycle, 0.6)
    assert_c1(samples, acceleration_bound())
    settled = [s for s in samples if s.time > 2 * T0 + 2 * cycle]
    error = max(np.abs(s.joint_positions - joint_path(s.time)).max() for s in settled)
    assert error < CURVATURE * T0**2 / 8.0
    assert all(not s.past_end for s in samples)


@pytest.mark.parametrize("cycle", [0.004, 0.012])
def test_a_segment_that_replaces_the_old_one_midway_leaves_no_jump(cycle: float) -> None:
    """Every seventh segment moves the path by 5e-5 rad (the controller changed its mind):
    the command stays C¹ within A = 5 a + 6 step / T0², and goes onto the new path."""
    step = 5e-5
    offsets = {k: step * (k // 7) for k in range(7, 60, 7)}
    samples = drive(cycle, 0.6, offsets=offsets)
    assert_c1(samples, acceleration_bound(step))
    last = samples[-1]
    assert np.abs(last.joint_positions - joint_path(last.time, step * 8)).max() < 1e-4


def test_a_switch_is_continuous_in_position_and_velocity_at_its_instant() -> None:
    """Sampled at the same instant just before and just after a new segment arrives (one far
    off the old one), the command is the same: its left and right limits agree (C¹), and
    the knots of the new segment are reached one period and a bit later."""
    sampler = SegmentSampler(joint_path(0.0), T0)
    sampler.receive(in_joints(segment(0)))
    for t in np.arange(1, 9) * 0.0043:
        sampler.sample(float(t))
    s = 0.0043 * 9
    before = sampler.sample(s)
    assert sampler.receive(in_joints(segment(3, offset=0.01)))
    after = sampler.sample(s)
    np.testing.assert_array_equal(after.joint_positions, before.joint_positions)
    np.testing.assert_array_equal(after.joint_velocities, before.joint_velocities)
    first_knot = 6 * T0  # the first knot at least one period after s = 38.7 ms
    on_knot = sampler.sample(first_knot)
    np.testing.assert_allclose(on_knot.joint_positions, joint_path(first_knot, 0.01), atol=1e-9)


@pytest.mark.parametrize("cycle", [0.004, 0.012])
def test_late_and_missing_controller_cycles_keep_following_the_newest_segment(
    cycle: float,
) -> None:
    """Segments 20-22 never come, segment 40 comes 3 periods late (after 41-43: stale,
    dropped): the command goes on along the newest segment's knots (the path), never holds,
    and stays C¹ within A = 5 a.

    A segment of H knots bridges H − latency − 1 periods less the lead (here 60 ms − 12 ms)
    at full speed: in its last period the command decelerates onto the last knot, as the
    simulated robot does (the supervisor's controller watchdog trips before that).
    """
    samples = drive(cycle, 0.6, missing=frozenset(range(20, 23)), late={40: 3})
    assert_c1(samples, acceleration_bound())
    outage = [s for s in samples if s.segment_sent_at == pytest.approx(19 * T0)]
    assert outage[-1].time - outage[0].time > 2 * T0
    error = max(np.abs(s.joint_positions - joint_path(s.time)).max() for s in outage)
    assert error < CURVATURE * T0**2 / 8.0
    assert min(np.abs(s.joint_velocities).max() for s in outage) > 0.0
    assert not any(s.segment_sent_at == pytest.approx(40 * T0) for s in samples)


def test_a_stale_segment_is_dropped_and_counted() -> None:
    sampler = SegmentSampler(joint_path(0.0), T0)
    assert sampler.receive(in_joints(segment(5)))
    assert not sampler.receive(in_joints(segment(4)))
    assert sampler.stale_segments == 1 and sampler.newest is not None
    assert sampler.newest.sent_at == pytest.approx(5 * T0)


@pytest.mark.parametrize("cycle", [0.004, 0.012])
def test_past_the_segments_end_the_command_decelerates_onto_its_last_knot_and_holds(
    cycle: float,
) -> None:
    """The controller stops after segment 10: the command decelerates onto the last knot
    (its tangent is zero) without a jump, within A = 5 a + 6 |q̇|/T0 (a stop from speed |q̇|
    within one period: the Hermite piece to rest has |q̈| ≤ 6 |q̇| / T0 at its ends), then
    holds the knot's joints exactly, and says so."""
    samples = drive(cycle, 0.3, missing=frozenset(range(11, 40)))
    speed = max(np.abs(s.joint_velocities).max() for s in samples)
    assert_c1(samples, acceleration_bound() + 6.0 * speed / T0)
    end = 18 * T0  # segment 10's last knot
    after = [s for s in samples if s.time > end + T0 + 1e-9]
    assert after and all(s.past_end for s in after)
    assert not any(s.past_end for s in samples if s.time <= end)
    last_knot = paper_robot().kin.inverse(segment(10).poses[-1], joint_path(end))
    for s in after:
        np.testing.assert_allclose(s.joint_positions, last_knot, atol=1e-9)
        assert not np.any(s.joint_velocities)


def test_the_execution_time_is_one_robot_cycle_after_the_robot_sent_plus_its_delay() -> None:
    """RSI and EGM apply an answer at the start of the robot cycle after the one whose state
    packet it answers: sent half a round trip before it arrived."""
    assert execution_time(1.0, 0.004, 0.002, 0.003) == pytest.approx(1.0 - 0.001 + 0.004 + 0.003)
    assert execution_time(1.0, 0.012, 0.0, 0.0) == pytest.approx(1.012)


@pytest.mark.parametrize("delay", [0.0, 0.0037, 0.007])
def test_a_constant_delay_shifts_the_sampled_path_by_exactly_that_delay(delay: float) -> None:
    """With a robot-side delay d, the command of the cycle at `now` is the path at
    now + cycle + d: at now = t_i − cycle − d it is knot i's joints (to the IK's tolerance)."""
    cycle = 0.004
    sampler = SegmentSampler(joint_path(0.0), T0)
    sampler.receive(in_joints(segment(0, knots=60)))
    sampler.sample(execution_time(0.0, cycle, 0.0, delay))  # the first piece: onto the knots
    for i in range(5, 50, 3):
        now = (i + 1) * T0 - cycle - delay
        target = sampler.sample(execution_time(now, cycle, 0.0, delay))
        np.testing.assert_allclose(target.joint_positions, joint_path((i + 1) * T0), atol=1e-9)


def test_samples_must_not_go_back_in_time() -> None:
    sampler = SegmentSampler(joint_path(0.0), T0)
    sampler.sample(0.01)
    with pytest.raises(ValueError, match="before the previous one"):
        sampler.sample(0.009)


def test_before_the_first_segment_the_robot_holds_where_it_stands() -> None:
    q0 = joint_path(0.0)
    target = SegmentSampler(q0, T0).sample(0.05)
    np.testing.assert_array_equal(target.joint_positions, q0)
    assert not np.any(target.joint_velocities) and target.segment_sent_at is None


def test_the_sampler_commands_what_the_simulated_robot_commands() -> None:
    """The simulated robot (fcctl.robot.inner_loop.InnerLoop) and the sampler, fed the same
    segments (one period of latency, segments 20-22 lost, every seventh one a step off the
    path), command the same joints at the robot's ticks and in between (4 ms apart): one
    interpolation for the simulation and the real robot, to the inverse kinematics' tolerance."""
    robot = paper_robot()
    config = robot.config
    mount = MountGeometry.from_config(config)
    arm = robot.kin.model
    flange = arm.getFrameId(config.robot.flange_frame)
    servo = JointServo(
        config, payload_model(arm, flange, mount), joint_path(0.0), config.plant.step
    )
    inner = InnerLoop(config, ArmKinematics(arm, flange, mount.T_f_a), servo, joint_path(0.0))
    sampler = SegmentSampler(joint_path(0.0), T0)
    largest = 0.0
    for k in range(50):
        t = k * T0
        if k > 0 and k - 1 not in (20, 21, 22):
            offset = 2e-5 * ((k - 1) // 7)
            seg = segment(k - 1, offset)
            inner.send(Segment(seg.sent_at, seg.knot_times, seg.poses, seg.wrench_world))
            sampler.receive(in_joints(seg))
        inner.tick(t, joint_path(t))
        for s in (t, t + 0.004, t + 0.008):
            largest = max(
                largest, np.abs(sampler.sample(s).joint_positions - inner.command(s)[0]).max()
            )
    assert largest < 1e-8


def test_the_knots_cross_a_mailbox_to_the_robot_cycles_side() -> None:
    """The controller's side writes a segment's joint knots into a Mailbox (the answering
    process's way in); read back there they are the same arrays and sample the same."""
    knots = KnotJoints(paper_robot().kin, paper_robot().q0, T0)(segment(3))
    box = Mailbox.create(JointKnots.layout(H, 6))
    try:
        box.write(knots.arrays())
        read = box.read()
        assert read is not None
        back = JointKnots.from_arrays(read[1])
    finally:
        box.close()
    assert back.sent_at == knots.sent_at
    for name, array in knots.arrays().items():
        np.testing.assert_array_equal(back.arrays()[name], array)
    here, there = SegmentSampler(joint_path(0.0), T0), SegmentSampler(joint_path(0.0), T0)
    here.receive(knots)
    there.receive(back)
    for t in (0.041, 0.05, 0.063, 0.09):
        a, b = here.sample(t), there.sample(t)
        np.testing.assert_array_equal(a.joint_positions, b.joint_positions)


def test_the_robot_clock_ignores_the_arrivals_jitter() -> None:
    """Packets sent every 4 ms by the robot's clock, each arriving 0.2 ms later plus a jitter
    of up to 7 ms (the receiving machine busy): the send times come out on the robot's grid,
    the least delayed packet's offset, whatever the jitter (to within the drift the offset
    may take on between two packets on time: 0.4 µs per 4 ms)."""
    rng = np.random.default_rng(1)
    clock = RobotClock(round_trip=0.0004)
    robot_times = np.arange(3000) * 0.004
    jitter = np.where(rng.random(3000) < 0.1, rng.uniform(0.0, 0.007, 3000), 0.0)
    jitter[0] = 0.003  # even the first packet late
    sent = [clock.sent(t, t + 0.0002 + j) for t, j in zip(robot_times, jitter, strict=True)]
    settled = np.flatnonzero(jitter == 0.0)[0]  # from the first packet on time
    error = np.abs(np.array(sent[settled:]) - robot_times[settled:])
    assert error.max() < 1e-5  # against 7 ms of jitter
    assert np.all(error[jitter[settled:] == 0.0] < 1e-12)  # on time: on the grid


def test_the_robot_clock_follows_a_robot_clock_that_runs_slow() -> None:
    """A robot clock 50 ppm slower than the drive's over an hour: the offset follows it
    (within the 100 ppm the minimum may grow by between two packets at 4 ms: 0.4 µs) instead
    of falling 180 ms behind."""
    clock = RobotClock(round_trip=0.0)
    robot_times = np.arange(0, 3600.0, 0.004)
    arrivals = robot_times * (1.0 + 50e-6)
    sent = np.array([clock.sent(t, a) for t, a in zip(robot_times, arrivals, strict=True)])
    assert np.abs(sent - arrivals).max() < 1e-6
