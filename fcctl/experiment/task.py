"""The programmed task: reference pose x_r(t) of the tcp (tare, approach, free-space moves)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from fcctl.config.models import ExperimentConfig
from fcctl.motion import minimum_jerk, minimum_jerk_integral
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
