"""Ground-truth plant: arm + compliant sensor + heavy tool + contact, one Pinocchio model.

The tool is a rigid body on a free-flyer joint whose configuration *is* the sensor deflection
ˢT_s' (child of the flange joint, placed at ᶠT_s). The sensor is the potential
V = ½ δᵀ K δ with δ = (p, log₃ R) of ˢT_s', plus viscous damping D on δ̇; its generalised
force on the free-flyer (local velocity ν) is τ = −J_δᵀ (K δ + D J_δ ν) with
J_δ = diag(R, Jlog₃(R)). The reaction on the flange comes out of the multibody dynamics
(`pin.aba` on the whole tree), so the arm feels the tool's weight and oscillation.

Integration is semi-implicit (symplectic) Euler at `plant.step / plant.substeps`, in the
compiled engine (`fcctl/csrc/plant.cpp`, Pinocchio's C++ algorithms, one call per interface
period) or in `PythonEngine`, its reference in Python; tests/plant/test_engines.py holds them
together.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import pinocchio as pin

from fcctl.compiled import engine_in_use, kernels, model_joints
from fcctl.config.models import ExperimentConfig
from fcctl.config.sensor import given_stiffness
from fcctl.errors import SimulationError
from fcctl.linalg import solve
from fcctl.model.arm import MountGeometry
from fcctl.plant.contact import Contact, ObjectState

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def sensor_stiffness(config: ExperimentConfig) -> np.ndarray:
    """6×6 stiffness at the sensor centre, sensor frame, SI (resolved config)."""
    sensor = config.sensor
    stiffness = given_stiffness(sensor.stiffness_matrix, sensor.stiffness_diagonal)
    if stiffness is None:
        raise ValueError("sensor.design must be resolved before building the plant")
    return stiffness


@dataclass(frozen=True)
class PlantIds:
    """Indices into the plant model."""

    n_arm: int
    flange_joint: int
    ff_joint: int
    tcp_frame: int  # real tcp a' on the tool
    sensor_frame: int  # sensor s on the flange side
    nominal_tcp_frame: int  # nominal tcp a on the flange side


def build_plant_model(
    arm: pin.Model, flange_id: int, mount: MountGeometry, gravity: np.ndarray
) -> tuple[pin.Model, PlantIds]:
    """Arm + sensor housing + free-flyer tool, with frames for the sensor and both tcps."""
    model = pin.Model(arm)
    flange = model.frames[flange_id]
    j_flange = flange.parentJoint
    T_j_s = flange.placement * mount.T_f_s
    if mount.housing_mass > 0.0:
        housing = pin.Inertia.FromCylinder(mount.housing_mass, 0.15, 0.06)
        model.appendBodyToJoint(j_flange, housing, T_j_s)
    ff = model.addJoint(j_flange, pin.JointModelFreeFlyer(), T_j_s, "sensor_deflection")
    model.appendBodyToJoint(ff, mount.tool_inertia, pin.SE3.Identity())
    tcp = model.addFrame(pin.Frame("tcp", ff, 0, mount.T_s_a, pin.FrameType.OP_FRAME))
    sensor = model.addFrame(pin.Frame("sensor", j_flange, 0, T_j_s, pin.FrameType.OP_FRAME))
    nominal = model.addFrame(
        pin.Frame("tcp_nominal", j_flange, 0, T_j_s * mount.T_s_a, pin.FrameType.OP_FRAME)
    )
    model.gravity = pin.Motion(np.asarray(gravity, dtype=float), np.zeros(3))
    n_arm = arm.nv
    return model, PlantIds(n_arm, j_flange, ff, tcp, sensor, nominal)


class PythonEngine:
    """The reference integrator, in Python around Pinocchio: the physics of the compiled engine
    (`fcctl/csrc/plant.cpp`) written out readably, and the tests' yardstick for it.

    State q, v of the plant model; `step` advances one plant step, `advance` the servo and the
    plant over (part of) an interface period, recording each step's beginning.
    """

    def __init__(
        self,
        model: pin.Model,
        ids: PlantIds,
        K: np.ndarray,
        D: np.ndarray,
        step: float,
        substeps: int,
        obj: ObjectState,
        contact: Contact,
        prestress: np.ndarray,
    ) -> None:
        self.model, self.ids, self.K, self.D = model, ids, K, D
        self.prestress = prestress
        self.data = model.createData()
        self.h = step / substeps
        self.substeps = substeps
        self.object = obj
        self.contact = contact
        self.q = pin.neutral(model)
        self.v = np.zeros(model.nv)
        self.time = 0.0
        self.tau = np.zeros(model.nv)
        self._Jd = np.zeros((6, 6))  # J_δ = diag(R, Jlog3(R)), reused every step
        self.step_deflection = np.zeros(6)
        self.tip_pose7 = np.zeros(7)
        self.contact_wrench_world = np.zeros(6)
        self._no_wrench = np.zeros(6)
        self._servo: JointServoLike | None = None
        self._record: tuple[np.ndarray, ...] = ()
        self._object_pose: np.ndarray | None = None

    @property
    def in_contact(self) -> bool:
        return self.contact.in_contact

    @property
    def deflection(self) -> np.ndarray:
        return deflection_of(self.q[self.ids.n_arm :])

    def check(self, limit: np.ndarray) -> int:
        """−1 fine, −2 state not finite, else the first axis whose deflection at the last
        step's beginning exceeds `limit`."""
        if not math.isfinite(float(self.q.sum() + self.v.sum())):  # NaN and ∞ propagate
            return -2
        over = np.abs(self.step_deflection) > limit
        return int(np.argmax(over)) if over.any() else -1

    @property
    def object_pose7(self) -> np.ndarray:
        return self.object.pose7

    def bind_servo(self, servo: JointServoLike) -> None:
        self._servo = servo

    def bind_record(
        self,
        joint_position: np.ndarray,
        joint_velocity: np.ndarray,
        joint_effort: np.ndarray,
        deflection: np.ndarray,
        tcp_pose: np.ndarray,
        contact_wrench: np.ndarray,
        object_pose: np.ndarray | None,
    ) -> None:
        self._record = (
            joint_position,
            joint_velocity,
            joint_effort,
            deflection,
            tcp_pose,
            contact_wrench,
        )
        self._object_pose = object_pose

    def advance(
        self, first: int, count: int, command_torque: np.ndarray, plan: np.ndarray, ideal: bool
    ) -> None:
        position, velocity, effort, deflection, tcp_pose, wrench = self._record
        object_pose = self._object_pose
        servo = self._servo
        n = self.ids.n_arm
        zeros_arm = np.zeros(n)
        for j in range(count):
            i = first + j
            if object_pose is not None:
                object_pose[i] = self.object.pose7
            q_arm, v_arm = self.q[:n], self.v[:n]
            position[i] = q_arm
            velocity[i] = v_arm
            if ideal:
                tau = zeros_arm
                self.step(tau, plan[j + 1])
            else:
                assert servo is not None, "bind_servo before advance"
                tau = servo.torque(command_torque[j], plan[j, 0], q_arm, v_arm)
                self.step(tau)
            effort[i] = tau
            deflection[i] = self.step_deflection
            tcp_pose[i] = self.tip_pose7
            wrench[i] = self.contact_wrench_world

    def energy(self) -> float:
        """Total mechanical energy [J]: kinetic + gravity + sensor + contact + object springs."""
        model, data = self.model, self.data
        kinetic = pin.computeKineticEnergy(model, data, self.q, self.v)
        potential = pin.computePotentialEnergy(model, data, self.q)
        delta = deflection_of(self.q[self.ids.n_arm :])
        spring = 0.5 * float(delta @ self.K @ delta) - float(self.prestress @ delta)
        pin.framesForwardKinematics(model, data, self.q)
        tip = data.oMf[self.ids.tcp_frame]
        return float(
            kinetic
            + potential
            + spring
            + self.contact.energy(tip.translation, tip.rotation)
            + self.object.energy()
        )

    def step(self, tau_arm: np.ndarray, arm_motion: np.ndarray | None = None) -> None:
        for k in range(self.substeps):
            self._substep(tau_arm, arm_motion, k == 0)

    def _substep(
        self,
        tau_arm: np.ndarray,
        arm_motion: np.ndarray | None,
        observe: bool,
    ) -> None:
        model, data, ids, q, v, h = self.model, self.data, self.ids, self.q, self.v, self.h
        n = ids.n_arm
        tau = self.tau
        tau[:n] = tau_arm
        # Sensor spring-damper on the free-flyer coordinates: τ = −J_δᵀ (K δ + D J_δ ν − w₀),
        # w₀ the springs' pre-stress.
        T = pin.XYZQUATToSE3(q[n:])
        R = T.rotation
        Jd = self._Jd
        Jd[:3, :3] = R
        Jd[3:, 3:] = pin.Jlog3(R)
        delta = np.concatenate((T.translation, pin.log3(R)))
        w = self.K @ delta + self.D @ (Jd @ v[n:]) - self.prestress
        tau[n:] = -(Jd.T @ w)
        # Contact at the tip.
        pin.forwardKinematics(model, data, q, v)
        tip = pin.updateFramePlacement(model, data, ids.tcp_frame)
        contact = self.contact
        touching = contact.update(tip, model, data, ids.tcp_frame)
        if touching:
            J = pin.computeFrameJacobian(model, data, q, ids.tcp_frame, LWA)
            tau += J.T @ contact.wrench
        if observe:  # ground truth at the beginning of the step, for the record
            self.step_deflection = delta.copy()
            self.tip_pose7 = pin.SE3ToXYZQUAT(tip)
            self.contact_wrench_world = contact.wrench.copy() if touching else self._no_wrench
        if arm_motion is None:
            a = pin.aba(model, data, q, v, tau)
            v += h * a
        else:
            _, v_arm, a_arm = arm_motion
            pin.crba(model, data, q)
            nle = pin.nonLinearEffects(model, data, q, v)
            M = data.M  # crba fills the upper triangle only
            M_ff = np.triu(M[n:, n:]) + np.triu(M[n:, n:], 1).T
            a_ff = solve(M_ff, tau[n:] - nle[n:] - M[:n, n:].T @ a_arm)
            v[:n] = v_arm
            v[n:] += h * a_ff
        q_new = pin.integrate(model, q, v * h)
        if arm_motion is not None:
            q_new[:n] = arm_motion[0]
        q[:] = q_new  # in place: callers hold views of q
        self.object.advance(contact.normal_force if touching else 0.0, h)
        self.time += h


class JointServoLike(Protocol):
    """What the Python engine needs of the robot's servo (fcctl.robot.inner_loop.JointServo)."""

    kp: np.ndarray
    kd: np.ndarray
    ki: np.ndarray
    integral: np.ndarray
    step: float

    def torque(
        self, command_torque: np.ndarray, q_cmd: np.ndarray, q: np.ndarray, v: np.ndarray
    ) -> np.ndarray: ...


class PlantRateRecord(Protocol):
    """The plant-rate arrays `Plant.advance` writes (fcctl.signals.StageRecord)."""

    joint_position: np.ndarray
    joint_velocity: np.ndarray
    joint_effort: np.ndarray
    deflection: np.ndarray
    tcp_pose: np.ndarray
    contact_wrench_tcp: np.ndarray  # written world-aligned; the caller turns it afterwards
    object_pose: np.ndarray


def deflection_of(free_flyer_q: np.ndarray) -> np.ndarray:
    """Sensor deflection δ = (p [m], φ [rad]) of the free-flyer configuration ˢT_s'."""
    T = pin.XYZQUATToSE3(free_flyer_q)
    return np.concatenate([T.translation, pin.log3(T.rotation)])


def compiled_engine(
    model: pin.Model,
    ids: PlantIds,
    K: np.ndarray,
    D: np.ndarray,
    prestress: np.ndarray,
    config: ExperimentConfig,
    obj: ObjectState,
) -> Any:
    """The compiled engine for the same model, contact and object (fcctl/csrc/plant.hpp).

    It reads its parameters from the configuration sections themselves, field by field
    (fcctl/csrc/config.hpp), and the object's start frame from `obj`.
    """
    tcp = model.frames[ids.tcp_frame]
    return kernels().Plant(
        joints=model_joints(model),
        gravity=np.asarray(model.gravity.linear),
        armature=np.asarray(model.armature, dtype=float),
        tcp_joint=int(tcp.parentJoint),
        tcp_placement=np.asarray(tcp.placement.homogeneous),
        n_arm=ids.n_arm,
        K=K,
        D=D,
        prestress=prestress,
        plant=config.plant,
        ideal=config.robot.mode == "ideal",
        contact=config.contact,
        object_frame=obj,
    )


class Plant:
    """State and integration of the ground truth. The controller never reads this.

    The integration runs in one of two engines with the same physics (`plant.engine`):
    `compiled` (fcctl/csrc/plant.cpp, the default; the Python one where it is not built, see
    fcctl.compiled.engine_in_use) or `python` (`PythonEngine`, the reference). State q, v are
    the engine's arrays (views: write into them, do not rebind).
    """

    def __init__(
        self,
        config: ExperimentConfig,
        arm: pin.Model,
        flange_id: int,
        mount: MountGeometry,
        T_w_o: pin.SE3,
    ) -> None:
        self.model, self.ids = build_plant_model(
            arm, flange_id, mount, np.array(config.plant.gravity)
        )
        self.data = self.model.createData()  # for queries between steps
        self.K = sensor_stiffness(config)
        self.D = np.diag(np.array(config.sensor.damping_diagonal, dtype=float))
        self.prestress = np.array(config.sensor.prestress, dtype=float)
        self.ideal = config.robot.mode == "ideal"
        obj = ObjectState(config.contact, T_w_o)
        self.engine_name = engine_in_use(config.plant.engine)
        self.engine: Any
        if self.engine_name == "python":
            contact = Contact(config.contact, obj)
            self.engine = PythonEngine(
                self.model,
                self.ids,
                self.K,
                self.D,
                config.plant.step,
                config.plant.substeps,
                obj,
                contact,
                self.prestress,
            )
        else:
            self.engine = compiled_engine(
                self.model, self.ids, self.K, self.D, self.prestress, config, obj
            )
        self.limit = np.array(config.sensor.range) * config.plant.max_deflection_factor

    # --- set-up -------------------------------------------------------------------------
    def set_arm(self, q_arm: np.ndarray) -> None:
        """Put the arm at q_arm, at rest, with the tool in static equilibrium on the sensor."""
        n = self.ids.n_arm
        q = self.q
        q[:n] = q_arm
        self.v[:] = 0.0
        q[n:] = pin.neutral(self.model)[n:]
        for _ in range(30):
            g = pin.computeGeneralizedGravity(self.model, self.data, q)[n:]
            T = pin.XYZQUATToSE3(q[n:])
            J_inv_T = np.zeros((6, 6))
            J_inv_T[:3, :3] = T.rotation  # (Rᵀ)⁻¹
            J_inv_T[3:, 3:] = np.linalg.inv(pin.Jlog3(T.rotation)).T
            delta = np.linalg.solve(self.K, self.prestress - J_inv_T @ g)
            new = pin.SE3(pin.exp3(delta[3:]), delta[:3])
            step = pin.log6(T.inverse() * new).vector
            q[n:] = pin.SE3ToXYZQUAT(new)
            if float(np.abs(step).max()) < 1e-13:
                break

    def bind(self, servo: JointServoLike, record: PlantRateRecord, record_object: bool) -> None:
        """Let `advance` run this servo and write into this record's plant-rate arrays."""
        engine = self.engine
        engine.bind_servo(servo)
        engine.bind_record(
            record.joint_position,
            record.joint_velocity,
            record.joint_effort,
            record.deflection,
            record.tcp_pose,
            record.contact_wrench_tcp,
            record.object_pose if record_object else None,
        )

    # --- state and queries --------------------------------------------------------------
    @property
    def q(self) -> np.ndarray:
        """Plant configuration (arm joints, then ˢT_s' as x, y, z, qx, qy, qz, qw)."""
        return np.asarray(self.engine.q)

    @property
    def v(self) -> np.ndarray:
        """Plant velocity (arm joints, then the tool's local twist on the sensor)."""
        return np.asarray(self.engine.v)

    @property
    def time(self) -> float:
        return float(self.engine.time)

    @property
    def step_deflection(self) -> np.ndarray:
        """True deflection at the beginning of the last step (p [m], φ [rad]), sensor frame."""
        return np.asarray(self.engine.step_deflection)

    @property
    def tip_pose7(self) -> np.ndarray:
        """Real tcp pose at the beginning of the last step, world (x, y, z, qx, qy, qz, qw)."""
        return np.asarray(self.engine.tip_pose7)

    @property
    def contact_wrench_world(self) -> np.ndarray:
        """Contact wrench on the tool at the tip at the beginning of the last step, world."""
        return np.asarray(self.engine.contact_wrench_world)

    @property
    def in_contact(self) -> bool:
        """The tip pressed on the surface in the last step."""
        return bool(self.engine.in_contact)

    @property
    def object_pose7(self) -> np.ndarray:
        """The object's contact frame now, world (x, y, z, qx, qy, qz, qw)."""
        return np.asarray(self.engine.object_pose7)

    @property
    def deflection(self) -> np.ndarray:
        """True sensor deflection δ = (p [m], φ [rad]) of ˢT_s', sensor frame."""
        return np.asarray(self.engine.deflection)

    def frame_pose(self, frame_id: int) -> pin.SE3:
        pin.framesForwardKinematics(self.model, self.data, self.q)
        return pin.SE3(self.data.oMf[frame_id])

    def energy(self) -> float:
        """Total mechanical energy [J]: kinetic + gravity + sensor + contact + object springs."""
        return float(self.engine.energy())

    # --- dynamics -----------------------------------------------------------------------
    def step(self, tau_arm: np.ndarray, arm_motion: np.ndarray | None = None) -> None:
        """Advance one plant step.

        Args:
            tau_arm: joint torques of the servo [N m] (ignored in ideal mode).
            arm_motion: ideal mode only: rows (q, v, a) of the arm prescribed at the end of the
                step, shape (3, n_arm).
        """
        self.engine.step(tau_arm, arm_motion)

    def advance(self, first: int, count: int, command_torque: np.ndarray, plan: np.ndarray) -> None:
        """Servo and plant over `count` steps from the beginning of an interface period,
        recording plant steps first ... first + count − 1 into the bound record.

        Args:
            command_torque: (≥ count, n_arm) the command's share of the servo torque per step.
            plan: (≥ count + 1, 3, n_arm) the interpolated command rows (q, q̇, q̈) per step.
        """
        if isinstance(self.engine, PythonEngine):
            self.engine.advance(first, count, command_torque, plan, self.ideal)
        else:
            self.engine.advance(first, count, command_torque, plan)

    def check(self) -> None:
        """Raise SimulationError if the state is not finite or the sensor deflection diverged."""
        i = self.engine.check(self.limit)
        if i == -2:
            raise SimulationError(
                "state is not finite: the integration diverged",
                time=self.time,
                quantity="plant state",
            )
        if i >= 0:
            delta = self.step_deflection
            axis = ("x", "y", "z", "α", "β", "γ")[i]
            unit = "m" if i < 3 else "rad"
            raise SimulationError(
                f"sensor deflection {delta[i]:.4g} {unit} exceeds {self.limit[i]:.4g} {unit} "
                "(max_deflection_factor × range): the integration diverged",
                time=self.time,
                quantity=f"sensor deflection {axis}",
            )
