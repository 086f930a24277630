"""The robot's own controller: the "ideal robot" of the paper's Fig. 2.

It receives predictive trajectory segments over the slow interface (every T0, after a latency),
turns their tcp poses into joint targets with inverse kinematics, interpolates them at the
servo period with cubic Hermite polynomials, and closes a joint PD loop with RNEA
feed-forward of its nominal model (arm + rigid payload) and, optionally, the contact force
feed-forward τcd = Jᵀ fd of §2.1.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from fcctl.config.models import ExperimentConfig
from fcctl.robot.arm import ArmKinematics, MountGeometry


@dataclass(frozen=True)
class Segment:
    """A predictive trajectory segment: tcp poses ʷT_d at absolute knot times.

    Attributes:
        sent_at: controller time of the cycle that computed it [s].
        knot_times: (H,) absolute times of the knots [s]; knot i at sent_at + (i + 1)·T0.
        poses: H desired nominal tcp poses ʷT_d.
        wrench_world: desired wrench fd at the tcp, world-aligned [N, N m], for §2.1.
    """

    sent_at: float
    knot_times: np.ndarray
    poses: tuple[pin.SE3, ...]
    wrench_world: np.ndarray


def payload_model(arm: pin.Model, flange_id: int, mount: MountGeometry) -> pin.Model:
    """The robot's nominal dynamic model: arm with housing and tool as one rigid payload."""
    model = pin.Model(arm)
    flange = model.frames[flange_id]
    T_j_s = flange.placement * mount.T_f_s
    if mount.housing_mass > 0.0:
        model.appendBodyToJoint(
            flange.parentJoint, pin.Inertia.FromCylinder(mount.housing_mass, 0.15, 0.06), T_j_s
        )
    model.appendBodyToJoint(flange.parentJoint, mount.tool_inertia, T_j_s)
    return model


class JointServo:
    """PD + feed-forward joint servo; gains from a bandwidth and the model's joint inertias."""

    def __init__(self, config: ExperimentConfig, model: pin.Model, q0: np.ndarray) -> None:
        self.model = model
        self.data = model.createData()
        servo = config.robot.servo
        omega = 2.0 * np.pi * servo.bandwidth
        inertia = np.diag(pin.crba(model, self.data, q0)).copy()
        self.kp = inertia * omega**2
        self.kd = 2.0 * servo.damping_ratio * inertia * omega
        self.feedforward = servo.feedforward

    def torque(
        self, q_cmd: np.ndarray, v_cmd: np.ndarray, a_cmd: np.ndarray, q: np.ndarray, v: np.ndarray
    ) -> np.ndarray:
        tau = self.kp * (q_cmd - q) + self.kd * (v_cmd - v)
        if self.feedforward:
            tau += pin.rnea(self.model, self.data, q_cmd, v_cmd, a_cmd)
        return tau


class InnerLoop:
    """Segment reception, IK, interpolation and the servo: what runs inside the robot."""

    def __init__(
        self, config: ExperimentConfig, kinematics: ArmKinematics, servo: JointServo, q0: np.ndarray
    ) -> None:
        self.kin = kinematics
        self.servo = servo
        self.period = config.interface.period
        self.latency = config.interface.latency_cycles * self.period
        self.force_feedforward = config.controller.force_feedforward
        self.pending: deque[tuple[float, Segment]] = deque()
        self.active: Segment | None = None
        self.q_last_target = np.array(q0, dtype=float)
        self._ik_cache: tuple[pin.SE3 | None, np.ndarray] = (None, self.q_last_target)
        self.coeffs = np.zeros((4, len(q0)))
        self.coeffs[0] = q0
        self.t0 = 0.0
        self.tau_contact = np.zeros(len(q0))
        self.starved_ticks = 0  # ticks with no knot left in the active segment

    def send(self, segment: Segment) -> None:
        """The controller hands over a segment; it arrives after the interface latency."""
        self.pending.append((segment.sent_at + self.latency, segment))

    def tick(self, t: float, q: np.ndarray) -> None:
        """Interface instant t: take the newest arrived segment and plan [t, t + T0]."""
        eps = 1e-9
        while self.pending and self.pending[0][0] <= t + eps:
            self.active = self.pending.popleft()[1]
        q_now, v_now, _ = self.command(t)
        target, v_target = self._target(t + self.period, q_now)
        T = self.period
        dq = target - q_now
        self.coeffs = np.stack(
            (
                q_now,
                v_now,
                (3.0 * dq - (2.0 * v_now + v_target) * T) / T**2,
                (-2.0 * dq + (v_now + v_target) * T) / T**3,
            )
        )
        self.t0 = t
        if self.force_feedforward and self.active is not None:
            self.tau_contact = self.kin.tcp_jacobian(q).T @ self.active.wrench_world
        else:
            self.tau_contact = np.zeros_like(self.tau_contact)

    def _target(self, t_knot: float, q_now: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        seg = self.active
        if seg is None:
            return self.q_last_target, np.zeros_like(q_now)
        i = int(np.searchsorted(seg.knot_times, t_knot - 1e-9))
        if i >= len(seg.poses):
            self.starved_ticks += 1
            i = len(seg.poses) - 1
        q_i = self._ik(seg.poses[i])
        if i + 1 < len(seg.poses) and not _same_pose(seg.poses[i + 1], seg.poses[i]):
            q_next = self.kin.inverse(seg.poses[i + 1], q_i)
            v_i = (q_next - q_now) / (2.0 * self.period)  # Catmull-Rom tangent
        else:
            v_i = np.zeros_like(q_now)
        self.q_last_target = q_i
        return q_i, v_i

    def _ik(self, pose: pin.SE3) -> np.ndarray:
        cached_pose, cached_q = self._ik_cache
        if cached_pose is not None and _same_pose(cached_pose, pose):
            return cached_q
        q = self.kin.inverse(pose, self.q_last_target)
        self._ik_cache = (pose, q)
        return q

    def command(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Interpolated joint command (q, q̇, q̈) at time t."""
        s = t - self.t0
        c0, c1, c2, c3 = self.coeffs
        return (
            c0 + s * (c1 + s * (c2 + s * c3)),
            c1 + s * (2.0 * c2 + 3.0 * s * c3),
            2.0 * c2 + 6.0 * s * c3,
        )

    def torque(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        q_cmd, v_cmd, a_cmd = self.command(t)
        return self.servo.torque(q_cmd, v_cmd, a_cmd, q, v) + self.tau_contact


def _same_pose(a: pin.SE3, b: pin.SE3) -> bool:
    return bool(
        np.array_equal(a.translation, b.translation) and np.array_equal(a.rotation, b.rotation)
    )
