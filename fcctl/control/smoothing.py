"""Smoothing of the desired pose, and the predictive segment that is its own future (§2).

The raw desired pose of (7)-(9) carries the sensor's noise and the tool's ringing. The
commanded pose approaches it by a first-order filter, x_d(k) = x_d(k−1) ⊕ g·(raw ⊖ x_d(k−1))
with g = 1 − exp(−T0/τ); for a stationary object the raw pose is maintained (§2), so the
segment is the filter's own response to it: consecutive segments join without the velocity
jumps a plain hold would cause at every cycle.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from fcctl.ports import LazyKnots


class PoseSmoothing:
    """First-order smoothing toward the raw desired pose, per interface cycle.

    Args:
        period: interface period T0 [s].
        time_constant: τ [s] (0: no smoothing).
        horizon: knots per segment H.
    """

    def __init__(self, period: float, time_constant: float, horizon: int) -> None:
        self.horizon = horizon
        self.gain = 1.0 if time_constant == 0.0 else float(1.0 - np.exp(-period / time_constant))
        self.keep = 1.0 - self.gain  # share of the remaining distance left after one cycle

    def step(self, previous: pin.SE3, raw: pin.SE3) -> pin.SE3:
        """One cycle of the filter on a pose (on the twist between the two)."""
        return previous * pin.exp6(self.gain * pin.log6(previous.inverse() * raw).vector)

    def step_deviation(self, previous: np.ndarray, raw: np.ndarray) -> np.ndarray:
        """One cycle of the filter on a deviation ʳx from the reference (p, φ)."""
        return np.asarray(previous + self.gain * (raw - previous))

    def segment(self, T_w_d: pin.SE3, raw: pin.SE3) -> LazyKnots:
        """Knots at t + i·T0 (i = 1..H): the smoothed pose T_w_d approaching `raw`."""
        twist = pin.log6(T_w_d.inverse() * raw).vector
        keep = self.keep
        return LazyKnots(self.horizon, lambda i: T_w_d * pin.exp6(twist * (1.0 - keep ** (i + 1))))
