"""Ground-truth plant: arm + compliant sensor + heavy tool + contact, one Pinocchio model.

The tool is a rigid body on a free-flyer joint whose configuration *is* the sensor deflection
ˢT_s' (child of the flange joint, placed at ᶠT_s). The sensor is the potential
V = ½ δᵀ K δ with δ = (p, log₃ R) of ˢT_s', plus viscous damping D on δ̇; its generalised
force on the free-flyer (local velocity ν) is τ = −J_δᵀ (K δ + D J_δ ν) with
J_δ = diag(R, Jlog₃(R)). The reaction on the flange comes out of the multibody dynamics
(`pin.aba` on the whole tree), so the arm feels the tool's weight and oscillation.

Integration is semi-implicit (symplectic) Euler at `plant.step / plant.substeps`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from fcctl.config.models import ExperimentConfig
from fcctl.errors import SimulationError
from fcctl.linalg import solve
from fcctl.plant.contact import Contact, ObjectState
from fcctl.robot.arm import MountGeometry

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def sensor_stiffness(config: ExperimentConfig) -> np.ndarray:
    """6×6 stiffness at the sensor centre, sensor frame, SI (resolved config)."""
    sensor = config.sensor
    if sensor.stiffness_matrix is not None:
        return np.array(sensor.stiffness_matrix, dtype=float)
    if sensor.stiffness_diagonal is not None:
        return np.diag(np.array(sensor.stiffness_diagonal, dtype=float))
    raise ValueError("sensor.design must be resolved before building the plant")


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


class Plant:
    """State and one-step integration of the ground truth. The controller never reads this."""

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
        self.data = self.model.createData()
        self.K = sensor_stiffness(config)
        self.D = np.diag(np.array(config.sensor.damping_diagonal, dtype=float))
        self.ideal = config.robot.mode == "ideal"
        self.h = config.plant.step / config.plant.substeps
        self.substeps = config.plant.substeps
        self.object = ObjectState(config.contact, T_w_o)
        self.contact = Contact(config.contact, self.object)
        self.q = pin.neutral(self.model)
        self.v = np.zeros(self.model.nv)
        self.time = 0.0
        self.tau = np.zeros(self.model.nv)
        self._Jd = np.zeros((6, 6))  # J_δ = diag(R, Jlog3(R)), reused every step
        # Observed at the beginning of the last step: true deflection, real tcp pose (7) and
        # the contact wrench on the tool at the tcp, world frame.
        self.step_deflection = np.zeros(6)
        self.tip_pose7 = np.zeros(7)
        self.contact_wrench_world = np.zeros(6)  # on the tool at the tip, world frame
        self._no_wrench = np.zeros(6)
        self.limit = np.array(config.sensor.range) * config.plant.max_deflection_factor

    # --- set-up -------------------------------------------------------------------------
    def set_arm(self, q_arm: np.ndarray) -> None:
        """Put the arm at q_arm, at rest, with the tool in static equilibrium on the sensor."""
        n = self.ids.n_arm
        self.q[:n] = q_arm
        self.v[:] = 0.0
        self.q[n:] = pin.neutral(self.model)[n:]
        for _ in range(30):
            g = pin.computeGeneralizedGravity(self.model, self.data, self.q)[n:]
            T = pin.XYZQUATToSE3(self.q[n:])
            J_inv_T = np.zeros((6, 6))
            J_inv_T[:3, :3] = T.rotation  # (Rᵀ)⁻¹
            J_inv_T[3:, 3:] = np.linalg.inv(pin.Jlog3(T.rotation)).T
            delta = -np.linalg.solve(self.K, J_inv_T @ g)
            new = pin.SE3(pin.exp3(delta[3:]), delta[:3])
            step = pin.log6(T.inverse() * new).vector
            self.q[n:] = pin.SE3ToXYZQUAT(new)
            if float(np.abs(step).max()) < 1e-13:
                break

    # --- queries ------------------------------------------------------------------------
    @property
    def deflection(self) -> np.ndarray:
        """True sensor deflection δ = (p [m], φ [rad]) of ˢT_s', sensor frame."""
        T = pin.XYZQUATToSE3(self.q[self.ids.n_arm :])
        return np.concatenate([T.translation, pin.log3(T.rotation)])

    def frame_pose(self, frame_id: int) -> pin.SE3:
        pin.framesForwardKinematics(self.model, self.data, self.q)
        return pin.SE3(self.data.oMf[frame_id])

    def energy(self) -> float:
        """Total mechanical energy [J]: kinetic + gravity + sensor + contact + object springs."""
        model, data = self.model, self.data
        kinetic = pin.computeKineticEnergy(model, data, self.q, self.v)
        potential = pin.computePotentialEnergy(model, data, self.q)
        delta = self.deflection
        spring = 0.5 * float(delta @ self.K @ delta)
        pin.framesForwardKinematics(model, data, self.q)
        tip = data.oMf[self.ids.tcp_frame]
        return float(
            kinetic
            + potential
            + spring
            + self.contact.energy(tip.translation, tip.rotation)
            + self.object.energy()
        )

    # --- dynamics -----------------------------------------------------------------------
    def step(self, tau_arm: np.ndarray, arm_motion: np.ndarray | None = None) -> None:
        """Advance one plant step.

        Args:
            tau_arm: joint torques of the servo [N m] (ignored in ideal mode).
            arm_motion: ideal mode only: rows (q, v, a) of the arm prescribed at the end of the
                step, shape (3, n_arm).
        """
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
        # Sensor spring-damper on the free-flyer coordinates: τ = −J_δᵀ (K δ + D J_δ ν).
        T = pin.XYZQUATToSE3(q[n:])
        R = T.rotation
        Jd = self._Jd
        Jd[:3, :3] = R
        Jd[3:, 3:] = pin.Jlog3(R)
        delta = np.concatenate((T.translation, pin.log3(R)))
        w = self.K @ delta + self.D @ (Jd @ v[n:])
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
        self.q = q_new
        self.object.advance(contact.normal_force if touching else 0.0, h)
        self.time += h

    def check(self) -> None:
        """Raise SimulationError if the state is not finite or the sensor deflection diverged."""
        if not math.isfinite(float(self.q.sum() + self.v.sum())):  # NaN and ∞ propagate
            raise SimulationError("state is not finite", time=self.time, quantity="plant state")
        delta = self.step_deflection
        over = np.abs(delta) > self.limit
        if over.any():
            i = int(np.argmax(over))
            axis = ("x", "y", "z", "α", "β", "γ")[i]
            unit = "m" if i < 3 else "rad"
            raise SimulationError(
                f"sensor deflection {delta[i]:.4g} {unit} exceeds {self.limit[i]:.4g} {unit} "
                "(max_deflection_factor × range): the integration diverged",
                time=self.time,
                quantity=f"sensor deflection {axis}",
            )
