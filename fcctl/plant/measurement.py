"""What the controller gets of the plant: the force sensor's reading of its deflection every T0,
and a vision / distance measurement of the object position (§2: delayed, at its own rate)."""

from __future__ import annotations

import numpy as np

from fcctl.config.models import SensorConfig, TrackingConfig
from fcctl.ports import ObjectMeasurement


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
        self.all_measured = bool(self.measured.all())
        self.all_quantized = bool(self.quantized.all())
        self.any_quantized = bool(self.quantized.any())

    def read(self, deflection: np.ndarray, time: float) -> tuple[np.ndarray, np.ndarray]:
        """Reading and per-axis saturation flags for a true deflection (p [m], φ [rad]) at
        `time` [s]."""
        reading = deflection + self.noise[self.count]
        if time >= self.bias_onset:
            reading += self.bias
        self.count += 1
        saturated = np.abs(reading) > self.range
        if np.logical_or.reduce(saturated):  # the hardware's reading stops at the range
            np.clip(reading, -self.range, self.range, out=reading)
        if self.all_quantized:  # rint: round half to even, as np.round
            reading = np.rint(reading / self.quantum) * self.quantum
        elif self.any_quantized:
            q = self.quantized
            reading[q] = np.rint(reading[q] / self.quantum[q]) * self.quantum[q]
        if not self.all_measured:
            reading[~self.measured] = 0.0
        return reading, saturated


class ObjectTracker:
    """Vision or distance sensor (§2): the object displacement every `period`, `delay` late.

    At controller time t the newest measurement is the one taken at the last multiple of
    `period` not after t − delay (the first, at t = 0, before that). Its value is the true
    displacement at that instant plus white noise drawn for the whole run at once.
    """

    def __init__(
        self, config: TrackingConfig, step: float, duration: float, rng: np.random.Generator
    ) -> None:
        self.period = config.period
        self.delay = config.delay
        self.step = step
        count = int(np.floor(duration / config.period + 1e-9)) + 1
        self.noise = rng.standard_normal((count, 3)) * config.noise_std

    def read(self, t: float, positions: np.ndarray, origin: np.ndarray) -> ObjectMeasurement:
        """The newest measurement at time t [s], from the object positions recorded at every
        plant step up to now (`positions[i]` at i·step, world [m]) and its start `origin`."""
        j = max(0, int(np.floor((t - self.delay) / self.period + 1e-9)))
        taken = j * self.period
        i = min(round(taken / self.step), len(positions) - 1)
        return ObjectMeasurement(taken, positions[i] - origin + self.noise[j])
