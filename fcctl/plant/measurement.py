"""The sensor's electronics: what the controller gets of the true deflection every T0."""

from __future__ import annotations

import numpy as np

from fcctl.config.models import SensorConfig


class SensorReadout:
    """Bias, white noise, range limit, quantisation and unmeasured axes of the reading.

    A reading beyond the measurable range saturates at the range, as the hardware does, and is
    flagged per axis; the run counts and logs every saturated reading (never silent).
    Latency is applied by the caller, which reads the true deflection of an earlier step.
    """

    def __init__(self, config: SensorConfig, rng: np.random.Generator, readings: int) -> None:
        self.range = np.array(config.range, dtype=float)
        # All the run's noise drawn at once (one call instead of one per cycle; same stream).
        self.noise = rng.standard_normal((readings, 6)) * np.array(config.noise_std, dtype=float)
        self.count = 0
        self.bias = np.array(config.bias, dtype=float)
        self.quantum = np.array(config.quantization, dtype=float)
        self.quantized = self.quantum > 0.0
        self.bias_onset = config.bias_onset
        axes = ("x", "y", "z", "alpha", "beta", "gamma")
        self.measured = np.array([a in config.measured_axes for a in axes])

    def read(self, deflection: np.ndarray, time: float) -> tuple[np.ndarray, np.ndarray]:
        """Reading and per-axis saturation flags for a true deflection (p [m], φ [rad]) at
        `time` [s]."""
        raw = deflection + self.noise[self.count]
        if time >= self.bias_onset:
            raw = raw + self.bias
        self.count += 1
        saturated = np.abs(raw) > self.range
        reading = np.clip(raw, -self.range, self.range)
        q = self.quantized
        reading[q] = np.round(reading[q] / self.quantum[q]) * self.quantum[q]
        reading[~self.measured] = 0.0
        return reading, saturated
