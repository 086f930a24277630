"""What one stage of a run produces: named arrays, recorded into preallocated buffers.

The log writer (`fcctl.logs`) and the plots consume a `StageRecord`; nothing else is shared
between the simulation and its outputs. Poses are (x, y, z, qx, qy, qz, qw) in the world
frame unless the name says otherwise; wrenches are (fx, fy, fz, mx, my, mz).

Controller-rate arrays have `n_c` rows (one per interface cycle T0), plant-rate arrays `n_p`
rows (one per plant step, state at the beginning of the step).

The §2 groups (`OPTIONAL_GROUPS`: interface, object, tracking, impedance, feedforward) are
recorded only when their feature is configured (`record_groups`); otherwise their arrays have
no rows, and the log has no topic for them.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

#: Values of `StageRecord.status`.
COMPLETE, FAILED, INTERRUPTED = "complete", "failed", "interrupted"

#: Order of the transforms in `StageRecord.tf` (parent, child).
TF_CHAIN = (("world", "base"), ("base", "flange"), ("flange", "sensor"), ("sensor", "tcp"))


@dataclass
class StageRecord:
    """Arrays of one simulated stage.

    Attributes (controller rate, n_c rows):
        controller_time: interface instants [s].
        reference_pose: programmed tcp pose x_r.
        desired_pose: commanded tcp pose x_d after compensation.
        actual_pose: x_a, forward kinematics of the nominal tcp from the measured joints.
        measured_deflection: the controller's reading of ˢT_s' as (x, y, z, qx, qy, qz, qw),
            sensor frame.
        saturated: (n_c, 6) bool, reading beyond the sensor range per axis (x..γ).
        measured_wrench_tcp: wrench exerted by the robot, from the tared reading, tcp frame.
        desired_wrench_tcp: ftd, mtd after the ramp, tcp frame.
        phase: uint8, PHASE_* constants.
        contact_detected: bool, point-surface contact detected (§4.1; False before issue 3).
        delta: factor δ of §4.1 in [0, 1].
        phi0: (n_c, 3) expected rotational displacement at the tcp φ0 [rad], tcp frame.
        measured_rotation_tcp: (n_c, 3) measured rotational displacement ᵃφ_a' [rad], tcp frame.
        condition_torque: §4.1 condition 1 in [0, 1]: no torque at the tcp (against the noise)
            and ᵃφ_a' near φ0.
        condition_orientation: §4.1 condition 2 in [0, 1]: the surface orientation estimate is
            uncertain or far from the tcp orientation.
        object_rotation: (n_c, 3) Kalman estimate of the object (surface) orientation relative
            to the reference pose, reference frame [rad].
        object_rotation_std: its standard deviation (root of the largest variance) [rad].
        tf: (n_c, 4, 7) transforms of TF_CHAIN, each parent→child as pose of child in parent.

    Attributes (plant rate, n_p rows):
        plant_time: [s].
        tcp_pose: real tcp a' (ground truth).
        contact_wrench_tcp: true contact wrench on the tool at the tcp, tcp frame.
        deflection: true sensor deflection (x, y, z, α, β, γ) [m, rad], sensor frame.
        joint_position, joint_velocity, joint_effort: (n_p, n_joints) [rad, rad/s, N m].

    Optional groups (no rows unless recorded; see `OPTIONAL_GROUPS`):
        interface (controller rate): packet_status, uint8 PACKET_* of the segment sent in
            the cycle (0 on time, 1 lost, 2 late); segment_age, now minus the time the
            segment the robot executes was computed [s] (−1: none yet); starved, bool, the
            robot ran past the end of its segment and holds its last knot.
        object (plant rate): object_pose, the object's contact frame (ground truth).
        tracking (controller rate): object_measured, the newest object measurement the
            controller has, displacement since t = 0, world [m]; object_measurement_age [s];
            object_estimate and object_velocity_estimate, the controller's estimate of the
            displacement now [m] and of its velocity [m/s], world.
        impedance (controller rate): explicit_modification ʳx_e and impedance_modification
            ʳx_d (§2.2), reference frame (x, y, z [m], α, β, γ [rad]); nominal_wrench_tcp,
            the desired wrench before the adaptation (desired_wrench_tcp is after it).
        feedforward (controller rate): feedforward_wrench, fd of the segment the robot
            executes, world-aligned at the tcp [N, N m]; feedforward_torque, τcd = Jᵀ fd per
            joint [N m] (§2.1).
    """

    stage: str
    joint_names: tuple[str, ...]
    status: str = COMPLETE
    message: str = ""
    controller_time: np.ndarray = field(default_factory=lambda: np.zeros(0))
    reference_pose: np.ndarray = field(default_factory=lambda: np.zeros((0, 7)))
    desired_pose: np.ndarray = field(default_factory=lambda: np.zeros((0, 7)))
    actual_pose: np.ndarray = field(default_factory=lambda: np.zeros((0, 7)))
    measured_deflection: np.ndarray = field(default_factory=lambda: np.zeros((0, 7)))
    saturated: np.ndarray = field(default_factory=lambda: np.zeros((0, 6), dtype=bool))
    measured_wrench_tcp: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    desired_wrench_tcp: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    phase: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.uint8))
    contact_detected: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    delta: np.ndarray = field(default_factory=lambda: np.zeros(0))
    phi0: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    measured_rotation_tcp: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    condition_torque: np.ndarray = field(default_factory=lambda: np.zeros(0))
    condition_orientation: np.ndarray = field(default_factory=lambda: np.zeros(0))
    object_rotation: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    object_rotation_std: np.ndarray = field(default_factory=lambda: np.zeros(0))
    tf: np.ndarray = field(default_factory=lambda: np.zeros((0, 4, 7)))
    plant_time: np.ndarray = field(default_factory=lambda: np.zeros(0))
    tcp_pose: np.ndarray = field(default_factory=lambda: np.zeros((0, 7)))
    contact_wrench_tcp: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    deflection: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    joint_position: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    joint_velocity: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    joint_effort: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    packet_status: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.uint8))
    segment_age: np.ndarray = field(default_factory=lambda: np.zeros(0))
    starved: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    object_pose: np.ndarray = field(default_factory=lambda: np.zeros((0, 7)))
    object_measured: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    object_measurement_age: np.ndarray = field(default_factory=lambda: np.zeros(0))
    object_estimate: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    object_velocity_estimate: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    explicit_modification: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    impedance_modification: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    nominal_wrench_tcp: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    feedforward_wrench: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    feedforward_torque: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))

    @classmethod
    def allocate(
        cls,
        stage: str,
        joint_names: tuple[str, ...],
        n_c: int,
        n_p: int,
        groups: frozenset[str] = frozenset(),
    ) -> StageRecord:
        """Preallocated buffers, filled in place by the run loop; the optional `groups`
        (names of `OPTIONAL_GROUPS`) with rows, the others empty."""
        n_j = len(joint_names)
        unknown = set(groups) - set(OPTIONAL_GROUPS)
        if unknown:
            raise ValueError(f"unknown record groups {sorted(unknown)}")
        record = cls(
            stage=stage,
            joint_names=joint_names,
            controller_time=np.zeros(n_c),
            reference_pose=np.zeros((n_c, 7)),
            desired_pose=np.zeros((n_c, 7)),
            actual_pose=np.zeros((n_c, 7)),
            measured_deflection=np.zeros((n_c, 7)),
            saturated=np.zeros((n_c, 6), dtype=bool),
            measured_wrench_tcp=np.zeros((n_c, 6)),
            desired_wrench_tcp=np.zeros((n_c, 6)),
            phase=np.zeros(n_c, dtype=np.uint8),
            contact_detected=np.zeros(n_c, dtype=bool),
            delta=np.zeros(n_c),
            phi0=np.zeros((n_c, 3)),
            measured_rotation_tcp=np.zeros((n_c, 3)),
            condition_torque=np.zeros(n_c),
            condition_orientation=np.zeros(n_c),
            object_rotation=np.zeros((n_c, 3)),
            object_rotation_std=np.zeros(n_c),
            tf=np.zeros((n_c, 4, 7)),
            plant_time=np.zeros(n_p),
            tcp_pose=np.zeros((n_p, 7)),
            contact_wrench_tcp=np.zeros((n_p, 6)),
            deflection=np.zeros((n_p, 6)),
            joint_position=np.zeros((n_p, n_j)),
            joint_velocity=np.zeros((n_p, n_j)),
            joint_effort=np.zeros((n_p, n_j)),
        )
        for group in groups:
            for name in OPTIONAL_GROUPS[group]:
                default = getattr(record, name)
                rows = n_p if name in PLANT_RATE else n_c
                trailing = (n_j,) if name == "feedforward_torque" else default.shape[1:]
                setattr(record, name, np.zeros((rows, *trailing), dtype=default.dtype))
        return record

    def has(self, group: str) -> bool:
        """True if the optional group was recorded (its arrays have rows)."""
        name = OPTIONAL_GROUPS[group][0]
        return len(getattr(self, name)) > 0

    def truncated(self, n_c: int, n_p: int) -> StageRecord:
        """The first n_c controller and n_p plant samples (a run that stopped early)."""
        values = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray):
                n = n_p if f.name in PLANT_RATE else n_c
                value = value[:n]
            values[f.name] = value
        return StageRecord(**values)


#: Names of the plant-rate arrays; every other array is controller rate.
PLANT_RATE = frozenset(
    {
        "plant_time",
        "tcp_pose",
        "contact_wrench_tcp",
        "deflection",
        "joint_position",
        "joint_velocity",
        "joint_effort",
        "object_pose",
    }
)

#: The §2 arrays, by the feature that records them (`StageRecord.allocate(groups=...)`).
OPTIONAL_GROUPS: dict[str, tuple[str, ...]] = {
    "interface": ("packet_status", "segment_age", "starved"),
    "object": ("object_pose",),
    "tracking": (
        "object_measured",
        "object_measurement_age",
        "object_estimate",
        "object_velocity_estimate",
    ),
    "impedance": ("explicit_modification", "impedance_modification", "nominal_wrench_tcp"),
    "feedforward": ("feedforward_wrench", "feedforward_torque"),
}
