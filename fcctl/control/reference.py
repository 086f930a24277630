"""The reference pose x_r: the programmed task, and the pose of a moving object as the
controller knows it (§2).

The programmed task (`Reference`) stands still for the tare, then approaches the goal along
tcp z, with optional free-space moves.

With a vision or distance measurement of the object (a car body on a conveyor), the
programmed path moves with the measured object displacement. The controller receives each
measurement late (its age is known from its timestamp) and, with extrapolation, carries it
forward with a velocity estimate: to the present, and over the predictive segment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from fcctl.config.models import ExperimentConfig, TrackingConfig
from fcctl.motion import minimum_jerk, minimum_jerk_integral
from fcctl.ports import ObjectMeasurement
from fcctl.spatial import se3_from_config

ACCELERATION_TIME = 0.2  # s: the approach speed is reached smoothly, without a jerk that the
# heavy tool on the compliant sensor would answer with an inertial force.


class Reference:
    """x_r(t): the robot stands still for the tare, then approaches the goal along tcp z.

    The approach path continues `overtravel` past the goal, so that contact is found even if
    the object sits a little deeper; the force controller takes over at contact.
    """

    def __init__(self, config: ExperimentConfig) -> None:
        task = config.task
        self.T_w_goal = se3_from_config(task.goal_pose)
        self.distance = task.approach.distance
        self.speed = task.approach.speed
        self.travel = task.approach.distance + task.approach.overtravel
        start = task.approach.start
        self.start = config.controller.tare.duration if start is None else start
        self.moves = [
            (m.start, m.duration, np.array(m.displacement, dtype=float)) for m in task.moves
        ]

    def approach_offset(self, t: float) -> float:
        """Distance travelled along tcp z from the start pose [m]."""
        u = (t - self.start) / ACCELERATION_TIME
        return float(min(self.speed * ACCELERATION_TIME * minimum_jerk_integral(u), self.travel))

    def pose(self, t: float, approach_until: float | None = None) -> pin.SE3:
        """Programmed tcp pose ʷT_r at time t [s].

        Args:
            approach_until: the approach stops here (at contact) while the free-space moves
                go on (contour following); None: the whole path.
        """
        z = self.approach_offset(t if approach_until is None else min(t, approach_until))
        z -= self.distance
        T = self.T_w_goal * pin.SE3(np.eye(3), np.array([0.0, 0.0, z]))
        for start, duration, displacement in self.moves:
            s = minimum_jerk((t - start) / duration)
            if s > 0.0:
                T = T * pin.exp6(pin.Motion(s * displacement))
        return T


class ObjectEstimate:
    """Object displacement and velocity from the measurements (world frame): an α-β tracker.

    At each new measurement z (taken at t_m, dt after the previous one): predict
    p⁻ = p + v dt, then p = p⁻ + α (z − p⁻), v = v + β/dt (z − p⁻), with
    α = 1 − exp(−dt/τ) and β = α²/(2 − α) (Benedict-Bordner: the least noise for a given
    response to a change of velocity); a constant velocity is followed without lag. With
    `extrapolate`, the displacement at time t is p + v (t − t_m); without, p.
    """

    def __init__(self, config: TrackingConfig, extrapolate: bool) -> None:
        self.time_constant = config.filter_time_constant
        self.extrapolate = extrapolate
        self.time: float | None = None  # when the newest measurement was taken [s]
        self.position = np.zeros(3)
        self.velocity = np.zeros(3)

    def update(self, measurement: ObjectMeasurement) -> None:
        """Take a measurement (repeated ones, with the same timestamp, change nothing)."""
        if self.time is None:
            self.time, self.position = measurement.time, measurement.displacement.copy()
            return
        dt = measurement.time - self.time
        if dt <= 0.0:
            return
        alpha = 1.0 - math.exp(-dt / self.time_constant)
        beta = alpha * alpha / (2.0 - alpha)
        predicted = self.position + self.velocity * dt
        surprise = measurement.displacement - predicted
        self.position = predicted + alpha * surprise
        self.velocity = self.velocity + (beta / dt) * surprise
        self.time = measurement.time

    @property
    def rate(self) -> np.ndarray:
        """The velocity the estimate extrapolates with: zero without extrapolation [m/s]."""
        return self.velocity if self.extrapolate else np.zeros(3)

    def displacement(self, t: float) -> np.ndarray:
        """Estimated displacement at time t [m]."""
        if self.time is None:
            return np.zeros(3)
        return np.asarray(self.position + self.rate * (t - self.time))

    def age(self, t: float) -> float:
        """Age of the newest measurement at time t [s] (0 before the first)."""
        return 0.0 if self.time is None else t - self.time


@dataclass(frozen=True)
class MovingReference:
    """x_r(t) as known in one cycle: the programmed path, its approach held from contact on,
    moved by the object displacement estimated then (extrapolated with `velocity`).

    Immutable: a segment computes its knots from it after the controller has moved on.
    """

    reference: Reference
    approach_until: float | None
    displacement: np.ndarray  # at time `at`, world [m]
    velocity: np.ndarray  # world [m/s]
    at: float

    def pose(self, t: float) -> pin.SE3:
        """ʷT_r at time t [s]."""
        T = self.reference.pose(t, approach_until=self.approach_until)
        shift = self.displacement + self.velocity * (t - self.at)
        return pin.SE3(T.rotation, T.translation + shift)


def deviation(T_w_r: pin.SE3, T_w_d: pin.SE3) -> np.ndarray:
    """ʳx: the pose T_w_d relative to T_w_r, reference frame: (p [m], log₃ R [rad])."""
    relative = T_w_r.actInv(T_w_d)  # T_w_r⁻¹ T_w_d, in C++
    return np.concatenate((relative.translation, pin.log3(relative.rotation)))


def displaced(T_w_r: pin.SE3, modification: np.ndarray) -> pin.SE3:
    """The pose with deviation `modification` (p, φ) from T_w_r (inverse of `deviation`)."""
    return T_w_r * pin.SE3(pin.exp3(modification[3:]), modification[:3])
