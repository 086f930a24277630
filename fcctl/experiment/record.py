"""What one stage of a run produces: named arrays, recorded into preallocated buffers.

The log writer (`fcctl.logs`) and the plots consume a `StageRecord`; nothing else is shared
between the simulation and its outputs. Poses are (x, y, z, qx, qy, qz, qw) in the world
frame unless the name says otherwise; wrenches are (fx, fy, fz, mx, my, mz).

Controller-rate arrays have `n_c` rows (one per interface cycle T0), plant-rate arrays `n_p`
rows (one per plant step, state at the beginning of the step).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

#: Values of `StageRecord.status`.
COMPLETE, FAILED, INTERRUPTED = "complete", "failed", "interrupted"

#: Controller phases logged in `StageRecord.phase`: tare in free space, programmed free-space
#: motion, approach with contact detection armed, force control in contact.
PHASE_TARE, PHASE_FREE, PHASE_APPROACH, PHASE_CONTACT = 0, 1, 2, 3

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

    @classmethod
    def allocate(cls, stage: str, joint_names: tuple[str, ...], n_c: int, n_p: int) -> StageRecord:
        """Preallocated buffers, filled in place by the run loop."""
        n_j = len(joint_names)
        return cls(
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
    }
)
