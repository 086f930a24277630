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


class ConveyorConfig(Model):
    """A conveyor carrying the object (a car body, §2): constant speed or stop-and-go.

    The speed follows a minimum-jerk profile up and down (no jerk into the car body), so the
    position is smooth: ramp up, cruise, ramp down, stand still, and again (stop_and_go); or
    ramp up once and keep going (constant).
    """

    velocity: Vec3 = Field(description="velocity while running at full speed, world frame [m/s]")
    profile: Literal["constant", "stop_and_go"] = Field(
        "constant", description="constant: keeps going once started; stop_and_go: runs and stops"
    )
    start: NonNegative = Field(0.0, description="the conveyor starts moving at this time [s]")
    ramp_duration: NonNegative = Field(
        0.2, description="speed-up and slow-down, each (minimum-jerk speed profile) [s]"
    )
    run_duration: Positive = Field(
        1.0, description="stop_and_go: moving time per cycle, ramps included [s]"
    )
    stop_duration: Positive = Field(0.5, description="stop_and_go: standing time per cycle [s]")

    @model_validator(mode="after")
    def _ramps_fit(self) -> ConveyorConfig:
        if self.profile == "stop_and_go" and 2.0 * self.ramp_duration > self.run_duration:
            raise ValueError(
                f"run_duration ({self.run_duration} s) must hold both ramps "
                f"(2 × ramp_duration = {2.0 * self.ramp_duration} s)"
            )
        return self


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
    conveyor: ConveyorConfig | None = Field(
        None, description="a conveyor with a speed profile (instead of the constant `velocity`)"
    )

    @model_validator(mode="after")
    def _one_motion(self) -> ObjectConfig:
        if self.conveyor is not None and any(v != 0.0 for v in self.velocity):
            raise ValueError(
                "give the motion one way: velocity (constant from t = 0) or conveyor, not both"
            )
        return self

    @property
    def moves(self) -> bool:
        """True if the object moves with a conveyor."""
        return self.conveyor is not None or any(v != 0.0 for v in self.velocity)


class SurfaceStepConfig(Model):
    """A step in the surface height along one tangential axis of the object frame (contour
    following, §2.2).

    The surface rises toward the tool by `height` over `width`, with a smooth (C¹, cubic)
    edge that starts at `position`. Height field model: the penetration is measured along the
    object normal z and the slope h'(u) turns the normal force into a tangential push
    −f_n·h'; valid for small slopes (checked: at most 0.5).
    """

    height: Finite = Field(description="rise toward the tool [m]; negative: the surface falls")
    position: Finite = Field(description="start of the edge along `axis`, object frame [m]")
    width: Positive = Field(0.005, description="length of the edge along `axis` [m]")
    axis: Literal["x", "y"] = Field("y", description="tangential object axis the step runs along")

    @model_validator(mode="after")
    def _small_slope(self) -> SurfaceStepConfig:
        slope = 1.5 * abs(self.height) / self.width  # steepest point of the cubic edge
        if slope > 0.5:
            raise ValueError(
                f"the edge is too steep for the height-field contact model: largest slope "
                f"1.5 |height| / width = {slope:.3g} (at most 0.5; make width longer)"
            )
        return self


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
    surface_step: SurfaceStepConfig | None = Field(
        None, description="point_surface, form_fit: a step in the surface (contour following)"
    )


Probability = Annotated[float, Field(ge=0.0, lt=1.0, allow_inf_nan=False)]
PacketIndices = tuple[Annotated[int, Field(ge=0)], ...]


class PacketConfig(Model):
    """Lost and late packets on the interface (§2); drawn from the run's seeded generator.

    Packet k is the segment the controller sends at t = k·T0. A lost packet never arrives; a
    late one arrives `late_cycles` after its due time (and is dropped if a newer segment has
    arrived by then). Either way the robot keeps executing the segment it has: its knots go
    on into the future, so the command continues without a jump. Random losses are
    independent, or come in bursts (a two-state Gilbert model: a loss is followed by another
    with probability 1 − 1/burst_length) with the same long-run share `loss_probability`.
    """

    loss_probability: Probability = Field(0.0, description="long-run share of lost packets")
    burst_length: Annotated[float, Field(ge=1.0, allow_inf_nan=False)] | None = Field(
        None,
        description="mean number of consecutive lost packets; null: independent losses "
        "(mean burst 1/(1 − loss_probability))",
    )
    late_probability: Probability = Field(
        0.0, description="share of the packets not lost that arrive late"
    )
    late_cycles: Annotated[int, Field(ge=1)] = Field(
        1, description="a late packet arrives this many cycles after its due time"
    )
    lost: PacketIndices = Field((), description="fixed pattern: packets (cycle indices) lost")
    late: PacketIndices = Field((), description="fixed pattern: packets (cycle indices) late")

    @model_validator(mode="after")
    def _consistent(self) -> PacketConfig:
        p, burst = self.loss_probability, self.burst_length
        if burst is not None and p > 0.0 and burst < p / (1.0 - p):
            raise ValueError(
                f"loss_probability {p} needs bursts of mean length at least p / (1 − p) = "
                f"{p / (1.0 - p):.3g} packets (burst_length is {burst})"
            )
        both = sorted(set(self.lost) & set(self.late))
        if both:
            raise ValueError(f"packets {both} are listed both as lost and as late")
        return self

    @property
    def active(self) -> bool:
        """True if any packet can be lost or late."""
        return bool(self.loss_probability or self.late_probability or self.lost or self.late)


class InterfaceConfig(Model):
    """The slow robot interface: period T0, latency and the predictive segment (§2)."""

    period: Positive = Field(0.010, description="interface period T0 [s]")
    latency_cycles: Annotated[int, Field(ge=0)] = Field(
        1, description="cycles between the controller's send and the robot's use"
    )
    horizon_cycles: Annotated[int, Field(ge=1)] = Field(
        8, description="length of the predictive trajectory segment [T0]"
    )
    horizon_time_constants: Positive | None = Field(
        None,
        description="segment length in servo time constants τ = 1/(2π robot.servo.bandwidth) "
        "instead; rounded up to whole cycles, it sets horizon_cycles",
    )
    packets: PacketConfig = PacketConfig()


class TrackingConfig(Model):
    """Vision or distance measurement of the object position (§2): a moving car body.

    A measurement of the object's displacement (world frame) is taken every `period` and
    reaches the controller `delay` later. The controller filters the measurements (an α-β
    tracker: position and velocity, no lag at constant velocity) and moves the reference with
    the estimate; with `controller.extrapolation: deviation` it carries the estimate forward
    over the measurement's age and over the segment with the estimated velocity.
    """

    enabled: bool = Field(False, description="the reference follows the measured object")
    period: Positive = Field(0.02, description="a new measurement this often [s]")
    delay: NonNegative = Field(0.0, description="age of a measurement when it arrives [s]")
    noise_std: NonNegative = Field(0.0, description="white noise σ per axis [m]")
    filter_time_constant: Positive = Field(
        0.1,
        description="α-β tracker: α = 1 − exp(−period/τ), β = α²/(2 − α) (Benedict-Bordner) "
        "[s]; the reference moves by α times each surprise, so a heavy tool is not jerked",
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


TcpAxis = Literal["x", "y", "z"]


class DirectConfig(Model):
    """Direct sensor control (the §2 baseline): motion increments from the force error.

    Every T0, on each force-controlled tcp axis: e = f_d − f (measured, tared),
    x_cmd(k+1) = x_cmd(k) + kp e(k) + ki Σe, sent as a target one period after it arrives
    (no prediction); the other axes hold the reference. Gains not given are tuned
    (fcctl.control.direct): with k the stiffness from command to force along the axis and τ
    the loop's delay (interface and servo), the crossover ω_c leaves `phase_margin` after the
    integrator (90°), the PI zero at `zero_ratio` ω_c and the delay ω_c τ, and stays below
    `resonance_fraction` of the tool's lowest natural frequency; then
    kp = ω_c T0 / (k √(1 + zero_ratio²)) and ki = kp zero_ratio ω_c T0.
    """

    axes: Annotated[tuple[TcpAxis, ...], Field(min_length=1)] = Field(
        ("z",), description="force-controlled translational tcp axes (the others hold x_r)"
    )
    execution: Literal["hold", "increment"] = Field(
        "hold",
        description="how the robot runs each target: hold: a single knot it reaches at rest "
        "(no prediction); increment: the motion increment as a velocity over the period (a "
        "second knot one more increment on: what a motion-increment interface does)",
    )
    kp: Positive | None = Field(None, description="increment per force error [m/N]; null: tuned")
    ki: NonNegative | None = Field(
        None, description="increment per summed force error [m/N]; null: tuned"
    )
    contact_stiffness: Positive | None = Field(
        None,
        description="stiffness from commanded position to force the gains are tuned for, "
        "sensor + tool + environment [N/m]; null: 1/C of the assumed compliance (rigid object)",
    )
    crossover: Positive | None = Field(
        None, description="tuning: crossover ω_c [rad/s]; null: from the phase margin"
    )
    phase_margin: Annotated[float, Field(gt=0.0, lt=90.0)] = Field(
        45.0, description="tuning: phase margin at the crossover [deg]"
    )
    zero_ratio: Annotated[float, Field(ge=0.0, le=1.0)] = Field(
        0.25, description="tuning: PI zero at this fraction of the crossover [-]"
    )
    resonance_fraction: Annotated[float, Field(gt=0.0, le=1.0)] = Field(
        0.125,
        description="tuning: the crossover stays below this fraction of the tool's lowest "
        "natural frequency on the sensor [-]",
    )

    @field_validator("axes")
    @classmethod
    def _distinct(cls, value: tuple[str, ...]) -> tuple[str, ...]:
        if len(set(value)) != len(value):
            raise ValueError("an axis is listed twice")
        return value


class ImpedanceConfig(Model):
    """Impedance-based adaptation of the desired pose and force (§2.2), per DOF.

    Each cycle, over the future ʳx_d(k..k+n) (ʳx_d(k−1) fixed, ʳx_d(k+n+1) = ʳx_d(k+n)):
    minimise Σ_i ‖K ʳx_d(k+i) − ʳx_e(k+i)‖² + ‖D/(2T0) (ʳx_d(k+i+1) − ʳx_d(k+i−1))‖²
    + ‖M/T0² (ʳx_d(k+i+1) − 2 ʳx_d(k+i) + ʳx_d(k+i−1))‖², eq. (1)-(3), for i = 0..n.
    ʳx_e is the modification of explicit force control (the §3 controller's desired pose
    relative to the reference, its own prediction for the future); ʳx_d is commanded, and
    f_d,j = f_nominal,j + (ʳx_d,j − ʳx_e,j) / C_jj with the assumed compliance C at the tcp.
    K = 1, D = M = 0 is explicit force control; K = 1 in the static case leaves f_d unbiased.
    Order (x, y, z, α, β, γ), reference frame.
    """

    enabled: bool = Field(False, description="adapt x_d and f_d by eq. (1)-(3)")
    stiffness: NonNegativeVec6 = Field((1.0,) * 6, description="K per DOF [-] (1: unbiased)")
    damping: NonNegativeVec6 = Field((0.0,) * 6, description="D per DOF [s]")
    inertia: NonNegativeVec6 = Field((0.0,) * 6, description="M per DOF [s²]")
    horizon_cycles: Annotated[int, Field(ge=1, le=2000)] = Field(
        50, description="n_imp: equations i = 0..n_imp, i.e. n_imp + 1 future values [T0]"
    )


class ControllerConfig(Model):
    """The §3 controller and, from the §4 issue on, its compensation stage."""

    type: Literal["predictive", "direct"] = Field(
        "predictive",
        description="predictive: desired pose and predictive segment (§2, §3); direct: force "
        "error to motion increments every T0 (the baseline §2 argues against)",
    )
    direct: DirectConfig = DirectConfig()
    extrapolation: Literal["deviation", "none"] = Field(
        "deviation",
        description="moving reference (tracking, moves in contact): deviation: the segment "
        "extrapolates the reference and the deviation x_d − x_r (§2); none: it holds x_d",
    )
    impedance: ImpedanceConfig = ImpedanceConfig()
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
    sensed_axes: tuple[Literal["x", "y", "z", "alpha", "beta", "gamma"], ...] = Field(
        ("x", "y", "z", "alpha", "beta", "gamma"),
        description="(7) lower row: tcp-frame components taken from the sensor; the others "
        "from the programmed reference pose T_r",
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

    step: Positive = Field(
        0.001, description="plant step = the robot's servo (and interpolation) period [s]"
    )
    substeps: Annotated[int, Field(ge=1, le=64)] = Field(
        1, description="integration sub-steps per plant step"
    )
    gravity: Vec3 = Field((0.0, 0.0, -9.81), description="world frame [m/s²]")
    max_deflection_factor: Positive = Field(
        10.0, description="a deflection beyond this × sensor range counts as divergence"
    )
    engine: Literal["compiled", "python"] = Field(
        "compiled",
        description="the same numerics in two implementations: compiled (fcctl._sim: the "
        "plant, the robot's kinematics and interpolation, the §4.1 detection) or python (the "
        "readable reference, about 4× slower)",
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
    tracking: TrackingConfig = TrackingConfig()
    controller: ControllerConfig
    task: TaskConfig
    plant: PlantConfig = PlantConfig()
    logging: LoggingConfig = LoggingConfig()


def servo_time_constant(config: ExperimentConfig) -> float:
    """The robot's servo time constant τ = 1/(2π bandwidth) [s] (§2: "robot time constants")."""
    return 1.0 / (2.0 * math.pi * config.robot.servo.bandwidth)


def horizon_from_time_constants(config: ExperimentConfig) -> int | None:
    """Segment length [cycles] for `interface.horizon_time_constants`, rounded up; None if
    the horizon is given in cycles."""
    interface = config.interface
    if interface.horizon_time_constants is None:
        return None
    cycles = interface.horizon_time_constants * servo_time_constant(config) / interface.period
    return max(1, math.ceil(cycles - 1e-9))


def resolve_derived(config: ExperimentConfig) -> ExperimentConfig:
    """The config with derived values written in: horizon_cycles from horizon_time_constants.

    Loading the result again derives the same values, so the resolved config round-trips.
    """
    cycles = horizon_from_time_constants(config)
    if cycles is None or cycles == config.interface.horizon_cycles:
        return config
    interface = config.interface.model_copy(update={"horizon_cycles": cycles})
    return config.model_copy(update={"interface": interface})


def interface_cycles(config: ExperimentConfig) -> int:
    """Number of interface cycles of the run (the last one may be shorter)."""
    steps = round(config.task.duration / config.plant.step)
    ratio = max(1, round(config.interface.period / config.plant.step))
    return -(-steps // ratio)


def cross_field_problems(config: ExperimentConfig) -> list[tuple[str, str]]:
    """Checks that span sections, as (dotted path, message); empty when consistent."""
    problems: list[tuple[str, str]] = []
    interface = config.interface
    ctrl = config.controller
    horizon = interface.horizon_cycles
    derived = horizon_from_time_constants(config)
    if derived is not None:
        horizon = derived
        segment = (
            f"the segment, horizon_time_constants ({interface.horizon_time_constants:g} τ with "
            f"τ = {1e3 * servo_time_constant(config):.3g} ms: {derived} cycle(s) of "
            f"{1e3 * interface.period:g} ms)"
        )
    else:
        segment = f"the segment, horizon_cycles ({horizon})"
    if ctrl.type == "predictive" and interface.latency_cycles >= horizon:
        problems.append(
            (
                "interface.latency_cycles",
                f"({interface.latency_cycles}) must be shorter than {segment}: the robot "
                "would run out of trajectory",
            )
        )
    packets = interface.packets
    if (
        ctrl.type == "predictive"
        and (packets.late_probability or packets.late)
        and interface.latency_cycles + packets.late_cycles >= horizon
    ):
        problems.append(
            (
                "interface.packets.late_cycles",
                f"({packets.late_cycles}) with latency_cycles ({interface.latency_cycles}) must "
                f"be shorter than {segment}: a late packet would arrive after its own "
                "segment has ended",
            )
        )
    cycles = interface_cycles(config)
    for name in ("lost", "late"):
        beyond = [k for k in getattr(packets, name) if k >= cycles]
        if beyond:
            problems.append(
                (
                    f"interface.packets.{name}",
                    f"packets {beyond} are beyond the run's last cycle ({cycles - 1}; "
                    f"{cycles} cycles of {1e3 * interface.period:g} ms in task.duration)",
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
    problems += _section2_problems(config)
    return problems


def _section2_problems(config: ExperimentConfig) -> list[tuple[str, str]]:
    """Cross-section checks of the §2 features: direct control, impedance, tracking, surface."""
    problems: list[tuple[str, str]] = []
    ctrl = config.controller
    if ctrl.type == "direct":
        if ctrl.stage != "none":
            problems.append(
                (
                    "controller.stage",
                    f"stage {ctrl.stage} revises a desired pose (§4); the direct controller "
                    "computes none (controller.type: direct needs stage none)",
                )
            )
        if ctrl.impedance.enabled:
            problems.append(
                (
                    "controller.impedance.enabled",
                    "§2.2 adapts the desired pose of the predictive controller; the direct "
                    "controller computes none (controller.type: direct)",
                )
            )
        direct = ctrl.direct
        left = 90.0 - math.degrees(math.atan(direct.zero_ratio)) - direct.phase_margin
        if (direct.kp is None or direct.ki is None) and left <= 0.0:
            problems.append(
                (
                    "controller.direct.phase_margin",
                    f"({direct.phase_margin:g}°) plus the PI zero's phase "
                    f"({90.0 - direct.phase_margin - left:.3g}° at zero_ratio "
                    f"{direct.zero_ratio:g}) leave no phase for the delay: below 90° in total",
                )
            )
    impedance = ctrl.impedance
    if impedance.enabled:
        from fcctl.control.impedance import singular_axes

        singular = singular_axes(
            np.array(impedance.stiffness),
            np.array(impedance.damping),
            np.array(impedance.inertia),
            impedance.horizon_cycles,
            config.interface.period,
        )
        if singular:
            problems.append(
                (
                    "controller.impedance",
                    "K, D, M make the least-squares problem of eq. (1)-(3) singular: "
                    + "; ".join(singular),
                )
            )
    tracking = config.tracking
    if tracking.enabled:
        ratio = tracking.period / config.plant.step
        if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            problems.append(
                (
                    "tracking.period",
                    f"must be a whole multiple of plant.step ({config.plant.step} s), got "
                    f"{tracking.period} s",
                )
            )
    step = config.contact.surface_step
    if step is not None and config.contact.type not in ("point_surface", "form_fit"):
        problems.append(
            (
                "contact.surface_step",
                f"a step in the surface needs a point contact (point_surface or form_fit); "
                f"contact.type is {config.contact.type}",
            )
        )
    return problems
