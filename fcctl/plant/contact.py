"""Contact at the tool tip, and the object it touches (ground truth).

Object frame o: origin on the surface (for `form_fit`: on the hole axis), z = surface normal
pointing into the object, i.e. along the pressing direction. The object may yield along its
normal (mass on a spring-damper: a car body on its suspension) and move with a conveyor.

All models are passive: normal force max(0, k·pen + c·ṗen) never pulls, friction is an
elasto-plastic stick spring that slips at μ·f_n, the face torques of `full` are springs
limited by what the pressed face can carry. Energies are exposed for the tests.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from fcctl.config.models import ContactConfig


class ObjectState:
    """Pose and motion of the object's contact frame; integrates its suspension."""

    def __init__(self, config: ContactConfig, T_w_o: pin.SE3) -> None:
        obj = config.object
        self.R = np.array(T_w_o.rotation)
        self.normal = self.R[:, 2].copy()
        self.origin0 = np.array(T_w_o.translation)
        self.velocity = np.array(obj.velocity, dtype=float)
        self.stiffness = obj.stiffness
        self.damping = obj.damping
        self.mass = obj.mass
        self.x = 0.0  # suspension travel along the normal [m]
        self.xd = 0.0
        self.time = 0.0

    def origin(self) -> np.ndarray:
        return self.origin0 + self.velocity * self.time + self.x * self.normal

    def origin_velocity(self) -> np.ndarray:
        return self.velocity + self.xd * self.normal

    def advance(self, force_on_object: np.ndarray, h: float) -> None:
        """Semi-implicit Euler step of the suspension under the contact force [N, world]."""
        if self.stiffness is not None:
            f = (
                float(force_on_object @ self.normal)
                - self.stiffness * self.x
                - self.damping * self.xd
            )
            self.xd += h * f / self.mass
            self.x += h * self.xd
        self.time += h

    def energy(self) -> float:
        if self.stiffness is None:
            return 0.0
        return 0.5 * self.mass * self.xd**2 + 0.5 * self.stiffness * self.x**2


class Contact:
    """Contact force and torque on the tool at its tip, for the configured contact type."""

    def __init__(self, config: ContactConfig, obj: ObjectState) -> None:
        self.kind = config.type
        self.obj = obj
        self.k = config.stiffness
        self.c = config.damping
        self.mu = config.friction.coefficient
        self.kt = config.friction.stick_stiffness
        self.ct = config.friction.stick_damping
        self.backlash = config.backlash
        self.k_wall = config.lateral_stiffness
        self.hole_depth = config.hole_depth
        self.k_tilt = config.tilt_stiffness
        self.c_tilt = config.tilt_damping
        self.face_radius = config.face_radius
        self.anchor = np.zeros(3)  # stick point, object-frame tangential coordinates
        self.anchor_torsion = 0.0
        self.in_contact = False
        self.penetration = 0.0
        self.force = np.zeros(3)  # on the tool, world [N]
        self.torque = np.zeros(3)  # on the tool, world [N m]

    def update(
        self, p_tip: np.ndarray, v_tip: np.ndarray, R_tip: np.ndarray, w_tip: np.ndarray
    ) -> bool:
        """Compute the wrench on the tool from the tip state (world frame); True if nonzero."""
        if self.kind == "none":
            return False
        obj = self.obj
        R_o = obj.R
        rel = R_o.T @ (p_tip - obj.origin())  # tip in object coordinates
        vrel = R_o.T @ (v_tip - obj.origin_velocity())
        pen = rel[2]
        self.penetration = pen
        force_o = np.zeros(3)
        torque_o = np.zeros(3)
        fn = 0.0
        if pen > 0.0:
            fn = self.k * pen + self.c * vrel[2]
            fn = fn if fn > 0.0 else 0.0
        if fn > 0.0:
            force_o[2] = -fn
            force_o[:2] = self._friction(rel, vrel, fn)
            self.in_contact = True
        else:
            self.anchor[:2] = rel[:2]
            self.in_contact = False
        if self.kind == "form_fit" and pen > -self.hole_depth:
            force_o[:2] += self._wall(rel, vrel)
        if self.kind == "full" and fn > 0.0:
            torque_o = self._face(R_o.T @ R_tip, R_o.T @ w_tip, fn)
        elif self.kind == "full":
            self.anchor_torsion = float(pin.log3(R_o.T @ R_tip)[2])
        self.force = R_o @ force_o
        self.torque = R_o @ torque_o
        return bool(fn > 0.0 or force_o[0] != 0.0 or force_o[1] != 0.0)

    def _friction(self, rel: np.ndarray, vrel: np.ndarray, fn: float) -> np.ndarray:
        u = rel[:2] - self.anchor[:2]
        ft = -self.kt * u - self.ct * vrel[:2]
        limit = self.mu * fn
        norm = math.hypot(ft[0], ft[1])
        if norm > limit:  # slip: the stick point follows so that the spring carries μ f_n
            ft = ft * (limit / norm) if norm > 0.0 else ft
            self.anchor[:2] = rel[:2] + ft / self.kt
        return ft

    def _wall(self, rel: np.ndarray, vrel: np.ndarray) -> np.ndarray:
        r = math.hypot(rel[0], rel[1])
        if r <= self.backlash:
            return np.zeros(2)
        direction = rel[:2] / r
        f = self.k_wall * (r - self.backlash) + self.c * float(vrel[:2] @ direction)
        return -max(f, 0.0) * direction

    def _face(self, R_rel: np.ndarray, w_rel: np.ndarray, fn: float) -> np.ndarray:
        theta = pin.log3(R_rel)
        tilt = -self.k_tilt * theta[:2] - self.c_tilt * w_rel[:2]
        tilt_limit = fn * self.face_radius  # beyond it the face lifts at one edge
        norm = math.hypot(tilt[0], tilt[1])
        if norm > tilt_limit:
            tilt *= tilt_limit / norm
        torsion = -self.k_tilt * (theta[2] - self.anchor_torsion) - self.c_tilt * w_rel[2]
        torsion_limit = self.mu * fn * self.face_radius * 2.0 / 3.0  # uniform pressure disc
        if abs(torsion) > torsion_limit:
            torsion = math.copysign(torsion_limit, torsion)
            self.anchor_torsion = theta[2] + torsion / self.k_tilt
        return np.array([tilt[0], tilt[1], torsion])

    def energy(self, p_tip: np.ndarray, R_tip: np.ndarray) -> float:
        """Potential energy stored in the contact springs [J]."""
        if self.kind == "none":
            return 0.0
        rel = self.obj.R.T @ (p_tip - self.obj.origin())
        e = 0.0
        if rel[2] > 0.0:
            e += 0.5 * self.k * rel[2] ** 2
            if self.in_contact:
                u = rel[:2] - self.anchor[:2]
                e += 0.5 * self.kt * float(u @ u)
        if self.kind == "form_fit":
            r = math.hypot(rel[0], rel[1])
            if r > self.backlash:
                e += 0.5 * self.k_wall * (r - self.backlash) ** 2
        return e
