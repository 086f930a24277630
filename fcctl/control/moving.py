"""Force control against a moving reference: a tracked object, contour following, impedance.

§2: "With moving objects or contour following we propose extrapolation, preferably of the
deviation of the computed desired pose from the reference pose." The reference x_r moves (the
programmed path, the approach held from contact on, shifted by the object displacement the
controller estimates); the smoothing acts on the deviation ʳx = x_d ⊖ x_r, and the segment's
knots are the reference at their time (extrapolated; held without extrapolation) displaced by
the deviation's own future. With impedance (§2.2), (1)-(3) turn that future into ʳx_d(k..k+n)
and adapt the desired wrench.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from fcctl.control.impedance import ImpedanceAdaptation
from fcctl.control.reference import (
    MovingReference,
    ObjectEstimate,
    Reference,
    deviation,
    displaced,
)
from fcctl.control.smoothing import PoseSmoothing
from fcctl.ports import LazyKnots, ObjectMeasurement


@dataclass(frozen=True)
class MovingDecision:
    """A cycle in contact against a moving reference.

    Attributes:
        desired_pose: x_d now.
        knots: the segment's poses at t + i·T0.
        desired_wrench_tcp: f_d after the impedance adaptation (before it without).
        explicit_modification: ʳx_e(k) (§2.2); None without impedance.
        modification: ʳx_d(k) (§2.2); None without impedance.
    """

    desired_pose: pin.SE3
    knots: LazyKnots
    desired_wrench_tcp: np.ndarray
    explicit_modification: np.ndarray | None
    modification: np.ndarray | None


class MovingContact:
    """The moving reference as the controller knows it, and the deviation it controls.

    Args:
        reference: the programmed path.
        smoothing: the desired pose's smoothing (its gain and horizon).
        period: interface period T0 [s].
        extrapolate: `controller.extrapolation: deviation`, the object's motion carried
            forward with its estimated velocity; otherwise held where it was measured last.
        tracking: the object estimate of a tracked object, or None.
        impedance: the §2.2 adaptation, or None.
        stiffness_tcp: the assumed stiffness per DOF alone, 6×6 diagonal (f_d from ʳx_d).
    """

    def __init__(
        self,
        reference: Reference,
        smoothing: PoseSmoothing,
        period: float,
        extrapolate: bool,
        tracking: ObjectEstimate | None,
        impedance: ImpedanceAdaptation | None,
        stiffness_tcp: np.ndarray,
    ) -> None:
        self.reference = reference
        self.smoothing = smoothing
        self.period = period
        self.extrapolate = extrapolate
        self.tracking = tracking
        self.impedance = impedance
        self.stiffness_tcp = stiffness_tcp
        self.deviation: np.ndarray | None = None  # smoothed ʳx (p, φ)
        self.modification = np.zeros(6)  # §2.2: ʳx_d(k−1), the past value of (1)-(3)

    def measure(self, measurement: ObjectMeasurement | None) -> None:
        """Take the newest object measurement into the estimate (tracking only)."""
        if self.tracking is not None and measurement is not None:
            self.tracking.update(measurement)

    def frame(self, t: float, contact_time: float | None) -> MovingReference:
        """x_r as known in this cycle: the path (approach held from contact on), moved with
        the object displacement estimated now and, with extrapolation, its velocity."""
        if self.tracking is None:
            shift, velocity = np.zeros(3), np.zeros(3)
        else:
            shift, velocity = self.tracking.displacement(t), self.tracking.rate.copy()
        return MovingReference(self.reference, contact_time, shift, velocity, t)

    def free_path(self, frame: MovingReference) -> MovingReference:
        """The path the free-space segment predicts: extrapolated, or with the object held
        where it was measured last."""
        if self.extrapolate:
            return frame
        return MovingReference(
            frame.reference, frame.approach_until, frame.displacement, np.zeros(3), frame.at
        )

    def contact(
        self,
        t: float,
        frame: MovingReference,
        T_w_r: pin.SE3,
        raw: pin.SE3,
        w_d: np.ndarray,
        T_w_a: pin.SE3,
        compensated: Callable[[np.ndarray], np.ndarray],
    ) -> MovingDecision:
        """Desired pose and segment against the moving reference (§2, §2.2).

        The compensation (28)-(30) (`compensated`, on a deviation) revises the smoothed
        deviation as it revises the pose of a stationary reference.
        """
        previous = self.deviation if self.deviation is not None else np.zeros(6)
        explicit = compensated(self.smoothing.step_deviation(previous, deviation(T_w_r, raw)))
        target = compensated(deviation(T_w_r, raw))
        self.deviation = explicit
        period, keep = self.period, self.smoothing.keep
        horizon = self.smoothing.horizon
        if self.impedance is not None:
            last = self.impedance.size - 1
            share = 1.0 - keep ** np.arange(last + 1)
            future = explicit[:, None] + share[None, :] * (target - explicit)[:, None]
            plan = self.impedance.solve(future, self.modification)
            now = plan[:, 0].copy()
            self.modification = now
            R_ra = T_w_r.rotation.T @ T_w_a.rotation  # reference → tcp axes (≈ I in contact)
            change = plan[:, 0] - explicit
            w_d = w_d + self.stiffness_tcp @ np.concatenate(
                (R_ra.T @ change[:3], R_ra.T @ change[3:])
            )

            def modification(i: int) -> np.ndarray:
                return np.asarray(plan[:, min(i, last)])
        else:
            now = explicit

            def modification(i: int) -> np.ndarray:
                return np.asarray(explicit + (1.0 - keep**i) * (target - explicit))

        if self.extrapolate:
            knots = LazyKnots(
                horizon, lambda i: displaced(frame.pose(t + (i + 1) * period), modification(i + 1))
            )
        else:  # the desired pose held over the segment (§2: as for a stationary object)
            knots = LazyKnots(horizon, lambda i: displaced(T_w_r, modification(i + 1)))
        with_impedance = self.impedance is not None
        return MovingDecision(
            displaced(T_w_r, now),
            knots,
            w_d,
            explicit if with_impedance else None,
            now if with_impedance else None,
        )
