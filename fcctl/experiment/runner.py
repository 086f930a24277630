"""The closed loop: the controller against the simulated world, through the ports, in time.

One stage is one simulation of the configured experiment with one compensation stage. The
loop records into preallocated `StageRecord` buffers; logs and plots are written afterwards
from the record. A failure or an interruption ends the loop early and returns the truncated
record with its status, so that nothing recorded is lost and nothing looks complete that is
not. A failure is a diverging or non-finite state anywhere in the loop (the plant's, checked at
every interface instant and once after the last step; the controller's decision; the robot's
command), an unreachable pose, or a record that does not fit in memory.
"""

from __future__ import annotations

import math
import time as wallclock
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from fcctl.config.models import ExperimentConfig
from fcctl.config.record import record_groups
from fcctl.control.controller import CycleOutput, ForceController
from fcctl.control.direct import DirectGains
from fcctl.control.reference import Reference
from fcctl.errors import RunInterrupted, SimulationError
from fcctl.experiment.world import SimulatedWorld
from fcctl.model.arm import ArmKinematics, load_arm
from fcctl.robot.inner_loop import InnerLoop
from fcctl.signals import StageRecord
from fcctl.spatial import pose7, poses_from_deflections, rotate_inverse, se3_from_config
from fcctl.status import FAILED, INTERRUPTED

StopCheck = Callable[[], str | None]
#: `on_progress(simulated_time_s, duration_s)` of `run_stage`.
ProgressCallback = Callable[[float, float], None]
#: Interface cycles between two progress calls (0.1 s of simulated time at T0 = 10 ms).
PROGRESS_CYCLES = 10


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


def run_stage(
    config: ExperimentConfig,
    *,
    should_stop: StopCheck | None = None,
    on_progress: ProgressCallback | None = None,
) -> StageOutcome:
    """Simulate one stage of the experiment.

    Args:
        config: resolved experiment config (its controller.stage is the stage run).
        should_stop: polled every interface cycle; returns a signal name to stop the run.
        on_progress: called every `PROGRESS_CYCLES` interface cycles and at the end with the
            simulated time and the stage's duration (s).

    Returns:
        The stage's record (truncated and marked if the run failed or was interrupted; empty
        if its world or record did not fit in memory).

    Raises:
        ConfigError: the set-up cannot be built (URDF, unreachable pose, ...).
    """
    try:
        world = SimulatedWorld(config)
        n_steps, ratio = world.n_steps, world.clock.steps_per_cycle
        n_cycles = (n_steps + ratio - 1) // ratio
        groups = record_groups(config)
        rec = StageRecord.allocate(
            config.controller.stage, world.joint_names, n_cycles, n_steps, groups
        )
        world.bind(rec, "object" in groups)
        cycle_seconds = np.zeros(n_cycles)
        readings = np.zeros((n_cycles, 6))
    except MemoryError:
        return _unallocated(config)
    reference = Reference(config)
    model = world.controller_model  # what the controller assumes (controller_model)
    controller = ForceController(
        config,
        ArmKinematics(world.arm, world.flange_id, model.mount.T_f_a),  # its own pin.Data
        reference,
        model,
    )
    robot, sensor, objects, inner = world.robot, world.sensor, world.object_sensor, world.inner
    assert sensor is not None
    # The controller-rate signals from the cycle's values, by their sources in fcctl.signals.
    record_cycle = rec.cycle_recorder({"pose": pose7}).put

    duration = n_steps * world.clock.plant_step
    error: SimulationError | RunInterrupted | None = None
    i_cycle = 0
    start = wallclock.perf_counter()
    try:
        for i_cycle in range(n_cycles):
            world.begin_cycle(i_cycle)
            t = world.clock.time
            if should_stop is not None:
                signal_name = should_stop()
                if signal_name is not None:
                    raise RunInterrupted(signal_name, t)
            if on_progress is not None and i_cycle % PROGRESS_CYCLES == 0:
                on_progress(t, duration)
            reading = sensor.read()
            state = robot.receive()
            measurement = objects.read() if objects is not None else None
            c0 = wallclock.perf_counter()
            out = controller.cycle(state, reading, measurement)
            cycle_seconds[i_cycle] = wallclock.perf_counter() - c0
            check_decision(out)
            robot.send(out.segment)
            check_command(inner, t)
            detection, tracking = out.detection, controller.tracking
            record_cycle(
                i_cycle,
                {
                    "cycle": out,
                    "saturated": reading.saturated,
                    "contact_detected": detection is not None and detection.delta > 0.5,
                    "robot": inner,
                    "packet_status": robot.packet_status,
                    "measurement": measurement,
                    "measurement_age": None if measurement is None else t - measurement.time,
                    "tracking": tracking,
                    "estimated_displacement": None
                    if tracking is None or measurement is None
                    else tracking.displacement(t),
                },
            )
            readings[i_cycle] = reading.deflection  # to measured_deflection in bulk after
            world.advance()
        else:
            i_cycle = n_cycles
            world.plant.check()  # the steps of the last period, which no cycle began after
    except (SimulationError, RunInterrupted) as exc:
        error = exc
    except MemoryError:
        error = SimulationError("out of memory", time=world.clock.time, quantity="run")
    except Exception as exc:  # a fault of fcctl itself: still a failed stage, not a crash
        error = SimulationError(
            f"internal error: {type(exc).__name__}: {exc}", time=world.clock.time, quantity="fcctl"
        )
    wall = wallclock.perf_counter() - start
    if on_progress is not None:
        on_progress(duration if error is None else world.clock.time, duration)
    # Every plant step advanced is kept, those of a period that diverged included (the
    # failing check comes at the next cycle's beginning): they show how it diverged.
    n_rec = n_steps if error is None or i_cycle == n_cycles else world.clock.step
    for rows in _chunks(i_cycle):  # in bulk, in bounded pieces: no record-sized temporaries
        rec.measured_deflection[rows] = poses_from_deflections(readings[rows])
    wrench, quat = rec.contact_wrench_tcp, rec.tcp_pose[:, 3:]
    for rows in _chunks(n_rec):  # world → real tcp frame
        wrench[rows, :3] = rotate_inverse(quat[rows], wrench[rows, :3])
        wrench[rows, 3:] = rotate_inverse(quat[rows], wrench[rows, 3:])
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
    record = rec.truncated(i_cycle, n_rec)
    record.status = INTERRUPTED if isinstance(error, RunInterrupted) else FAILED
    record.message = str(error)
    return StageOutcome(
        record, error, cycle_seconds[:i_cycle], wall, inner.starved_ticks, counts, gains
    )


#: Rows per piece of the bulk conversions after the loop (bounded temporaries).
CHUNK_ROWS = 1 << 16


def _chunks(n: int) -> list[slice]:
    return [slice(a, min(a + CHUNK_ROWS, n)) for a in range(0, n, CHUNK_ROWS)]


def check_decision(out: CycleOutput) -> None:
    """Raise SimulationError if the controller's decision of this cycle is not finite: the
    measured or desired wrench, or the desired pose (its segment starts there).

    NaN and ∞ propagate through a sum; the sum is of Python floats, written out: for the few
    small arrays of a cycle that costs a fraction of numpy's per-call overhead.
    """
    T_w_d = out.desired_pose
    total = (
        sum(out.measured_wrench_tcp.tolist())
        + sum(out.desired_wrench_tcp.tolist())
        + sum(T_w_d.translation.tolist())
        + sum(T_w_d.rotation.ravel().tolist())
    )
    if math.isfinite(total):
        return
    for quantity, value in (
        ("measured wrench", out.measured_wrench_tcp),
        ("desired wrench", out.desired_wrench_tcp),
        ("desired position", T_w_d.translation),
        ("desired orientation", T_w_d.rotation),
    ):
        if not np.isfinite(value).all():
            raise SimulationError(
                f"not finite: {np.array2string(value.ravel(), precision=4)}",
                time=out.time,
                quantity=f"controller {quantity}",
            )


def check_command(inner: InnerLoop, t: float) -> None:
    """Raise SimulationError if the robot's joint command for the coming period (from the
    segment it received over the interface) is not finite."""
    if not math.isfinite(float(inner.command_torque.sum())):
        raise SimulationError(
            "the joint command from the received segment is not finite",
            time=t,
            quantity="robot command",
        )


def _unallocated(config: ExperimentConfig) -> StageOutcome:
    """A stage whose world or record did not fit in memory: failed at t = 0, nothing recorded
    (an empty record, so that the stage still leaves its marked log)."""
    step = config.plant.step
    n_steps = round(config.task.duration / step)
    error = SimulationError(
        f"out of memory: {n_steps} plant steps (task.duration {config.task.duration:g} s "
        f"at plant.step {step:g} s) do not fit; shorten task.duration",
        time=0.0,
        quantity="record",
    )
    arm, _ = load_arm(
        config.robot.urdf, config.robot.flange_frame, se3_from_config(config.robot.base_pose)
    )
    names = tuple(arm.names[i] for i in range(1, arm.njoints))
    record = StageRecord.allocate(config.controller.stage, names, 0, 0, record_groups(config))
    record.status = FAILED
    record.message = str(error)
    return StageOutcome(record, error)


__all__ = [
    "InterfaceCounts",
    "StageOutcome",
    "StopCheck",
    "check_command",
    "check_decision",
    "record_groups",
    "run_stage",
]
