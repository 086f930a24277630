"""Contact at the tool tip, and the object it touches (ground truth).

Object frame o: origin on the surface (for `form_fit`: on the hole axis), z = surface normal
pointing into the object, i.e. along the pressing direction. The object may yield along its
normal (mass on a spring-damper: a car body on its suspension) and move with a conveyor.

All models are passive: the normal force max(0, k·pen + c·ṗen) never pulls, friction is an
elasto-plastic stick spring that slips at μ·f_n, the face torques of `full` are springs
limited by what the pressed face can carry. Energies are exposed for the tests.

The per-step work runs on Python floats after one projection into the object frame: at 1 kHz
numpy's per-call overhead on 3-vectors would dominate. The parameters are read from the
configuration sections themselves (`ContactConfig` and its parts), as the compiled twin of these
classes (fcctl/csrc/plant.cpp) reads them: one definition, in fcctl/config/contact.py (the C++
structs' fields are generated from it at build time, fcctl/csrc/generate_config.py).

A surface step (`contact.surface_step`, for contour following) makes the surface a height
field z = −h(u) along a tangential axis u: the penetration is pen + h(u), and the slope turns
the normal force into a tangential push −f_n h'(u) on the tool (the gradient of the same
potential ½ k (pen + h)², so the model stays passive).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from fcctl.config.models import ContactConfig
from fcctl.plant.profiles import ConveyorProfile, SurfaceStep

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class ObjectState:
    """Pose and motion of the object's contact frame; integrates its suspension.

    The contact frame moves without turning: its origin is origin0 + R·offset, with the
    offset (conveyor travel and suspension travel along z) kept in object coordinates as
    floats, which is all the per-step contact computation needs.
    """

    def __init__(self, config: ContactConfig, T_w_o: pin.SE3) -> None:
        obj = self.config = config.object
        self.R = np.array(T_w_o.rotation)
        self.Rt = self.R.T.copy()
        self.normal = self.R[:, 2].copy()
        self.origin0 = np.array(T_w_o.translation)
        # Conveyor velocity in object coordinates [m/s]: constant, or at full speed of a profile.
        velocity = obj.velocity if obj.conveyor is None else obj.conveyor.velocity
        self.cx, self.cy, self.cz = (self.Rt @ np.array(velocity, dtype=float)).tolist()
        self.profile = None if obj.conveyor is None else ConveyorProfile(obj.conveyor)
        q = pin.Quaternion(self.R)
        self.quaternion = np.array([q.x, q.y, q.z, q.w])  # the frame does not turn
        self.x = 0.0  # suspension travel along the normal [m]
        self.xd = 0.0
        self.time = 0.0

    def offset(self) -> tuple[float, float, float]:
        """Origin of the contact frame now, relative to its start, object coordinates [m]."""
        t = self.time if self.profile is None else self.profile.distance(self.time)
        return self.cx * t, self.cy * t, self.cz * t + self.x

    def offset_velocity(self) -> tuple[float, float, float]:
        if self.profile is None:
            return self.cx, self.cy, self.cz + self.xd
        s = self.profile.speed(self.time)
        return self.cx * s, self.cy * s, self.cz * s + self.xd

    @property
    def pose7(self) -> np.ndarray:
        """Contact frame now, world: (x, y, z, qx, qy, qz, qw)."""
        return np.concatenate((self.position, self.quaternion))

    @property
    def position(self) -> np.ndarray:
        """Origin of the contact frame now, world [m]."""
        return np.asarray(self.origin0 + self.R @ np.array(self.offset()))

    def advance(self, normal_force: float, h: float) -> None:
        """Semi-implicit Euler step of the suspension under the contact force on the object
        along its normal [N]."""
        self.time += h
        cfg = self.config
        if cfg.stiffness is not None:
            f = normal_force - cfg.stiffness * self.x - cfg.damping * self.xd
            self.xd += h * f / cfg.mass
            self.x += h * self.xd

    def energy(self) -> float:
        """Kinetic and spring energy of the suspension [J] (the conveyor motion is imposed)."""
        cfg = self.config
        if cfg.stiffness is None:
            return 0.0
        return 0.5 * cfg.mass * self.xd**2 + 0.5 * cfg.stiffness * self.x**2


class Contact:
    """Contact wrench on the tool at its tip, for the configured contact type."""

    def __init__(self, config: ContactConfig, obj: ObjectState) -> None:
        self.config = config
        self.kind = config.type
        self.obj = obj
        self.b2 = config.backlash**2
        self.step = None if config.surface_step is None else SurfaceStep(config.surface_step)
        self.anchor = [0.0, 0.0]  # stick point, tangential object coordinates [m]
        self.anchor_torsion = 0.0  # stick angle about the normal [rad]
        self.in_contact = False
        self.penetration = 0.0
        self.normal_force = 0.0  # on the object along its normal, last touching step [N]
        self.wrench = np.zeros(6)  # on the tool at the tip, world frame [N, N m]

    def update(self, tip: pin.SE3, model: pin.Model, data: pin.Data, frame: int) -> bool:
        """Compute the contact wrench on the tool into `self.wrench`.

        Args:
            tip: pose of the tip frame; `data` holds the current kinematics with velocities.
            model, data, frame: to read the tip velocity, only when touching.

        Returns:
            True if a wrench acts.
        """
        if self.kind == "none":
            return False
        obj = self.obj
        rx, ry, pen = (obj.Rt @ (tip.translation - obj.origin0)).tolist()
        ox, oy, oz = obj.offset()
        rx, ry, pen = rx - ox, ry - oy, pen - oz
        slope = 0.0
        along_x = False
        step = self.step
        if step is not None:
            along_x = step.axis == 0
            h, slope = step.height_and_slope(rx if along_x else ry)
            pen += h
        self.penetration = pen
        cfg = self.config
        wall = self.kind == "form_fit" and pen > -cfg.hole_depth and rx * rx + ry * ry > self.b2
        if pen <= 0.0 and not wall:
            self.anchor[0], self.anchor[1] = rx, ry
            self.in_contact = False
            return False
        vel = pin.getFrameVelocity(model, data, frame, LWA)
        vx, vy, vz = (obj.Rt @ vel.linear).tolist()
        ux, uy, uz = obj.offset_velocity()
        vx, vy, vz = vx - ux, vy - uy, vz - uz
        if slope != 0.0:  # rate of the penetration over the sloped surface
            vz += slope * (vx if along_x else vy)
        fx = fy = fn = 0.0
        if pen > 0.0:
            fn = cfg.stiffness * pen + cfg.damping * vz
        if fn > 0.0:
            fx, fy = self._friction(rx, ry, vx, vy, fn)
            if slope != 0.0:  # the sloped surface pushes the tool back along u
                if along_x:
                    fx -= fn * slope
                else:
                    fy -= fn * slope
            self.in_contact = True
        else:
            fn = 0.0
            self.anchor[0], self.anchor[1] = rx, ry
            self.in_contact = False
        if wall:
            wx, wy = self._wall(rx, ry, vx, vy)
            fx += wx
            fy += wy
        torque = None
        if self.kind == "full":
            R_rel = obj.Rt @ tip.rotation
            if fn > 0.0:
                torque = obj.R @ self._face(R_rel, obj.Rt @ vel.angular, fn)
            else:
                self.anchor_torsion = float(pin.log3(R_rel)[2])
        if fn == 0.0 and fx == 0.0 and fy == 0.0:
            return False
        self.normal_force = fn
        self.wrench[:3] = obj.R @ np.array((fx, fy, -fn))
        self.wrench[3:] = 0.0 if torque is None else torque
        return True

    def _friction(
        self, rx: float, ry: float, vx: float, vy: float, fn: float
    ) -> tuple[float, float]:
        anchor = self.anchor
        friction = self.config.friction
        kt, ct = friction.stick_stiffness, friction.stick_damping
        fx = -kt * (rx - anchor[0]) - ct * vx
        fy = -kt * (ry - anchor[1]) - ct * vy
        limit = friction.coefficient * fn
        norm = math.hypot(fx, fy)
        if norm > limit:  # slip: the stick point follows so that the spring carries μ f_n
            scale = limit / norm
            fx *= scale
            fy *= scale
            anchor[0] = rx + fx / kt
            anchor[1] = ry + fy / kt
        return fx, fy

    def _wall(self, rx: float, ry: float, vx: float, vy: float) -> tuple[float, float]:
        """Form fit: the hole wall pushes back beyond the radial play (backlash)."""
        cfg = self.config
        r = math.hypot(rx, ry)
        ux, uy = rx / r, ry / r
        f = cfg.lateral_stiffness * (r - cfg.backlash) + cfg.damping * (vx * ux + vy * uy)
        f = f if f > 0.0 else 0.0
        return -f * ux, -f * uy

    def _face(self, R_rel: np.ndarray, w_rel: np.ndarray, fn: float) -> np.ndarray:
        """Full contact: tilt springs limited by the pressed face, torsion by its friction."""
        cfg = self.config
        k_tilt, c_tilt = cfg.tilt_stiffness, cfg.tilt_damping
        theta = pin.log3(R_rel)
        tilt = -k_tilt * theta[:2] - c_tilt * w_rel[:2]
        tilt_limit = fn * cfg.face_radius  # beyond it the face lifts at one edge
        norm = math.hypot(tilt[0], tilt[1])
        if norm > tilt_limit:
            tilt *= tilt_limit / norm
        torsion = -k_tilt * (theta[2] - self.anchor_torsion) - c_tilt * w_rel[2]
        torsion_limit = cfg.friction.coefficient * fn * cfg.face_radius * 2.0 / 3.0  # uniform disc
        if abs(torsion) > torsion_limit:
            torsion = math.copysign(torsion_limit, torsion)
            self.anchor_torsion = theta[2] + torsion / k_tilt
        return np.array([tilt[0], tilt[1], torsion])

    def energy(self, p_tip: np.ndarray, R_tip: np.ndarray) -> float:
        """Potential energy stored in the contact springs [J]."""
        if self.kind == "none":
            return 0.0
        rx, ry, pen = (self.obj.Rt @ (p_tip - self.obj.position)).tolist()
        if self.step is not None:
            pen += self.step.height_and_slope(rx if self.step.axis == 0 else ry)[0]
        cfg = self.config
        e = 0.0
        if pen > 0.0:
            e += 0.5 * cfg.stiffness * pen**2
            if self.in_contact:
                ux, uy = rx - self.anchor[0], ry - self.anchor[1]
                e += 0.5 * cfg.friction.stick_stiffness * (ux * ux + uy * uy)
        if self.kind == "form_fit":
            r = math.hypot(rx, ry)
            if r > cfg.backlash:
                e += 0.5 * cfg.lateral_stiffness * (r - cfg.backlash) ** 2
        if self.kind == "full" and self.in_contact:
            theta = pin.log3(self.obj.Rt @ R_tip)
            e += 0.5 * cfg.tilt_stiffness * float(theta[:2] @ theta[:2])
            e += 0.5 * cfg.tilt_stiffness * (theta[2] - self.anchor_torsion) ** 2
        return e
