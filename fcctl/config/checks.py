"""Checks that span sections of an experiment config.

Each check takes the whole config (field by field it is valid already) and returns its problems
as (dotted field path, message); the path names the field the message is about, where the
loader locates it in the YAML file or at the `--set` override. `ExperimentConfig` runs
`CROSS_FIELD_CHECKS` in order and reports every problem they find.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from fcctl.config.common import AXES6
from fcctl.config.derived import horizon_from_time_constants, interface_cycles, servo_time_constant
from fcctl.config.impedance_equations import singular_axes

if TYPE_CHECKING:
    from fcctl.config.experiment import ExperimentConfig

#: A problem found by a check: (dotted path of the field it is about, message).
CrossFieldProblem = tuple[str, str]


def _segment(config: ExperimentConfig) -> tuple[int, str]:
    """The predictive segment's length [cycles] and how the config gave it, for messages."""
    interface = config.interface
    derived = horizon_from_time_constants(config)
    if derived is None:
        return interface.horizon_cycles, f"the segment, horizon_cycles ({interface.horizon_cycles})"
    return derived, (
        f"the segment, horizon_time_constants ({interface.horizon_time_constants:g} τ with "
        f"τ = {1e3 * servo_time_constant(config):.3g} ms: {derived} cycle(s) of "
        f"{1e3 * interface.period:g} ms)"
    )


def _whole_multiple(value: float, step: float) -> bool:
    ratio = value / step
    return math.isfinite(ratio) and abs(ratio - round(ratio)) <= 1e-6


def latency_within_segment(config: ExperimentConfig) -> list[CrossFieldProblem]:
    """The interface latency is shorter than the predictive segment.

    The robot executes a segment that arrives `latency_cycles` after it was sent; if that is
    not before the segment ends, the robot runs out of trajectory every cycle.
    """
    interface = config.interface
    horizon, segment = _segment(config)
    if config.controller.type != "predictive" or interface.latency_cycles < horizon:
        return []
    return [
        (
            "interface.latency_cycles",
            f"({interface.latency_cycles}) must be shorter than {segment}: the robot "
            "would run out of trajectory",
        )
    ]


#: The longest predictive segment [cycles]: the paper's is 8; a segment of 10⁴ cycles (100 s
#: at 10 ms) is no prediction any more, and each cycle's segment is computed in full.
MAX_SEGMENT_CYCLES = 10_000


def segment_within_limit(config: ExperimentConfig) -> list[CrossFieldProblem]:
    """The predictive segment is at most `MAX_SEGMENT_CYCLES` long: the controller computes
    every knot of it every cycle, so an absurd horizon (a typo, or horizon_time_constants of a
    servo bandwidth near zero) would make each cycle take forever."""
    horizon, segment = _segment(config)
    if horizon <= MAX_SEGMENT_CYCLES:
        return []
    given = (
        "horizon_cycles"
        if config.interface.horizon_time_constants is None
        else ("horizon_time_constants")
    )
    return [(f"interface.{given}", f"{segment} is longer than {MAX_SEGMENT_CYCLES} cycles")]


def late_packets_within_segment(config: ExperimentConfig) -> list[CrossFieldProblem]:
    """A late packet (latency plus `late_cycles`) still arrives within its own segment.

    Otherwise a late packet would be useless by construction: the robot has passed its end.
    """
    interface = config.interface
    packets = interface.packets
    horizon, segment = _segment(config)
    if (
        config.controller.type != "predictive"
        or not (packets.late_probability or packets.late)
        or interface.latency_cycles + packets.late_cycles < horizon
    ):
        return []
    return [
        (
            "interface.packets.late_cycles",
            f"({packets.late_cycles}) with latency_cycles ({interface.latency_cycles}) must "
            f"be shorter than {segment}: a late packet would arrive after its own "
            "segment has ended",
        )
    ]


def packets_within_run(config: ExperimentConfig) -> list[CrossFieldProblem]:
    """The fixed patterns of lost and late packets name cycles of the run.

    A packet index beyond the run's last interface cycle is a typo or a pattern written for
    another task.duration or interface.period: it would silently do nothing.
    """
    interface = config.interface
    cycles = interface_cycles(config)
    problems = []
    for name in ("lost", "late"):
        beyond = [k for k in getattr(interface.packets, name) if k >= cycles]
        if beyond:
            problems.append(
                (
                    f"interface.packets.{name}",
                    f"packets {beyond} are beyond the run's last cycle ({cycles - 1}; "
                    f"{cycles} cycles of {1e3 * interface.period:g} ms in task.duration)",
                )
            )
    return problems


def interface_period_on_plant_steps(config: ExperimentConfig) -> list[CrossFieldProblem]:
    """The interface period is a whole multiple (at least 1) of the plant step.

    The robot takes a new segment at a plant step; a period between steps would drift
    against the plant clock.
    """
    period, step = config.interface.period, config.plant.step
    if _whole_multiple(period, step) and round(period / step) >= 1:
        return []
    return [
        (
            "interface.period",
            f"must be a whole multiple of plant.step ({step} s), got {period} s",
        )
    ]


def sensor_latency_on_plant_steps(config: ExperimentConfig) -> list[CrossFieldProblem]:
    """The sensor latency is a whole number of plant steps: readings are delayed by steps."""
    if _whole_multiple(config.sensor.latency, config.plant.step):
        return []
    return [("sensor.latency", "must be a whole multiple of plant.step")]


def tare_within_task(config: ExperimentConfig) -> list[CrossFieldProblem]:
    """The tare ends before the task does: otherwise the tool weight is never zeroed."""
    if config.controller.tare.duration < config.task.duration:
        return []
    return [("controller.tare.duration", "must be shorter than task.duration")]


def approach_after_tare(config: ExperimentConfig) -> list[CrossFieldProblem]:
    """An approach given a start time starts after the tare, which averages in free space."""
    start = config.task.approach.start
    if start is None or start >= config.controller.tare.duration:
        return []
    return [("task.approach.start", "must not be before the end of the tare")]


def stage_has_its_deflections(config: ExperimentConfig) -> list[CrossFieldProblem]:
    """A compensation stage gets the sensor deflections it is computed from.

    The §4 stages read every deflection component (the ones named in the message for their
    equation, the others for φ0 or for detecting contact); a sensor that does not measure
    one of them would make the stage act on zeros.
    """
    missing = [axis for axis in AXES6 if axis not in config.sensor.measured_axes]
    stage = config.controller.stage
    if stage == "none" or not missing:
        return []
    needs = {
        "4.2": "the rotational deflection for (28) and the translational one for φ0",
        "4.3": "the lateral deflection for (29) and the full deflection for detecting contact",
        "4.4": "the rotational deflection for (30) and the translational one for φ0",
    }[stage]
    return [
        (
            "controller.stage",
            f"stage {stage} needs {needs}, but the sensor does not measure "
            f"{', '.join(missing)} (sensor.measured_axes)",
        )
    ]


def moves_within_task(config: ExperimentConfig) -> list[CrossFieldProblem]:
    """Every programmed move ends within the task: the run would cut it off half-way."""
    return [
        (f"task.moves.{i}", "ends after task.duration")
        for i, move in enumerate(config.task.moves)
        if move.start + move.duration > config.task.duration
    ]


def direct_control_without_stage(config: ExperimentConfig) -> list[CrossFieldProblem]:
    """The direct controller runs without a compensation stage.

    The §4 stages revise the desired pose of the predictive controller; the direct controller
    computes motion increments, not a desired pose, so there is nothing to revise.
    """
    ctrl = config.controller
    if ctrl.type != "direct" or ctrl.stage == "none":
        return []
    return [
        (
            "controller.stage",
            f"stage {ctrl.stage} revises a desired pose (§4); the direct controller "
            "computes none (controller.type: direct needs stage none)",
        )
    ]


def direct_control_without_impedance(config: ExperimentConfig) -> list[CrossFieldProblem]:
    """The direct controller runs without impedance-based adaptation, which (§2.2) adapts the
    desired pose of the predictive controller."""
    ctrl = config.controller
    if ctrl.type != "direct" or not ctrl.impedance.enabled:
        return []
    return [
        (
            "controller.impedance.enabled",
            "§2.2 adapts the desired pose of the predictive controller; the direct "
            "controller computes none (controller.type: direct)",
        )
    ]


def direct_tuning_leaves_phase_for_the_delay(config: ExperimentConfig) -> list[CrossFieldProblem]:
    """The direct controller's tuning targets leave phase for the loop delay.

    Gains not given are tuned so that the integrator (90°), the PI zero (atan zero_ratio) and
    the delay leave `phase_margin` at the crossover; if the margin and the zero use up the
    90° already, no crossover exists.
    """
    ctrl = config.controller
    direct = ctrl.direct
    if ctrl.type != "direct" or (direct.kp is not None and direct.ki is not None):
        return []
    left = 90.0 - math.degrees(math.atan(direct.zero_ratio)) - direct.phase_margin
    if left > 0.0:
        return []
    return [
        (
            "controller.direct.phase_margin",
            f"({direct.phase_margin:g}°) plus the PI zero's phase "
            f"({90.0 - direct.phase_margin - left:.3g}° at zero_ratio "
            f"{direct.zero_ratio:g}) leave no phase for the delay: below 90° in total",
        )
    ]


def impedance_problem_regular(config: ExperimentConfig) -> list[CrossFieldProblem]:
    """K, D, M of impedance-based adaptation make the least-squares problem of eq. (1)-(3)
    regular for every DOF at the interface period: the controller factorises it once and
    would fail at the start of the run (or return round-off) otherwise."""
    impedance = config.controller.impedance
    if not impedance.enabled:
        return []
    singular = singular_axes(
        np.array(impedance.stiffness),
        np.array(impedance.damping),
        np.array(impedance.inertia),
        impedance.horizon_cycles,
        config.interface.period,
    )
    if not singular:
        return []
    return [
        (
            "controller.impedance",
            "K, D, M make the least-squares problem of eq. (1)-(3) singular: "
            + "; ".join(singular),
        )
    ]


def tracking_period_on_plant_steps(config: ExperimentConfig) -> list[CrossFieldProblem]:
    """The object measurement period is a whole multiple (at least 1) of the plant step: a
    measurement is taken at a plant step."""
    tracking = config.tracking
    if not tracking.enabled:
        return []
    step = config.plant.step
    if _whole_multiple(tracking.period, step) and round(tracking.period / step) >= 1:
        return []
    return [
        (
            "tracking.period",
            f"must be a whole multiple of plant.step ({step} s), got {tracking.period} s",
        )
    ]


def surface_step_needs_point_contact(config: ExperimentConfig) -> list[CrossFieldProblem]:
    """A step in the surface is given only for a point contact (point_surface, form_fit): the
    height-field model moves the contact point; the full face contact has none."""
    contact = config.contact
    if contact.surface_step is None or contact.type in ("point_surface", "form_fit"):
        return []
    return [
        (
            "contact.surface_step",
            f"a step in the surface needs a point contact (point_surface or form_fit); "
            f"contact.type is {contact.type}",
        )
    ]


def desired_force_pushes(config: ExperimentConfig) -> list[CrossFieldProblem]:
    """A desired force presses the tool onto the object: its component along the surface
    normal is positive.

    A contact can only push (point_surface, full) or hold sideways (form_fit's hole wall);
    none of them pulls the tool back along the normal. A desired force without a positive
    normal component drives the tool off the surface: the contact is lost, or never held.
    The normal is the object frame's z (into the object) in the tcp frame at the goal pose,
    i.e. z turned by `contact.object.offset.rotvec`, in which the desired wrench is given.
    """
    force = np.array(config.controller.desired_wrench[:3], dtype=float)
    if config.contact.type == "none" or not force.any():
        return []
    normal = _rotated_z(np.array(config.contact.object.offset.rotvec, dtype=float))
    along = float(force @ normal)
    if along > 0.0:
        return []
    shown = ", ".join(f"{f:g}" for f in force)
    return [
        (
            "controller.desired_wrench",
            f"the desired force ({shown}) N "
            + ("pulls the tool away from" if along < 0.0 else "does not press on")
            + f" the surface: its component along the surface normal is {along:g} N (the "
            "normal: the object's z in the tcp frame at the goal pose, +z unless "
            "contact.object.offset turns it); a contact only pushes: give the force a positive "
            "component along the normal",
        )
    ]


def _rotated_z(rotvec: np.ndarray) -> np.ndarray:
    """R(rotvec) e_z, by Rodrigues' formula (no pinocchio at validation)."""
    angle = float(np.linalg.norm(rotvec))
    z = np.array([0.0, 0.0, 1.0])
    if angle == 0.0:
        return z
    k = rotvec / angle
    return np.asarray(
        z * math.cos(angle) + np.cross(k, z) * math.sin(angle) + k * k[2] * (1 - math.cos(angle))
    )


#: Every check, in the order of their messages.
CROSS_FIELD_CHECKS: tuple[Callable[[ExperimentConfig], list[CrossFieldProblem]], ...] = (
    segment_within_limit,
    latency_within_segment,
    late_packets_within_segment,
    packets_within_run,
    interface_period_on_plant_steps,
    sensor_latency_on_plant_steps,
    tare_within_task,
    approach_after_tare,
    stage_has_its_deflections,
    moves_within_task,
    direct_control_without_stage,
    direct_control_without_impedance,
    direct_tuning_leaves_phase_for_the_delay,
    impedance_problem_regular,
    tracking_period_on_plant_steps,
    surface_step_needs_point_contact,
    desired_force_pushes,
)


def cross_field_problems(config: ExperimentConfig) -> list[CrossFieldProblem]:
    """The problems of every check, in order; empty when the sections are consistent."""
    return [problem for check in CROSS_FIELD_CHECKS for problem in check(config)]
