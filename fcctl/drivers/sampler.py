"""From a predictive segment to one target per robot cycle (§2 on a real robot's interface).

The paper's controller hands the robot "a part of the robot trajectory that covers the period
beginning at the current time step and lasting for some robot time constants" (F. Lange et
al., "Revised Force Control Using a Compliant Sensor with a Position Controlled Robot", ICRA
2012, §2), so that the robot can execute the desired motion as an ideal robot would.
KUKA RSI and ABB EGM take one target per robot cycle (4 or 12 ms), not a segment. Each cycle
the driver asks the sampler for the joint target the robot is to execute at the time it will
execute it, and the sampler answers from the newest segment with the simulated robot's own
interpolation (fcctl/robot/inner_loop.py, through the shared pieces of `fcctl.motion`): the
segment's tcp poses become joint targets at its knots by the model's inverse kinematics, each
knot's Cartesian tangent is mapped to the joints by the tcp Jacobian, and a cubic Hermite piece
runs from the current command (position and velocity) to the knot ahead. So:

- between the knots the command is the spline through them, whatever the robot cycle: the
  10 ms knots and the 4 or 12 ms samples need not be multiples of each other;
- a new segment starts a piece from the command at that instant: no jump in position or
  velocity (C¹), and from its first knot on the command is the new segment's spline;
- a late or missing controller cycle changes nothing: the sampler keeps following the newest
  segment's knots into the future (that is what the segment is for);
- past the segment's last knot, whose tangent is zero, the command has decelerated onto it and
  holds it; the target says so (`past_end`), and the supervisor's controller watchdog acts.

Why joints and not tcp poses: the interpolation is then the simulated robot's, so what fcctl
simulates is what the real robot is sent; the joint limits are checked on what is commanded;
KUKA's axis correction (AK, the configuration of ROS-Industrial's kuka_rsi_hw_interface) and
EGM's joint guidance take joints as they are, and a Cartesian interface (RSI's RKorr, EGM's
pose guidance) gets the forward kinematics of the joint command, which is C¹ as well.

Two halves, so that the robot cycle's path never runs the inverse kinematics: `KnotJoints`
(the controller's side, with the model) turns each segment's knots into joints once, as
`JointKnots`, plain float64 arrays (`arrays()`, `JointKnots.layout`: what a
`fcctl.drivers.mailbox.Mailbox` carries to the process that answers the robot); the
`SegmentSampler` (the robot cycle's side, no model) takes them and evaluates a cubic per
sample, planning the next piece once per knot.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from fcctl.linalg import solve
from fcctl.model.arm import ArmKinematics
from fcctl.motion import (
    IK_ITERATIONS,
    IK_TOLERANCE,
    hermite_basis,
    hermite_coefficients,
    knot_ahead,
    knot_tangent,
    knot_twist,
)
from fcctl.ports import Segment


def execution_time(
    arrival: float, robot_cycle: float, round_trip: float, robot_delay: float
) -> float:
    """When the robot executes the answer to a state packet that arrived at `arrival` [s].

    RSI and EGM are cycle-synchronous: the robot sends its state at the start of a cycle and
    applies the answer at the start of the next one (RSI requires the answer within the cycle;
    EGM takes the newest target it has at its next cycle). The robot sent the packet half a
    round trip before it arrived (the network's delay taken as symmetric), so the answer is
    executed at arrival − round_trip/2 + robot_cycle, plus `robot_delay`: what the robot's
    own chain adds before the target reaches its servo (its interpolation and filters, from
    its documentation or measured). The same constant lead on every cycle shifts the sampled
    path by exactly that lead. `fcctl drive` takes the send time from the packet's own time
    stamp where it has one (`RobotClock`), not from its arrival, whose jitter the lead would
    carry into the path.
    """
    return arrival - 0.5 * round_trip + robot_cycle + robot_delay


class RobotClock:
    """When the robot sent each packet, on the drive's clock, from the packet's own time stamp.

    A robot's cycles are timed by its own clock (RSI's IPOC counts its interpolation
    milliseconds, EGM's header its `tm`), and it executes each answer one cycle after it
    sent the packet, by that clock. The packet's arrival adds the network's and the
    receiving machine's delays, which vary from packet to packet: an execution time taken
    from arrivals moves the sampled target by that jitter times the path's speed, a step
    the robot follows with a jolt (a 60 kg tool on a compliant sensor rings with it). So the
    execution time is taken from the robot's time stamp, mapped onto the drive's clock by
    the offset of the least delayed packet so far: offset = min(arrival − round_trip/2 −
    robot time). The minimum may grow by `DRIFT` per second of robot time, so that it follows
    a robot clock that runs slower than the drive's; a packet delayed by jitter never moves
    it.

    Args:
        round_trip: the network's round trip [s] (half of it is the packet's way here).
    """

    #: How fast the robot's clock may fall behind the drive's [s/s] (quartz clocks: tens of
    #: ppm).
    DRIFT = 1e-4

    def __init__(self, round_trip: float) -> None:
        self.half = 0.5 * round_trip
        self.offset: float | None = None
        self._last = 0.0

    def sent(self, robot_time: float, arrival: float) -> float:
        """When the packet stamped `robot_time` [s] was sent, on the drive's clock [s]."""
        sample = arrival - self.half - robot_time
        if self.offset is None:
            self.offset = sample
        else:
            self.offset = min(self.offset + self.DRIFT * (robot_time - self._last), sample)
        self._last = robot_time
        return robot_time + self.offset


@dataclass(frozen=True)
class JointKnots:
    """A segment's knots in joints: the robot's joint target and velocity at each knot.

    Attributes:
        sent_at: the segment's `sent_at` [s]; knot_times: (H,) its knot times [s];
        positions: (H, n) [rad]; velocities: (H, n) [rad/s], each knot's Cartesian tangent
            mapped by the tcp Jacobian (zero at the last knot).
    """

    sent_at: float
    knot_times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray

    @staticmethod
    def layout(knots: int, joints: int) -> dict[str, tuple[int, ...]]:
        """The arrays' names and shapes, for a `Mailbox` of segments of `knots` knots."""
        return {
            "sent_at": (1,),
            "knot_times": (knots,),
            "positions": (knots, joints),
            "velocities": (knots, joints),
        }

    def arrays(self) -> dict[str, np.ndarray]:
        """The knots as float64 arrays of `layout`."""
        return {
            "sent_at": np.array([self.sent_at]),
            "knot_times": self.knot_times,
            "positions": self.positions,
            "velocities": self.velocities,
        }

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray]) -> JointKnots:
        """The knots back from `arrays()` (e.g. a `Mailbox` read)."""
        return cls(
            float(arrays["sent_at"][0]),
            np.asarray(arrays["knot_times"]),
            np.asarray(arrays["positions"]),
            np.asarray(arrays["velocities"]),
        )


class KnotJoints:
    """The controller's side: each segment's knots in joints, as the simulated robot turns the
    knot it heads for into joints (its IK tolerance, its tangent).

    Args:
        kinematics: the robot's model (its own `pin.Data`); q0: the joints the robot stands at
            (the first IK's seed; then the previous segment's first knot, then the knot before);
        period: the controller period T0, the knots' spacing [s].
    """

    def __init__(self, kinematics: ArmKinematics, q0: np.ndarray, period: float) -> None:
        self.kin = kinematics
        self.period = period
        self._seed = np.array(q0, dtype=float)

    def __call__(self, segment: Segment) -> JointKnots:
        """`segment`'s knots in joints.

        Raises:
            ValueError: a knot is out of reach of the inverse kinematics.
        """
        kin, poses = self.kin, segment.poses
        positions = np.empty((len(poses), len(self._seed)))
        velocities = np.zeros_like(positions)
        q = self._seed
        for i, pose in enumerate(poses):
            q = positions[i] = kin.inverse(pose, q, tol=IK_TOLERANCE, max_iter=IK_ITERATIONS)
        for i in range(len(poses)):
            tangent = knot_tangent(poses, i, self.period)
            if tangent is not None:
                before, span = tangent
                twist = knot_twist(before, poses[i], poses[i + 1], span, i == 0)
                velocities[i] = solve(kin.tcp_jacobian_local(positions[i]), twist)
        self._seed = positions[0].copy()
        return JointKnots(segment.sent_at, np.asarray(segment.knot_times), positions, velocities)


@dataclass(frozen=True)
class Target:
    """What the robot is to execute at `time`.

    Attributes:
        time: the execution time it was sampled at [s] (the controller's clock).
        joint_positions: (n,) [rad]; joint_velocities: (n,) [rad/s], the command's derivative.
        segment_sent_at: `sent_at` of the segment followed; None before the first one.
        segment_end: the time of the followed segment's last knot [s]; None before the first.
    """

    time: float
    joint_positions: np.ndarray
    joint_velocities: np.ndarray
    segment_sent_at: float | None
    segment_end: float | None

    @property
    def past_end(self) -> bool:
        """The time is past the followed segment's last knot: the command holds it."""
        return self.segment_end is not None and self.time > self.segment_end


class SegmentSampler:
    """The newest segment's knots in joints, sampled at the robot's execution times (see the
    module's text).

    Sample times must not decrease (they are the robot's cycles). Segments may arrive in any
    order: one not newer than the newest is stale and dropped (counted), as the simulated
    robot does. `receive` only publishes the knots (one assignment) and `sample` alone
    changes the command's state, so the two may also run on two threads.

    Args:
        q0: the joints the robot stands at; the command starts there at rest.
        period: the controller period T0, the knots' spacing [s].
    """

    def __init__(self, q0: np.ndarray, period: float) -> None:
        self.period = period
        self.newest: JointKnots | None = None
        self.stale_segments = 0
        self._following: JointKnots | None = None
        self._coeffs = np.zeros((4, len(q0)))
        self._coeffs[0] = q0
        self._start = 0.0  # the piece's start time [s]
        self._end = np.inf  # its end: the knot it heads for [s]; inf: holding
        self._starved = False  # the piece heads for the last knot because the segment ran out
        self._last_time = -np.inf

    def receive(self, knots: JointKnots) -> bool:
        """Take the knots of a segment the controller sent; False if it is not newer than the
        newest (stale)."""
        newest = self.newest
        if newest is not None and knots.sent_at <= newest.sent_at:
            self.stale_segments += 1
            return False
        self.newest = knots
        return True

    def sample(self, t: float) -> Target:
        """The joint target at execution time t [s] (t not before the previous sample's).

        Raises:
            ValueError: t is earlier than the previous sample.
        """
        if t < self._last_time:
            raise ValueError(f"sample time {t} s is before the previous one, {self._last_time} s")
        self._last_time = t
        while t > self._end:  # the piece has reached its knot: the next piece from there
            self._plan(self._end)
        newest = self.newest  # read once: `receive` may publish another meanwhile
        if newest is not self._following:  # a new segment: a piece from the command now
            self._following = newest
            self._starved = False
            self._plan(t)
        q, v = hermite_basis(t - self._start, 2) @ self._coeffs
        knots = self._following
        return Target(
            time=t,
            joint_positions=q,
            joint_velocities=v,
            segment_sent_at=None if knots is None else knots.sent_at,
            segment_end=None if knots is None else float(knots.knot_times[-1]),
        )

    def _plan(self, s: float) -> None:
        """A piece from the command at time s to the knot ahead of s by at least one period
        (as the simulated robot plans each period to the knot one period ahead); past the end,
        to the last knot at rest over one period, then hold."""
        knots = self._following
        assert knots is not None
        q_now, v_now = hermite_basis(s - self._start, 2) @ self._coeffs
        times = knots.knot_times
        i, starved = knot_ahead(times, len(times), s + self.period)
        q_i = knots.positions[i]
        self._start = s
        if starved and self._starved:  # the last piece has brought the command to rest there
            self._coeffs = np.zeros_like(self._coeffs)
            self._coeffs[0] = q_i
            self._end = np.inf
            return
        self._starved = starved
        span = self.period if starved else float(times[i]) - s
        self._coeffs = hermite_coefficients(q_now, v_now, q_i, knots.velocities[i], span)
        self._end = s + span
