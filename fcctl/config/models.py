"""Experiment configuration: pydantic v2 models, frozen, unknown keys forbidden.

Units are SI throughout (m, rad, N, N·m, kg, s). Axis convention (DESIGN.md §1, paper §5
footnote 5): the sensor's main axis is **x**; in the paper's set-up it points down along the
hanging tool, the pressing direction is the sensor/tcp **z** and the tilt of Fig. 10/12 is β,
the rotation about **y**. 6-vectors are (x, y, z, α, β, γ) = (translation, rotation) or
(force, torque).
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
Vec3 = tuple[Finite, Finite, Finite]
Vec6 = tuple[Finite, Finite, Finite, Finite, Finite, Finite]
PositiveVec6 = tuple[Positive, Positive, Positive, Positive, Positive, Positive]
NonNegativeVec6 = tuple[
    NonNegative, NonNegative, NonNegative, NonNegative, NonNegative, NonNegative
]
Matrix6 = tuple[Vec6, Vec6, Vec6, Vec6, Vec6, Vec6]

STAGES = ("none", "4.2", "4.3", "4.4")
Stage = Literal["none", "4.2", "4.3", "4.4"]


class Model(BaseModel):
    """Base of every config model: immutable, no unknown keys."""

    model_config = ConfigDict(frozen=True, extra="forbid")


class PoseConfig(Model):
    """A rigid transform: translation [m] and rotation vector [rad] (axis × angle, `pin.exp3`)."""

    position: Vec3 = (0.0, 0.0, 0.0)
    rotvec: Vec3 = (0.0, 0.0, 0.0)

    @field_validator("rotvec")
    @classmethod
    def _angle_below_pi(cls, value: Vec3) -> Vec3:
        if math.hypot(*value) >= math.pi:  # hypot: no overflow for absurd inputs
            raise ValueError("rotation angle |rotvec| must be below π rad")
        return value


class ServoConfig(Model):
    """Joint position servo of the robot on the interpolated command, plus RNEA feed-forward.

    `pd`: Kp = M ω², Kd = 2ζ M ω (finite static stiffness: a contact force bends the pose).
    `pid`: triple pole at ω, Kp = 3 M ω², Kd = 3 M ω, Ki = M ω³ (no static error, like the
    integrating position/velocity cascade of an industrial drive). M: joint inertia incl. the
    payload and the armature at the start pose.
    """

    type: Literal["pd", "pid"] = Field("pid", description="control law per joint")
    bandwidth: Positive = Field(12.0, description="closed-loop natural frequency per joint [Hz]")
    damping_ratio: Positive = Field(1.0, description="pd only: damping ratio per joint [-]")
    feedforward: bool = Field(True, description="RNEA feed-forward of the commanded motion")


class RobotConfig(Model):
    """The arm: a URDF, where its flange is, and how it follows commands."""

    urdf: str = Field("robots/kr210_r2700.urdf", description="URDF path (relative: to the config)")
    flange_frame: str = "flange"
    base_pose: PoseConfig = PoseConfig()
    mode: Literal["servo", "ideal"] = Field(
        "servo", description="servo: PD + feed-forward, finite bandwidth; ideal: x_a = x_d exactly"
    )
    servo: ServoConfig = ServoConfig()
    armature: tuple[NonNegative, ...] | None = Field(
        None, description="reflected motor inertia J_rotor·n² per joint [kg m²]; null: none"
    )
    ik_seed: tuple[Finite, ...] | None = Field(
        None, description="joint angles [rad] that pick the IK branch (elbow, wrist)"
    )


class ToolConfig(Model):
    """The end-effector hanging on the sensor's moving side s'. Frame: sensor s."""

    mass: Positive = Field(description="[kg]")
    center_of_mass: Vec3 = Field(description="centre of mass in the sensor frame [m]")
    inertia: Vec6 = Field(
        description="(Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the centre of mass, sensor axes [kg m²]"
    )
    tcp_offset: Vec3 = Field(description="d = ˢp_a, sensor origin to tcp, sensor frame [m]")
    tcp_rotation: Vec3 = Field(
        (0.0, 0.0, 0.0), description="ˢR_a as rotation vector [rad]; paper §4 assumes identity"
    )

    @field_validator("inertia")
    @classmethod
    def _physical_inertia(cls, value: Vec6) -> Vec6:
        ixx, iyy, izz, ixy, ixz, iyz = value
        matrix = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        eig = np.linalg.eigvalsh(matrix)
        if eig[0] <= 0.0:
            raise ValueError("inertia matrix must be positive definite")
        if eig[0] + eig[1] < eig[2] * (1.0 - 1e-9):
            raise ValueError("principal moments violate the triangle inequality (I1 + I2 ≥ I3)")
        return value


class SensorConfig(Model):
    """Compliant force-torque sensor between flange and tool.

    The stiffness is given exactly one way: per-axis values, a full 6×6 matrix, or the
    `sensor.yaml` written by `fcctl design-sensor` (key `stiffness_matrix`).
    """

    flange_to_sensor: PoseConfig = Field(
        PoseConfig(rotvec=(0.0, -1.5707963267948966, 0.0)),
        description="ᶠT_s; default turns the sensor main axis x onto the flange normal z",
    )
    stiffness_diagonal: PositiveVec6 | None = Field(
        None, description="(kx, ky, kz [N/m], kα, kβ, kγ [N m/rad]) at the sensor centre"
    )
    stiffness_matrix: Matrix6 | None = Field(None, description="6×6 stiffness, sensor frame, SI")
    design: str | None = Field(None, description="sensor.yaml from `fcctl design-sensor`")
    damping_diagonal: NonNegativeVec6 = Field(
        (0.0,) * 6, description="(N s/m ×3, N m s/rad ×3) viscous damping at the sensor centre"
    )
    range: PositiveVec6 = Field(
        (2e-3, 2e-3, 2e-3, 0.0349, 0.0349, 0.0349),
        description="measurable deflection ± per axis [m, rad]; beyond it the reading saturates",
    )
    noise_std: NonNegativeVec6 = Field((0.0,) * 6, description="white noise σ [m, rad]")
    bias: Vec6 = Field((0.0,) * 6, description="constant offset of the reading [m, rad]")
    bias_onset: NonNegative = Field(
        0.0,
        description="the offset appears at this time [s]; after the tare it is not tared "
        "away (the zero drifting with temperature, hysteresis of the springs under load)",
    )
    quantization: NonNegativeVec6 = Field((0.0,) * 6, description="resolution [m, rad]; 0 = none")
    latency: NonNegative = Field(
        0.0, description="age of a reading when the controller gets it [s]"
    )
    measured_axes: tuple[Literal["x", "y", "z", "alpha", "beta", "gamma"], ...] = Field(
        ("x", "y", "z", "alpha", "beta", "gamma"),
        description="deflection components the sensor reads; the others read as zero",
    )
    housing_mass: NonNegative = Field(
        0.0, description="mass of the flange side of the sensor, carried by the flange [kg]"
    )

    @model_validator(mode="after")
    def _one_stiffness(self) -> SensorConfig:
        given = [
            name
            for name in ("stiffness_diagonal", "stiffness_matrix", "design")
            if getattr(self, name) is not None
        ]
        if len(given) != 1:
            raise ValueError(
                "give the stiffness exactly one way: stiffness_diagonal, stiffness_matrix or "
                f"design (got {', '.join(given) if given else 'none'})"
            )
        if self.stiffness_matrix is not None:
            check_stiffness_matrix(np.array(self.stiffness_matrix))
        return self


def check_stiffness_matrix(matrix: np.ndarray) -> None:
    """Raise ValueError unless `matrix` is a symmetric positive definite 6×6 stiffness."""
    if matrix.shape != (6, 6):
        raise ValueError("stiffness matrix must be 6×6")
    if not np.allclose(matrix, matrix.T, rtol=1e-9, atol=1e-9 * float(np.abs(matrix).max())):
        raise ValueError("stiffness matrix must be symmetric")
    eig = np.linalg.eigvalsh(matrix)
    if eig[0] <= 0.0:
        axes = ("x", "y", "z", "α", "β", "γ")
        weakest = np.linalg.eigh(matrix)[1][:, 0]
        raise ValueError(
            "stiffness matrix must be positive definite; it cannot carry load along "
            f"{axes[int(np.argmax(np.abs(weakest)))]}"
        )


class FrictionConfig(Model):
    """Regularised Coulomb friction: a stick spring that slips at μ·f_n (elasto-plastic)."""

    coefficient: NonNegative = Field(0.15, description="Coulomb coefficient μ [-]")
    stick_stiffness: Positive = Field(2e6, description="tangential stiffness while sticking [N/m]")
    stick_damping: NonNegative = Field(2e3, description="tangential damping while sticking [N s/m]")


class ObjectConfig(Model):
    """The object the tool touches; it may yield (a car body on its suspension) and move."""

    offset: PoseConfig = Field(
        PoseConfig(), description="object contact frame relative to task.goal_pose (tcp frame)"
    )
    stiffness: Positive | None = Field(
        None, description="suspension stiffness along the surface normal [N/m]; null: rigid"
    )
    damping: NonNegative = Field(0.0, description="suspension damping [N s/m]")
    mass: Positive = Field(300.0, description="effective mass moving on the suspension [kg]")
    velocity: Vec3 = Field((0.0, 0.0, 0.0), description="conveyor velocity, world frame [m/s]")


class ContactConfig(Model):
    """Contact at the tool tip. Frame o: z along the surface normal, into the object."""

    type: Literal["none", "point_surface", "form_fit", "full"] = "point_surface"
    stiffness: Positive = Field(1e7, description="normal contact stiffness [N/m]")
    damping: NonNegative = Field(2e3, description="normal contact damping [N s/m]")
    friction: FrictionConfig = FrictionConfig()
    backlash: NonNegative = Field(0.5e-3, description="form_fit: radial play in the hole [m]")
    lateral_stiffness: Positive = Field(1e7, description="form_fit: wall stiffness [N/m]")
    hole_depth: Positive = Field(0.02, description="form_fit: depth over which the wall acts [m]")
    tilt_stiffness: Positive = Field(5e5, description="full: face stiffness against tilt [N m/rad]")
    tilt_damping: NonNegative = Field(200.0, description="full: [N m s/rad]")
    face_radius: Positive = Field(0.1, description="full: radius of the contact face [m]")
    object: ObjectConfig = ObjectConfig()


class InterfaceConfig(Model):
    """The slow robot interface: period T0, latency and the predictive segment (§2)."""

    period: Positive = Field(0.010, description="interface period T0 [s]")
    latency_cycles: Annotated[int, Field(ge=0)] = Field(
        1, description="cycles between the controller's send and the robot's use"
    )
    horizon_cycles: Annotated[int, Field(ge=1)] = Field(
        8, description="length of the predictive trajectory segment [T0]"
    )


class TareConfig(Model):
    """Zeroing of the tool weight in free space."""

    duration: Positive = Field(0.2, description="averaging window in free space [s]")
    gravity_model: bool = Field(
        True, description="also remove the weight change when the tool turns (mass model)"
    )


class DetectionConfig(Model):
    """Detection of point-surface contact (§4.1) and the band widths of (28)-(30)."""

    phi1: Positive = Field(
        2e-4, description="φ1 [rad]: band around φ0 treated as point-surface contact (28), (30)"
    )
    x1: Positive = Field(
        2e-5, description="x1 [m]: band of the lateral sensor deflection treated as zero (29)"
    )
    torque_sigmas: Positive = Field(
        3.0, description="condition 1: the tcp torque counts as zero below this many noise σ"
    )
    torque_floor: Positive = Field(
        0.2, description="condition 1: and below this torque at least [N m] (noise-free sensors)"
    )
    torque_filter_time_constant: NonNegative = Field(
        0.1,
        description="low-pass of the tcp torque judged by the conditions [s]: the tool's "
        "ringing after an impact is no torque of the contact",
    )
    orientation_check: bool = Field(
        True, description="condition 2 (surface orientation estimate); off: the §4.1 oscillation"
    )
    initial_std: Positive = Field(
        0.05, description="surface orientation unknown at first touch: σ of the estimate [rad]"
    )
    process_std: NonNegative = Field(
        1e-5, description="random walk of the surface orientation [rad/√s] (a yielding car body)"
    )
    measurement_std: Positive = Field(
        1e-4, description="σ of the tcp orientation as a reading of the surface's [rad]"
    )
    uncertain_std: tuple[Positive, Positive] = Field(
        (1e-3, 3e-3), description="estimate σ [rad] from 'certain' (first) to 'uncertain' (second)"
    )
    deviation: tuple[Positive, Positive] = Field(
        (1e-3, 3e-3), description="tcp vs surface orientation [rad]: from 'equal' to 'far apart'"
    )

    @model_validator(mode="after")
    def _ordered(self) -> DetectionConfig:
        for name in ("uncertain_std", "deviation"):
            low, high = getattr(self, name)
            if not low < high:
                raise ValueError(f"{name}: the first value must be below the second")
        return self


class ControllerConfig(Model):
    """The §3 controller and, from the §4 issue on, its compensation stage."""

    desired_wrench: Vec6 = Field(
        description="ftd, mtd: wrench the robot exerts on the object, tcp frame [N, N m]"
    )
    compliance_model: Literal["paper", "tcp_diagonal", "tcp_decoupled", "tcp_coupled"] = Field(
        "tcp_diagonal",
        description=(
            "paper: (5)-(6) with the sensor's own Cp, Cφ; tcp_diagonal: per-axis compliances at "
            "the tcp (lever arm included, cross-couplings not); tcp_decoupled: translational "
            "and rotational blocks at the tcp; tcp_coupled: the full 6×6 tcp compliance"
        ),
    )
    environment_compliance: NonNegativeVec6 = Field((0.0,) * 6, description="tcp frame, SI")
    robot_compliance: NonNegativeVec6 = Field((0.0,) * 6, description="tcp frame, SI")
    contact_model: Literal["full", "point_surface"] = Field(
        "full",
        description="full: (7) upper row, all 6 DOF from the sensor; point_surface: (8)-(9)",
    )
    filter_time_constant: NonNegative = Field(
        0.15, description="first-order smoothing of the desired pose [s]; 0 = none"
    )
    contact_threshold: Positive = Field(
        20.0, description="|measured force| that ends the approach and starts force control [N]"
    )
    force_ramp_time: NonNegative = Field(0.5, description="ramp of the desired wrench [s]")
    force_feedforward: bool = Field(False, description="§2.1: fd and τcd = Jᵀ fd to the robot")
    stage: Stage = Field("none", description="compensation stage: none, 4.2, 4.3, 4.4")
    detection: DetectionConfig = DetectionConfig()
    tare: TareConfig = TareConfig()

    @field_validator("stage", mode="before")
    @classmethod
    def _stage_as_text(cls, value: object) -> object:
        # `stage: 4.2` in YAML is a float; the stage is named after the paper's section.
        if isinstance(value, float | int) and not isinstance(value, bool):
            return f"{value:g}"
        return value


class MoveConfig(Model):
    """A programmed free-space motion of the reference, minimum-jerk profile."""

    start: NonNegative = Field(description="[s]")
    duration: Positive = Field(description="[s]")
    displacement: Vec6 = Field(description="(translation [m], rotation vector [rad]), tcp frame")


class ApproachConfig(Model):
    """The programmed approach to the goal pose along the tcp z axis.

    Contact detection is armed from the start of the approach; free-space moves before it
    cannot trip it with the tool's inertial forces.
    """

    start: NonNegative | None = Field(
        None, description="start of the approach [s]; null: right after the tare"
    )
    distance: NonNegative = Field(0.004, description="start this far before the goal [m]")
    speed: Positive = Field(0.02, description="approach speed [m/s]")
    overtravel: NonNegative = Field(
        0.005, description="the programmed path goes this far past the goal if no contact [m]"
    )


class TaskConfig(Model):
    """What the robot does: tare in free space, approach, contact, hold."""

    duration: Positive = Field(12.0, description="[s]")
    goal_pose: PoseConfig = Field(description="programmed tcp pose at contact, world frame")
    approach: ApproachConfig = ApproachConfig()
    moves: tuple[MoveConfig, ...] = Field((), description="extra free-space motions")


class PlantConfig(Model):
    """Integration of the ground-truth physics."""

    step: Positive = Field(0.001, description="plant and servo step [s]")
    substeps: Annotated[int, Field(ge=1, le=64)] = Field(
        1, description="integration sub-steps per plant step"
    )
    gravity: Vec3 = Field((0.0, 0.0, -9.81), description="world frame [m/s²]")
    max_deflection_factor: Positive = Field(
        10.0, description="a deflection beyond this × sensor range counts as divergence"
    )


class LoggingConfig(Model):
    """What goes into the MCAP logs."""

    plant_decimation: Annotated[int, Field(ge=1)] = Field(
        1, description="keep every n-th plant-rate sample of /fcctl/tcp_pose, /joint_states, ..."
    )


class ExperimentConfig(Model):
    """One simulated experiment."""

    name: str = "experiment"
    description: str = ""
    seed: Annotated[int, Field(ge=0)] = 0
    robot: RobotConfig = RobotConfig()
    tool: ToolConfig
    sensor: SensorConfig
    contact: ContactConfig = ContactConfig()
    interface: InterfaceConfig = InterfaceConfig()
    controller: ControllerConfig
    task: TaskConfig
    plant: PlantConfig = PlantConfig()
    logging: LoggingConfig = LoggingConfig()


def cross_field_problems(config: ExperimentConfig) -> list[tuple[str, str]]:
    """Checks that span sections, as (dotted path, message); empty when consistent."""
    problems: list[tuple[str, str]] = []
    interface = config.interface
    if interface.latency_cycles >= interface.horizon_cycles:
        problems.append(
            (
                "interface.latency_cycles",
                f"({interface.latency_cycles}) must be shorter than the segment, horizon_cycles "
                f"({interface.horizon_cycles}): the robot would run out of trajectory",
            )
        )
    ratio = config.interface.period / config.plant.step
    if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
        problems.append(
            (
                "interface.period",
                f"must be a whole multiple of plant.step ({config.plant.step} s), "
                f"got {config.interface.period} s",
            )
        )
    latency = config.sensor.latency / config.plant.step
    if abs(latency - round(latency)) > 1e-6:
        problems.append(("sensor.latency", "must be a whole multiple of plant.step"))
    if config.controller.tare.duration >= config.task.duration:
        problems.append(("controller.tare.duration", "must be shorter than task.duration"))
    start = config.task.approach.start
    if start is not None and start < config.controller.tare.duration:
        problems.append(("task.approach.start", "must not be before the end of the tare"))
    missing = [
        a for a in ("x", "y", "z", "alpha", "beta", "gamma") if a not in config.sensor.measured_axes
    ]
    stage = config.controller.stage
    if stage != "none" and missing:
        needs = {
            "4.2": "the rotational deflection for (28) and the translational one for φ0",
            "4.3": "the lateral deflection for (29) and the full deflection for detecting contact",
            "4.4": "the rotational deflection for (30) and the translational one for φ0",
        }[stage]
        problems.append(
            (
                "controller.stage",
                f"stage {stage} needs {needs}, but the sensor does not measure "
                f"{', '.join(missing)} (sensor.measured_axes)",
            )
        )
    for i, move in enumerate(config.task.moves):
        if move.start + move.duration > config.task.duration:
            problems.append((f"task.moves.{i}", "ends after task.duration"))
    return problems
