"""The closed loop: the controller against the simulated world, through the ports, in time.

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

from fcctl.config.models import ExperimentConfig
from fcctl.control.controller import ForceController
from fcctl.control.direct import DirectGains
from fcctl.control.reference import Reference
from fcctl.errors import RunInterrupted, SimulationError
from fcctl.experiment.world import SimulatedWorld
from fcctl.model.arm import ArmKinematics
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
        The stage's record (truncated and marked if the run failed or was interrupted).

    Raises:
        ConfigError: the set-up cannot be built (URDF, unreachable pose, ...).
    """
    world = SimulatedWorld(config)
    reference = Reference(config)
    controller = ForceController(
        config,
        ArmKinematics(world.arm, world.flange_id, world.mount.T_f_a),  # its own pin.Data
        reference,
        world.mount,
        world.sensor_stiffness,
    )
    n_steps, ratio = world.n_steps, world.clock.steps_per_cycle
    n_cycles = (n_steps + ratio - 1) // ratio
    groups = record_groups(config)
    rec = StageRecord.allocate(
        config.controller.stage, world.joint_names, n_cycles, n_steps, groups
    )
    world.bind(rec, "object" in groups)
    robot, sensor, objects, inner = world.robot, world.sensor, world.object_sensor, world.inner
    assert sensor is not None
    # The controller-rate signals from the cycle's values, by their sources in fcctl.signals.
    record_cycle = rec.cycle_recorder({"pose": pose7}).put
    cycle_seconds = np.zeros(n_cycles)
    T_f_s, T_s_a = world.mount.T_f_s, world.mount.T_s_a
    T_w_b = se3_from_config(config.robot.base_pose)
    T_b_w, T_a_f = T_w_b.inverse(), (T_f_s * T_s_a).inverse()
    rec.tf[:, 0] = pose7(T_w_b)  # the fixed links of the chain
    rec.tf[:, 2] = pose7(T_f_s)
    rec.tf[:, 3] = pose7(T_s_a)
    readings = np.zeros((n_cycles, 6))

    duration = n_steps * world.clock.plant_step
    error: SimulationError | RunInterrupted | None = None
    i_cycle = 0
    i = 0
    start = wallclock.perf_counter()
    try:
        for i_cycle in range(n_cycles):
            world.begin_cycle(i_cycle)
            i, t = world.clock.step, world.clock.time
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
            robot.send(out.segment)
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
            # base → flange from the measured joints, through the controller's forward
            # kinematics of the nominal tcp a (fixed to the flange): ᵇT_f = ᵇT_w ʷT_a ᵃT_f.
            rec.tf[i_cycle, 1] = pose7(T_b_w * out.actual_pose * T_a_f)
            world.advance()
        else:
            i_cycle, i = n_cycles, n_steps
    except (SimulationError, RunInterrupted) as exc:
        error = exc
    wall = wallclock.perf_counter() - start
    if on_progress is not None:
        on_progress(duration if error is None else world.clock.time, duration)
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
    "InterfaceCounts",
    "StageOutcome",
    "StopCheck",
    "record_groups",
    "run_stage",
]
