"""`fcctl drive`: the paper's controller on a real robot, in real time (issue 10).

Two processes. This one runs the controller on its own clock, one cycle every interface
period T0 (10 ms), exactly as `fcctl simulate` runs it against the simulated world: the
robot's newest measured joints and the sensor's newest reading in, `ForceController.cycle`,
the segment out. The segment's knots are turned into joints here (`KnotJoints`, the robot
model's inverse kinematics) and handed to the answering process (fcctl.experiment.answerer),
which answers every robot packet from the newest of them through the safety supervisor.

The robot's measured state takes the place of the plant's in the record: the plant-rate rows
are the robot's packets (their arrival time, measured joints, the forward kinematics of the
controller's tcp, the sensor's newest reading) and the contact wrench is the one that reading
measures, tared as the controller tares it: the only one a real cell knows. So the run
directory, summary.json and the MCAP topics are those of `fcctl simulate`, plus the drive's
timing: per packet the latency from arrival to answer (/fcctl/drive/robot), per controller
cycle its duration and lateness (/fcctl/drive/controller), summarised in summary.json's
`drive` block.
"""

from __future__ import annotations

import multiprocessing
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from fcctl.config import LoadedExperiment
from fcctl.config.models import ExperimentConfig
from fcctl.config.record import record_groups
from fcctl.control.controller import ForceController
from fcctl.control.reference import Reference
from fcctl.control.world_model import ControllerModel
from fcctl.drivers.mailbox import Mailbox
from fcctl.drivers.netft_port import NetFtSensor
from fcctl.drivers.sampler import KnotJoints
from fcctl.drivers.supervisor import watchdog_within_segment
from fcctl.drivers.udp import UdpEndpoint, url_address
from fcctl.drivers.urls import RobotUrl, SensorUrl
from fcctl.errors import ConfigError, RunInterrupted, SimulationError
from fcctl.experiment.answerer import (
    ENDED,
    ROBOT_CYCLES_MS,
    RUNNING,
    SILENT,
    VIOLATED,
    AnswererSetup,
    answer,
    packet_capacity,
    reading_layout,
    reading_row,
    robot_layout,
    row_reading,
    segment_layout,
)
from fcctl.experiment.replay import ReplaySensor
from fcctl.experiment.run_dir import RunResult, judge_stage, run_stages, stage_config
from fcctl.experiment.runner import InterfaceCounts, StageOutcome, check_decision
from fcctl.experiment.virtual_sensor import VirtualSensor
from fcctl.experiment.world import start_joints
from fcctl.model.arm import ArmKinematics, MountGeometry, load_arm
from fcctl.plant.multibody import sensor_stiffness
from fcctl.ports import RobotState, SensorReading
from fcctl.pose_rows import poses_from_deflections
from fcctl.signals import StageRecord
from fcctl.spatial import pose7, se3_from_config
from fcctl.status import FAILED, INTERRUPTED

#: How far the robot may stand from the config's start pose when the drive begins [m, rad]:
#: the controller's reference starts there, and the supervisor's deviation limit counts from
#: it.
START_TOLERANCE = (0.002, 0.01)

#: How long the answering process may take to hand over its results at the end [s].
RESULTS_TIMEOUT = 10.0


class DriveError(SimulationError):
    """A drive that could not start or was ended by the robot's side (exit 1)."""


@dataclass
class Cell:
    """The controller's side of one drive, built before the robot sends anything."""

    config: ExperimentConfig
    arm: pin.Model
    flange: int
    kinematics: ArmKinematics
    joint_names: tuple[str, ...]
    q_start: np.ndarray
    controller: ForceController
    knots: KnotJoints
    model: ControllerModel


def build_cell(config: ExperimentConfig) -> Cell:
    """The controller, its robot model and the knots' IK, as `run_stage` builds them.

    Raises:
        ConfigError: the URDF cannot be read, the IK seed does not fit the arm, the start
            pose is out of reach.
    """
    base = se3_from_config(config.robot.base_pose)
    arm, flange = load_arm(config.robot.urdf, config.robot.flange_frame, base)
    mount = MountGeometry.from_config(config)
    model = ControllerModel.from_config(config, sensor_stiffness(config), mount)
    reference = Reference(config)
    T_f_a = model.mount.T_f_a

    def kinematics() -> ArmKinematics:  # each user its own pin.Data
        return ArmKinematics(arm, flange, T_f_a)

    kin = kinematics()
    q_start = start_joints(config, kin)
    controller = ForceController(config, kinematics(), reference, model)
    names = tuple(arm.names[i] for i in range(1, arm.njoints))
    knots = KnotJoints(kinematics(), q_start, config.interface.period)
    return Cell(config, arm, flange, kin, names, q_start, controller, knots, model)


def check_drivable(config: ExperimentConfig, protocol: str) -> None:
    """Refuse a config `fcctl drive` cannot run (ConfigError naming the option)."""
    if config.tracking.enabled:
        raise ConfigError.single(
            "true",
            "fcctl drive has no object sensor port: run tracking in simulation",
            path="tracking.enabled",
        )
    drive = config.drive
    lead = max(ROBOT_CYCLES_MS[protocol]) * 1e-3 + drive.robot_delay - 0.5 * drive.round_trip
    problem = watchdog_within_segment(config, lead)
    if problem is not None:
        raise ConfigError.single(f"{config.safety.controller_timeout:g}", problem,
                                 path="safety.controller_timeout")  # fmt: skip


def drive(
    loaded: LoadedExperiment,
    out: Path,
    stage: str,
    robot: RobotUrl,
    sensor: SensorUrl,
    *,
    should_stop: Callable[[], str | None] | None = None,
    overwrite: bool = False,
    say: Callable[[str], None] | None = None,
) -> RunResult:
    """Drive the robot at `robot` with stage `stage` of the experiment, into run directory
    `out` (summary.json, config.yaml, the stage's log, as `fcctl simulate` writes them).

    Raises:
        ConfigError: a config drive cannot run, an address that cannot be bound, a bad
            output directory (nothing is left behind).
    """
    config = stage_config(loaded.config, stage)
    check_drivable(config, robot.protocol)
    cell = build_cell(config)
    max_bytes = (
        config.drive.rsi.max_packet_bytes
        if robot.protocol == "rsi"
        else config.drive.egm.max_packet_bytes
    )
    endpoint = UdpEndpoint(robot.host, robot.port, max_packet_bytes=max_bytes)
    say = say or (lambda _: None)
    say(
        f"drive: listening on {robot.text} for the robot's first packet (at most "
        f"{config.drive.first_packet_timeout:g} s); stage {stage}, sensor {sensor.text}, "
        f"{config.task.duration:g} s"
    )
    try:
        return _drive(loaded, config, cell, endpoint, out, robot, sensor, should_stop,
                      overwrite, say)  # fmt: skip
    finally:
        endpoint.close()


def _open_sensor(
    config: ExperimentConfig, sensor: SensorUrl
) -> NetFtSensor | VirtualSensor | ReplaySensor:
    if sensor.kind == "ati-netft":
        assert sensor.host is not None and sensor.port is not None
        return NetFtSensor((sensor.host, sensor.port), config.drive.netft, config.sensor)
    if sensor.kind == "virtual":
        return VirtualSensor(config)
    assert sensor.stage_log is not None
    return ReplaySensor(sensor.stage_log)


def _drive(
    loaded: LoadedExperiment,
    config: ExperimentConfig,
    cell: Cell,
    endpoint: UdpEndpoint,
    out: Path,
    robot: RobotUrl,
    sensor_url: SensorUrl,
    should_stop: Callable[[], str | None] | None,
    overwrite: bool,
    say: Callable[[str], None],
) -> RunResult:
    port = _open_sensor(config, sensor_url)
    netft = port if isinstance(port, NetFtSensor) else None
    # summary.json's `drive` block: what was driven, then how the drive went (the stage
    # fills it in before the summary is saved after it)
    facts: dict[str, Any] = {"robot": robot.text, "sensor": sensor_url.text}

    def measure(cfg: ExperimentConfig) -> tuple[StageOutcome, dict[str, Any]]:
        outcome, metrics, run_facts = _run(
            config, cell, endpoint, robot, port, netft, should_stop, say
        )
        facts.update(run_facts)
        return outcome, metrics

    try:
        return run_stages(loaded, out, [config.controller.stage], measure,
                          overwrite=overwrite, head={"drive": facts})  # fmt: skip
    finally:
        if netft is not None:
            netft.close()


class _ControllerSensor:
    """The controller's sensor port in a drive: the Net F/T's newest reading (from the
    answering process's mailbox), the virtual cell moved to the robot's joints, or the
    replay."""

    def __init__(
        self,
        port: NetFtSensor | VirtualSensor | ReplaySensor,
        box: Mailbox | None,
    ) -> None:
        self.port, self.box = port, box
        self._last: SensorReading | None = None

    def read(self, state: RobotState, clock: Callable[[], float]) -> SensorReading | None:
        port = self.port
        if isinstance(port, NetFtSensor):
            assert self.box is not None
            got = self.box.read()
            if got is not None:
                self._last = row_reading(got[1]["reading"])
            return self._last
        if isinstance(port, VirtualSensor):
            port.follow(state.time, state.joint_positions)
            return port.read()
        if port.clock is not clock:
            port.clock = clock  # the replay runs on the drive's clock
        return port.read()


def _run(
    config: ExperimentConfig,
    cell: Cell,
    endpoint: UdpEndpoint,
    robot_url: RobotUrl,
    port: NetFtSensor | VirtualSensor | ReplaySensor,
    netft: NetFtSensor | None,
    should_stop: Callable[[], str | None] | None,
    say: Callable[[str], None],
) -> tuple[StageOutcome, dict[str, Any], dict[str, Any]]:
    """The stage: the answering process started, the controller's loop, the record; its
    outcome, metrics and the drive's facts for summary.json's `drive` block (`_finish`)."""
    n = len(cell.joint_names)
    period = config.interface.period
    n_cycles = round(config.task.duration / period)
    horizon = config.interface.horizon_cycles
    robot_box = Mailbox.create(robot_layout(n))
    segment_box = Mailbox.create(segment_layout(horizon, n))
    sensor_box = Mailbox.create(reading_layout()) if netft is not None else None
    context = multiprocessing.get_context("fork")
    stop = context.Event()
    receiver, sender = context.Pipe(duplex=False)
    setup = AnswererSetup(
        config=config,
        protocol=robot_url.protocol,
        endpoint=endpoint,
        kinematics=ArmKinematics(cell.arm, cell.flange, cell.model.mount.T_f_a),
        knots=horizon,
        joint_count=n,
        robot=robot_box.name,
        segment=segment_box.name,
        sensor=None if sensor_box is None else sensor_box.name,
        netft=netft,
        stop=stop,
        results=sender,
        receiver=receiver,
    )
    process = context.Process(target=answer, args=(setup,), name="fcctl-drive-answerer")
    process.start()
    sender.close()
    try:
        return _control(config, cell, robot_url, port, robot_box, segment_box, sensor_box,
                        process, stop, receiver, n_cycles, should_stop, say)  # fmt: skip
    finally:
        stop.set()
        process.join(RESULTS_TIMEOUT)
        if process.is_alive():
            process.kill()
            process.join()
        for box in (robot_box, segment_box, sensor_box):
            if box is not None:
                box.close()


def _control(
    config: ExperimentConfig,
    cell: Cell,
    robot_url: RobotUrl,
    port: NetFtSensor | VirtualSensor | ReplaySensor,
    robot_box: Mailbox,
    segment_box: Mailbox,
    sensor_box: Mailbox | None,
    process: Any,
    stop: Any,
    receiver: Any,
    n_cycles: int,
    should_stop: Callable[[], str | None] | None,
    say: Callable[[str], None],
) -> tuple[StageOutcome, dict[str, Any], dict[str, Any]]:
    period = config.interface.period
    stage = config.controller.stage
    groups = (record_groups(config) & {"impedance"}) | {"drive"}
    rows_max = packet_capacity(config)  # the answering process's, row for row
    rec = StageRecord.allocate(stage, cell.joint_names, n_cycles, rows_max, groups)
    record_cycle = rec.cycle_recorder({"pose": pose7})
    readings = np.zeros((n_cycles, 6))
    controller_seconds = np.zeros(n_cycles)
    sensor = _ControllerSensor(port, sensor_box)
    address = url_address(robot_url.host, robot_url.port)

    # Wait for the robot's first packet (the answering process says when it came).
    deadline = time.monotonic() + config.drive.first_packet_timeout + 1.0
    start = None
    got = None
    while time.monotonic() < deadline:
        got = robot_box.read()
        if got is not None and got[1]["status"][0] == RUNNING:
            start = float(got[1]["start"][0])
            break
        if got is not None and got[1]["status"][0] == ENDED:
            break
        if should_stop is not None and should_stop() is not None:
            break
        time.sleep(0.001)

    def abort(
        error: SimulationError | RunInterrupted,
    ) -> tuple[StageOutcome, dict[str, Any], dict[str, Any]]:
        """End before the first cycle: the answering process stopped, nothing recorded."""
        stop.set()
        report = _results(receiver, process)
        return _finish(config, cell, rec, readings, controller_seconds, 0, report, error)

    if start is None:
        if should_stop is not None and (name := should_stop()) is not None:
            error: SimulationError | RunInterrupted = RunInterrupted(name, 0.0)
        else:
            error = DriveError(
                f"the robot sent nothing to {address} within "
                f"{config.drive.first_packet_timeout:g} s (drive.first_packet_timeout): start "
                "the RSI or EGM program on the robot, and check that it sends to this address",
                time=0.0,
                quantity="robot",
            )
        return abort(error)

    assert got is not None
    q_robot = np.asarray(got[1]["joints"], dtype=float)
    T_start, T_config = cell.kinematics.tcp_pose(q_robot), cell.kinematics.tcp_pose(cell.q_start)
    off = float(np.linalg.norm(T_start.translation - T_config.translation))
    turn = float(np.linalg.norm(pin.log3(T_config.rotation.T @ T_start.rotation)))
    if off > START_TOLERANCE[0] or turn > START_TOLERANCE[1]:
        return abort(
            DriveError(
                f"the robot stands {off * 1e3:.1f} mm and {turn * 1e3:.1f} mrad from the config's "
                f"start pose (at most {START_TOLERANCE[0] * 1e3:g} mm, "
                f"{START_TOLERANCE[1] * 1e3:g} mrad): move it to the start of task.goal_pose's "
                "approach before the drive",
                time=0.0,
                quantity="robot start",
            )
        )

    def clock() -> float:
        return time.monotonic() - start

    if sensor_box is not None:  # the Net F/T's stream starts with the robot: its first record
        until = time.monotonic() + config.safety.sensor_timeout
        while sensor_box.sequence == 0 and time.monotonic() < until:
            time.sleep(0.0005)

    say(f"drive: the robot's first packet came; controller running for "
        f"{config.task.duration:g} s")  # fmt: skip
    error = None  # type: ignore[assignment]
    k = 0
    state_seq = 0
    joints = q_robot
    state_time = 0.0
    try:
        for k in range(n_cycles):
            due = start + k * period
            delay = due - time.monotonic()
            if delay > 0.0:
                time.sleep(delay)
            began = time.monotonic()
            lateness = began - due
            t = k * period
            if should_stop is not None and (name := should_stop()) is not None:
                raise RunInterrupted(name, t)
            got = robot_box.read(state_seq)
            if got is not None:
                state_seq, values = got
                status = values["status"][0]
                if status == VIOLATED:
                    raise DriveError("the safety supervisor stopped the robot", time=t,
                                     quantity="safety")  # fmt: skip
                if status == ENDED:
                    raise DriveError(f"the robot stopped sending to {address}", time=t,
                                     quantity="robot")  # fmt: skip
                joints, state_time = values["joints"].copy(), float(values["time"][0])
            if not process.is_alive():
                raise DriveError("the answering process ended", time=t, quantity="fcctl")
            state = RobotState(t, joints)
            reading = sensor.read(RobotState(state_time, joints), clock)
            if reading is None:
                raise DriveError("no sensor reading yet", time=t, quantity="sensor")
            out = cell.controller.cycle(state, reading)
            check_decision(out)
            try:
                knots = cell.knots(out.segment)
            except ValueError as exc:
                raise SimulationError(str(exc), time=t, quantity="joint target") from None
            segment_box.write({**knots.arrays(), "reading": reading_row(reading)})
            duration = time.monotonic() - began
            controller_seconds[k] = duration
            detection = out.detection
            record_cycle.put(
                k,
                {
                    "cycle": out,
                    "saturated": reading.saturated,
                    "contact_detected": detection is not None and detection.delta > 0.5,
                    "timing": _Timing(duration, lateness),
                },
            )
            readings[k] = reading.deflection
        else:
            k = n_cycles
    except (SimulationError, RunInterrupted) as exc:
        error = exc
    except Exception as exc:  # a fault of fcctl itself: a failed drive, the robot held
        error = SimulationError(
            f"internal error: {type(exc).__name__}: {exc}", time=k * period, quantity="fcctl"
        )
    stop.set()
    report = _results(receiver, process)
    return _finish(config, cell, rec, readings, controller_seconds, k, report, error)


@dataclass(frozen=True)
class _Timing:
    duration: float
    lateness: float


def _results(receiver: Any, process: Any) -> dict[str, Any]:
    """The answering process's report, or what is known without it."""
    if receiver.poll(RESULTS_TIMEOUT):
        try:
            report: dict[str, Any] = receiver.recv()
            return report
        except EOFError:
            pass
    return {"error": "the answering process ended without its report"}


def _finish(
    config: ExperimentConfig,
    cell: Cell,
    rec: StageRecord,
    readings: np.ndarray,
    controller_seconds: np.ndarray,
    n_c: int,
    report: dict[str, Any],
    error: SimulationError | RunInterrupted | None,
) -> tuple[StageOutcome, dict[str, Any], dict[str, Any]]:
    """The record's robot rows from the answering process's, the metrics and the timing, and
    the drive's facts: real-time priority, how the answering process ended, the robot cycle."""
    rows = report.get("rows")
    n_p = 0
    if rows is not None:
        n_p = min(len(rows["arrival"]), len(rec.plant_time))
        _robot_rows(rec, rows, n_p, cell)
    rec.measured_deflection[:n_c] = poses_from_deflections(readings[:n_c])
    violation = report.get("violation")
    if error is None and report.get("error"):
        error = SimulationError(str(report["error"]), time=n_c * config.interface.period,
                                quantity="fcctl")  # fmt: skip
    if violation is not None:
        detail = (
            f"{violation['option']} exceeded: {violation['value']:.4g} {violation['unit']} "
            f"> {violation['threshold']:.4g} {violation['unit']} ({violation['detail']})"
        )
        error = DriveError(detail, time=float(violation["time"]), quantity="safety")
    if error is None and report.get("ended") == SILENT:
        error = DriveError("the robot stopped sending", time=n_c * config.interface.period,
                           quantity="robot")  # fmt: skip
    record = rec.truncated(n_c, n_p)
    if error is not None:
        record.status = INTERRUPTED if isinstance(error, RunInterrupted) else FAILED
        record.message = str(error)
    outcome = StageOutcome(
        record, error, controller_seconds[:n_c], 0.0, 0, InterfaceCounts(sent=n_c), None
    )
    timing = drive_timing(config, rows, report, controller_seconds[:n_c], rec.cycle_lateness[:n_c])

    def drive_metrics(outcome: StageOutcome, config: ExperimentConfig) -> dict[str, Any]:
        return {"drive": timing} if violation is None else {"drive": timing, "violation": violation}

    facts = {
        "realtime": report.get("realtime") is None,
        "realtime_refused": report.get("realtime"),
        "ended": report.get("ended"),
        "robot_cycle_ms": timing.get("robot_cycle_ms"),
    }
    return outcome, judge_stage(outcome, config, drive_metrics), facts


def _robot_rows(rec: StageRecord, rows: dict[str, np.ndarray], n_p: int, cell: Cell) -> None:
    """The plant-rate rows of a drive: the robot's packets."""
    t = rows["arrival"][:n_p]
    q = rows["measured"][:n_p]
    rec.plant_time[:n_p] = t
    rec.joint_position[:n_p] = q
    if n_p > 1:
        rec.joint_velocity[:n_p] = np.gradient(q, t, axis=0) if np.all(np.diff(t) > 0) else 0.0
    rec.joint_effort[:n_p] = 0.0  # RSI and EGM report no joint torques
    kin = cell.kinematics
    for i in range(n_p):
        rec.tcp_pose[i] = pose7(kin.tcp_pose(q[i]))
    rec.deflection[:n_p] = rows["deflection"][:n_p]
    # The contact wrench a real cell knows: the sensor's reading at each packet, tared as the
    # controller tares it (the wrench the robot exerts is the contact's on the tool negated);
    # none before the first reading came.
    readings, controller = rows["deflection"][:n_p], cell.controller
    for row in np.flatnonzero(rows["read"][:n_p]).tolist():
        rec.contact_wrench_tcp[row] = -controller.measured_wrench(q[row], readings[row])
    rec.answer_latency[:n_p] = rows["latency"][:n_p]
    rec.execution_time[:n_p] = rows["execution"][:n_p]
    rec.command_state[:n_p] = rows["state"][:n_p]
    rec.commanded_position[:n_p] = rows["commanded"][:n_p]


def _percentiles(values: np.ndarray, scale: float = 1e3) -> dict[str, float | None]:
    if not len(values):
        return {"p50": None, "p99": None, "p99_9": None, "max": None}
    p = np.percentile(values, [50.0, 99.0, 99.9]) * scale
    return {
        "p50": float(p[0]),
        "p99": float(p[1]),
        "p99_9": float(p[2]),
        "max": float(values.max() * scale),
    }


def drive_timing(
    config: ExperimentConfig,
    rows: dict[str, np.ndarray] | None,
    report: dict[str, Any],
    durations: np.ndarray,
    lateness: np.ndarray,
) -> dict[str, Any]:
    """summary.json's `drive` block of a stage: the robot's packets and the controller's
    cycles, in ms (p50, p99, p99.9, max), with the late and missed counts."""
    cycle = report.get("robot_cycle")
    latency = rows["latency"] if rows is not None else np.zeros(0)
    period = config.interface.period
    answered = len(latency)
    superseded = int(report.get("superseded", 0))
    late = int((latency > cycle).sum()) if cycle else 0
    return {
        "robot_cycle_ms": None if cycle is None else cycle * 1e3,
        "packets_answered": answered,
        # Answered beyond the record's capacity (`packet_capacity`): missing from the log.
        "packets_not_recorded": int(report.get("not_recorded", 0)),
        "answer_latency_ms": _percentiles(latency),
        "answers_late": late,
        # A packet superseded before it was answered missed its cycle as well.
        "answered_in_time_share": (
            (answered - late) / (answered + superseded) if answered else None
        ),
        "packets_missed": report.get("lost", 0),
        "packets_superseded": superseded,
        "answers_withheld": report.get("withheld", 0),
        # RSI's Delay of the last packet: the late answers as the robot counted them.
        "robot_counted_late": report.get("robot_late"),
        "packets_older": report.get("older", 0),
        "packets_dropped": report.get("dropped", {}),
        "segments_stale": report.get("stale_segments", 0),
        "controller_cycles": len(durations),
        "controller_duration_ms": _percentiles(durations),
        "controller_lateness_ms": _percentiles(lateness),
        "controller_late": int((lateness + durations > period).sum()),
        "controller_missed": int((lateness > period).sum()),
    }
