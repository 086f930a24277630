"""The process of `fcctl drive` that answers the robot (issue 10, requirements 1, 2–6).

KUKA RSI and ABB EGM send the robot's state every 4 or 12 ms and want the answer within the
cycle. Python runs one thread at a time, so a thread beside the controller would wait for the
interpreter whenever the controller, the log writer or the garbage collector holds it
(benchmarks/bench_realtime.py measures it: docs/real-robots.md, "Real time"). So the packets
are answered by a process of its own, at real-time priority where the system allows it, with
the collector off. It shares three mailboxes (fixed float64 arrays in shared memory behind a
sequence lock, `fcctl.drivers.mailbox`) with the controller's process:

- `robot`: written here at every packet: the drive's status, the robot's measured joints and
  their time, for the controller's robot port;
- `segment`: written by the controller every cycle: the newest segment's knots in joints
  (`JointKnots`) and the sensor reading the controller used;
- `sensor`: with a Net F/T, written here: its newest reading (the sensor is read beside the
  robot, so that the sensor watchdog does not depend on the controller).

Each packet: its arrival is stamped by the socket; the newest queued packet is taken (an
older one is never answered: no stale IPOC); the segment's target at the time the robot will
execute the answer (one robot cycle after the robot sent it, by the robot's own clock:
`RobotClock`) is sampled (`SegmentSampler`), checked by the
`Supervisor` against the programmed reference (`Reference`, the answerer's own) and the
newest reading, and sent with the packet's own IPOC (RSI) or as EgmSensor (EGM). Its latency
(arrival to send) is recorded per packet; the rows go back to the controller's process
through a pipe at the end.

Times are on the drive's clock: seconds of `time.monotonic()` since the robot's first packet.
"""

from __future__ import annotations

import gc
import math
import os
import signal
import time
from collections import Counter
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from multiprocessing.synchronize import Event
from typing import Any

import numpy as np
import pinocchio as pin

from fcctl.config.drive import EgmConfig, RsiConfig
from fcctl.config.models import ExperimentConfig
from fcctl.control.reference import Reference
from fcctl.drivers.egm import EgmCodec, EgmRobotPacket
from fcctl.drivers.mailbox import Mailbox
from fcctl.drivers.netft_port import NetFtSensor
from fcctl.drivers.realtime import realtime_priority
from fcctl.drivers.rsi import RsiCodec, RsiRobotPacket
from fcctl.drivers.sampler import JointKnots, RobotClock, SegmentSampler
from fcctl.drivers.supervisor import (
    FOLLOWING,
    STOPPED,
    STOPPING,
    Command,
    SafetyLimits,
    SensorLoad,
    Supervisor,
)
from fcctl.drivers.udp import UdpEndpoint
from fcctl.model.arm import ArmKinematics
from fcctl.ports import SensorReading

#: `robot` mailbox status: waiting for the first packet; answering; the supervisor stopped
#: the robot (a limit); the answerer has ended (the robot went silent, or never sent).
WAITING, RUNNING, VIOLATED, ENDED = 0.0, 1.0, 2.0, 3.0

#: Codes of `command_state` in the log (DriveRobot.msg's COMMAND_*).
COMMAND_CODES = {FOLLOWING: 0, STOPPING: 1, STOPPED: 2}

#: Why the answerer ended, besides the controller's end.
NEVER_SENT, SILENT = "never sent", "silent"

#: The robot cycles a protocol may run at [ms] (RSI 4 or 12; EGM 4 to 16 in steps of 4).
ROBOT_CYCLES_MS = {"rsi": (4.0, 12.0), "egm": (4.0, 8.0, 12.0, 16.0)}

#: Packets reserved per second of the run, beyond the fastest cycle's (RSI at 4 ms: 250/s).
_ROWS_PER_SECOND = 260


def packet_capacity(config: ExperimentConfig) -> int:
    """The packets a drive of `config` records at most: its task.duration and the hold at
    its end (`drive.end_hold`), plus a second, at the fastest robot cycle with a reserve."""
    return math.ceil((config.task.duration + config.drive.end_hold + 1.0) * _ROWS_PER_SECOND)


def robot_layout(joints: int) -> dict[str, tuple[int, ...]]:
    """The `robot` mailbox: status, the packet's time [s], measured joints [rad], the
    drive's start (monotonic time of the first packet [s])."""
    return {"status": (1,), "time": (1,), "joints": (joints,), "start": (1,)}


def reading_layout() -> dict[str, tuple[int, ...]]:
    """A sensor reading in a mailbox: time [s], deflection (6,), saturated (6, as 0/1)."""
    return {"reading": (13,)}


def segment_layout(knots: int, joints: int) -> dict[str, tuple[int, ...]]:
    """The `segment` mailbox: the knots of the newest segment and the reading it used."""
    return {**JointKnots.layout(knots, joints), **reading_layout()}


def reading_row(reading: SensorReading) -> np.ndarray:
    """A reading as a mailbox row."""
    return np.concatenate(([reading.time], reading.deflection, reading.saturated))


def row_reading(row: np.ndarray) -> SensorReading:
    """A mailbox row as a reading."""
    return SensorReading(float(row[0]), row[1:7].copy(), row[7:13] > 0.5)


class RsiAnswering:
    """RSI's Ethernet object, drive side: the answer repeats the packet's IPOC and carries
    the correction to the command, relative to the start position or to the previous
    target, as `drive.rsi` says."""

    def __init__(self, config: RsiConfig) -> None:
        self.codec = RsiCodec(config)
        self.cartesian = config.correction == "cartesian"
        self._start: np.ndarray | pin.SE3 | None = None
        self._previous: np.ndarray | pin.SE3 | None = None

    def parse(self, data: bytes) -> RsiRobotPacket:
        return self.codec.parse_robot(data)

    def joints(self, packet: RsiRobotPacket) -> np.ndarray | None:
        return packet.actual_joints

    def stamp_ms(self, packet: RsiRobotPacket) -> float | None:
        return float(packet.ipoc)  # IPOC counts the robot's milliseconds

    def newer(self, packet: RsiRobotPacket, than: RsiRobotPacket) -> bool:
        return packet.ipoc > than.ipoc

    def late_count(self, packet: RsiRobotPacket, previous: int | None) -> int | None:
        """The robot's own count of late answers: the packet's Delay, if the configuration
        sends it."""
        return packet.delay if packet.delay is not None else previous

    def start(self, packet: RsiRobotPacket, joints: np.ndarray, pose: pin.SE3) -> None:
        """The start position absolute corrections are relative to: where the robot is."""
        if self.cartesian:
            self._start = packet.actual_pose if packet.actual_pose is not None else pose
        else:
            self._start = joints.copy()
        self._previous = self._start

    def answer(self, packet: RsiRobotPacket, command: Command) -> bytes:
        target = command.tcp_pose if self.cartesian else command.joint_positions
        assert self._start is not None and self._previous is not None
        correction = self.codec.correction(target, self._start, self._previous)
        self._previous = target
        return self.codec.build_answer(packet.ipoc, correction)


class EgmAnswering:
    """EGM position guidance, drive side: EgmSensor with the command's pose or joints, as
    `drive.egm.guidance` says, numbered by its own sequence."""

    def __init__(self, config: EgmConfig) -> None:
        self.codec = EgmCodec(config)
        self.pose = config.guidance == "pose"
        self.sequence = 0

    def parse(self, data: bytes) -> EgmRobotPacket:
        return self.codec.parse_robot(data)

    def joints(self, packet: EgmRobotPacket) -> np.ndarray | None:
        return packet.joints

    def stamp_ms(self, packet: EgmRobotPacket) -> float | None:
        return None if packet.time_ms is None else float(packet.time_ms)

    def newer(self, packet: EgmRobotPacket, than: EgmRobotPacket) -> bool:
        if packet.seqno is None or than.seqno is None:
            return True
        return 0 < (packet.seqno - than.seqno) % 2**32 < 2**31  # seqno wraps at 2³²

    def late_count(self, packet: EgmRobotPacket, previous: int | None) -> int | None:
        """EGM's robot reports no count of late answers."""
        return None

    def start(self, packet: EgmRobotPacket, joints: np.ndarray, pose: pin.SE3) -> None:
        self.sequence = 0

    def answer(self, packet: EgmRobotPacket, command: Command) -> bytes:
        self.sequence += 1
        stamp = packet.time_ms if packet.time_ms is not None else 0
        if self.pose:
            return self.codec.build_sensor(self.sequence, stamp, pose=command.tcp_pose)
        return self.codec.build_sensor(self.sequence, stamp, joints=command.joint_positions)


def protocol_side(name: str, config: ExperimentConfig) -> RsiAnswering | EgmAnswering:
    """The drive side of `name` ("rsi" or "egm") as `config.drive` configures it."""
    return RsiAnswering(config.drive.rsi) if name == "rsi" else EgmAnswering(config.drive.egm)


def robot_cycle_of(interval_ms: float, protocol: str) -> float | None:
    """The robot cycle [s] that an interval between two packets [ms] stands for (the
    nearest of the protocol's cycles within 1 ms), or None."""
    cycles = ROBOT_CYCLES_MS[protocol]
    nearest = min(cycles, key=lambda c: abs(c - interval_ms))
    return nearest * 1e-3 if abs(nearest - interval_ms) <= 1.0 else None


@dataclass
class AnswererSetup:
    """What the answering process is given (it is forked: nothing here is pickled).

    Attributes:
        config: the stage's experiment config (drive, safety, task); protocol: "rsi"/"egm";
        endpoint: the bound socket the robot sends to; kinematics: the robot's model (the
            process's own copy); q_limits are its; joint_count: n;
        robot, segment, sensor: the mailboxes' names (sensor: None unless netft);
        netft: the Net F/T port, read here; stop: set by the controller at its end;
        results: where the rows and counts go at the end (receiver: the other end, closed
        here).
    """

    config: ExperimentConfig
    protocol: str
    endpoint: UdpEndpoint
    kinematics: ArmKinematics
    knots: int
    joint_count: int
    robot: str
    segment: str
    sensor: str | None
    netft: NetFtSensor | None
    stop: Event
    results: Connection
    receiver: Connection
    parent: int = field(default_factory=os.getpid)  # made in the controller's process


class Rows:
    """Preallocated per-packet rows (no allocation in the loop beyond what Python does)."""

    def __init__(self, count: int, joints: int) -> None:
        self.n = 0
        self.not_kept = 0  # answered packets beyond the capacity: counted, not recorded
        self.arrival = np.zeros(count)
        self.latency = np.zeros(count)
        self.execution = np.zeros(count)
        self.state = np.zeros(count, dtype=np.uint8)
        self.measured = np.zeros((count, joints))
        self.commanded = np.zeros((count, joints))
        self.deflection = np.zeros((count, 6))
        self.read = np.zeros(count, dtype=bool)  # a reading had come (deflection is one)

    def add(
        self,
        arrival: float,
        latency: float,
        execution: float,
        state: str,
        measured: np.ndarray,
        commanded: np.ndarray,
        deflection: np.ndarray | None,
    ) -> None:
        i = self.n
        if i >= len(self.arrival):
            self.not_kept += 1  # beyond the reserve (a robot faster than its protocol allows)
            return
        self.arrival[i], self.latency[i], self.execution[i] = arrival, latency, execution
        self.state[i] = COMMAND_CODES[state]
        self.measured[i], self.commanded[i] = measured, commanded
        if deflection is not None:
            self.deflection[i] = deflection
            self.read[i] = True
        self.n = i + 1

    def arrays(self) -> dict[str, np.ndarray]:
        n = self.n
        return {
            "arrival": self.arrival[:n],
            "latency": self.latency[:n],
            "execution": self.execution[:n],
            "state": self.state[:n],
            "measured": self.measured[:n],
            "commanded": self.commanded[:n],
            "deflection": self.deflection[:n],
            "read": self.read[:n],
        }


def answer(setup: AnswererSetup) -> None:
    """The answering process's body: the loop, then the results down the pipe."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the controller's process handles Ctrl-C
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    setup.receiver.close()  # the controller's end: with it closed here, a report to a dead
    # controller fails at once instead of filling the pipe and waiting for ever
    refused = realtime_priority()
    gc.disable()
    report: dict[str, Any] = {"realtime": refused}
    try:
        report.update(_loop(setup))
    except Exception as exc:  # a fault of fcctl itself: said, never a silent hang
        report["error"] = f"internal error in the answering process: {type(exc).__name__}: {exc}"
    try:
        setup.results.send(report)
    except OSError:
        pass  # the controller's process is gone (killed): nobody to report to
    finally:
        setup.results.close()
        setup.endpoint.close()


def _loop(setup: AnswererSetup) -> dict[str, Any]:
    cfg, drive = setup.config, setup.config.drive
    side: Any = protocol_side(setup.protocol, cfg)  # packets of its own protocol
    endpoint = setup.endpoint
    robot = Mailbox.attach(setup.robot, robot_layout(setup.joint_count))
    segments = Mailbox.attach(setup.segment, segment_layout(setup.knots, setup.joint_count))
    sensor_box = None if setup.sensor is None else Mailbox.attach(setup.sensor, reading_layout())
    rows = Rows(packet_capacity(cfg), setup.joint_count)
    counts: Counter[str] = Counter()
    kin, reference = setup.kinematics, Reference(cfg)
    period = cfg.interface.period

    got = endpoint.receive(side.parse, drive.first_packet_timeout)
    while got is not None and side.joints(got.value) is None:
        counts["no joints"] += 1  # a packet without measured joints cannot drive the controller
        got = endpoint.receive(side.parse, drive.first_packet_timeout)
    if got is None:
        robot.write(_robot_row(ENDED, 0.0, np.zeros(setup.joint_count), 0.0))
        return {"ended": NEVER_SENT, "counts": dict(counts), **_endpoint_counts(endpoint)}
    start = got.arrival_ns * 1e-9
    first = got.value
    q0 = np.asarray(side.joints(first), dtype=float)
    side.start(first, q0, kin.tcp_pose(q0))
    sampler = SegmentSampler(q0, period)
    clock = RobotClock(drive.round_trip)
    stamp0 = side.stamp_ms(first)
    if stamp0 is not None:
        clock.sent(0.0, 0.0)  # the first packet: robot time 0 arrived at drive time 0
    last_exec = 0.0
    load = SensorLoad.from_config(cfg)
    tared = False
    supervisor: Supervisor | None = None
    hold = Command(0.0, q0, np.zeros_like(q0), kin.tcp_pose(q0), FOLLOWING)
    if setup.netft is not None:
        setup.netft.request()  # the stream starts with the robot
    robot.write(_robot_row(RUNNING, 0.0, q0, start))
    endpoint.send(side.answer(first, hold))  # the first cycle: stay where the robot is
    rows.add(0.0, time.monotonic() - start, 0.0, FOLLOWING, q0, q0, None)

    previous, previous_stamp = first, side.stamp_ms(first)
    previous_arrival = 0.0
    robot_cycle: float | None = None
    segment_seq = 0
    segment_arrival: float | None = None
    reading: SensorReading | None = None
    ended: str | None = None
    stop_at: float | None = None
    lost = superseded = older = withheld = 0
    robot_late: int | None = None  # the late answers the robot says it counted (RSI's Delay)
    parent = setup.parent
    while True:
        got = endpoint.receive(side.parse, drive.robot_timeout)
        now = time.monotonic() - start
        if got is None:
            if stop_at is None and not setup.stop.is_set():
                ended = SILENT  # the robot stopped sending while the controller ran
            break
        # Every packet queued is counted; only the newest of them is answered (an older one's
        # cycle is past: answering it would send a stale IPOC).
        newest = None
        while got is not None:
            packet = got.value
            if side.joints(packet) is None:
                counts["no joints"] += 1
            elif not side.newer(packet, previous):
                older += 1  # a repeated or reordered packet: its cycle is past, never answered
            else:
                if newest is not None:
                    superseded += 1  # a newer one came before it was answered: late
                arrival = got.arrival_ns * 1e-9 - start
                stamp = side.stamp_ms(packet)
                if robot_cycle is None:
                    interval = (
                        stamp - previous_stamp
                        if stamp is not None and previous_stamp is not None
                        else (arrival - previous_arrival) * 1e3
                    )
                    robot_cycle = robot_cycle_of(interval, setup.protocol)
                    if robot_cycle is not None:
                        limits = SafetyLimits.from_config(cfg, robot_cycle, kin)
                        supervisor = Supervisor(limits, kin, load, q0, 0.0)
                elif stamp is not None and previous_stamp is not None:
                    gap = round((stamp - previous_stamp) * 1e-3 / robot_cycle) - 1
                    lost += max(gap, 0)  # the robot's cycles whose packets never arrived
                previous, previous_stamp, previous_arrival = packet, stamp, arrival
                robot_late = side.late_count(packet, robot_late)
                newest = got
            got = endpoint.receive(side.parse, 0.0)
        if newest is None:
            continue
        packet = newest.value
        arrival = newest.arrival_ns * 1e-9 - start
        joints = side.joints(packet)
        joints = np.asarray(joints, dtype=float)
        status = VIOLATED if _violated(supervisor) else RUNNING
        robot.write(_robot_row(status, arrival, joints, start))

        # The newest sensor reading: the Net F/T's, read here, or the controller's.
        if setup.netft is not None:
            raw = setup.netft.poll()
            if raw is None:
                setup.netft.request()  # no record yet: ask again (the sensor may have been off)
            else:
                reading = SensorReading(raw.time - start, raw.deflection, raw.saturated)
                assert sensor_box is not None
                sensor_box.write({"reading": reading_row(reading)})
        got_segment = segments.read(segment_seq)
        if got_segment is not None:
            segment_seq, arrays = got_segment
            if sampler.receive(JointKnots.from_arrays(arrays)):
                segment_arrival = now
            if setup.netft is None and arrays["reading"][0] >= 0.0:
                reading = row_reading(arrays["reading"])
        if reading is not None and not tared:
            load.tare(reading.deflection, kin.tcp_pose(joints).rotation)
            tared = True

        if supervisor is None or robot_cycle is None:
            command = hold  # the cycle is not known yet: stay where the robot is
            t_exec = arrival
        else:
            if stamp0 is not None and (stamp := side.stamp_ms(packet)) is not None:
                sent = clock.sent((stamp - stamp0) * 1e-3, arrival)  # by the robot's clock
            else:
                sent = arrival - 0.5 * drive.round_trip  # no stamp: by the arrival
            t_exec = max(sent + robot_cycle + drive.robot_delay, last_exec)
            last_exec = t_exec
            if (setup.stop.is_set() or os.getppid() != parent) and stop_at is None:
                supervisor.end()
                stop_at = now
            target = sampler.sample(t_exec)
            ref = reference.pose(t_exec)
            command = supervisor.step(now, target, ref, reading, segment_arrival)
        # An answer that would reach the robot after its cycle is withheld: the robot has
        # moved on to its next packet and would take this one for a stale IPOC.
        due = None if robot_cycle is None else robot_cycle - 0.5 * drive.round_trip
        if due is None or time.monotonic() - start - arrival <= due:
            endpoint.send(side.answer(packet, command))
        else:
            withheld += 1
        latency = time.monotonic() - start - arrival
        rows.add(
            arrival,
            latency,
            t_exec,
            command.state,
            joints,
            command.joint_positions,
            None if reading is None else reading.deflection,
        )
        if _violated(supervisor):
            robot.write(_robot_row(VIOLATED, arrival, joints, start))
        if command.state == STOPPED:
            if os.getppid() != parent:
                break  # the controller is gone and the robot is at rest: stop answering
            if stop_at is not None and now - stop_at > drive.end_hold:
                break  # held as long as the drive holds the robot at its end
            if _violated(supervisor) and setup.stop.is_set():
                break
    robot.write(_robot_row(ENDED, 0.0, q0, start))
    for box in (robot, segments, sensor_box):
        if box is not None:
            box.close()
    violation = None if supervisor is None else supervisor.violation
    return {
        "ended": ended,
        "start": start,
        "robot_cycle": robot_cycle,
        "rows": rows.arrays(),
        "not_recorded": rows.not_kept,
        "lost": lost,
        "superseded": superseded,
        "withheld": withheld,
        "robot_late": robot_late,
        "older": older,
        "stale_segments": sampler.stale_segments,
        "violation": None if violation is None else violation.record(),
        "counts": dict(counts),
        **_endpoint_counts(endpoint),
    }


def _violated(supervisor: Supervisor | None) -> bool:
    return supervisor is not None and supervisor.violation is not None


def _robot_row(status: float, t: float, joints: np.ndarray, start: float) -> dict[str, Any]:
    return {
        "status": np.array([status]),
        "time": np.array([t]),
        "joints": joints,
        "start": np.array([start]),
    }


def _endpoint_counts(endpoint: UdpEndpoint) -> dict[str, Any]:
    return {"received": endpoint.received, "dropped": dict(endpoint.dropped)}
