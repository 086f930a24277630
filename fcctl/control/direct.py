"""Direct sensor control: the baseline the paper's §2 argues against.

Every interface cycle the force error on each controlled tcp axis becomes a motion increment
of the commanded pose, x_cmd(k+1) = x_cmd(k) + kp e(k) + ki Σe, which the robot gets as a
single target one period after it arrives: no desired pose, no prediction. The loop is
closed through the robot: its gain is the stiffness k from commanded position to force, its
delay the interface (latency and one period of execution) and the servo.

Tuning (when the config gives no gains): in continuous time the law is a velocity
v = (kp/T0) e + (ki/T0²) ∫e, the loop L(s) = k (kp/T0)(1 + ω_z/s)/s · e^{−sτ}. Its
crossover ω_c keeps the phase margin φ_m: 90° (integrator) − atan(ω_z/ω_c) − ω_c τ = φ_m,
with ω_z = r ω_c. The delay τ is the interface's, (latency_cycles + 1) T0 (the command
takes effect over the period after it arrives), plus the servo's low-frequency phase lag as
a delay: 3/ω_s for the PID's triple pole at ω_s = 2π bandwidth, 2ζ/ω_s for the PD. And ω_c
stays below `resonance_fraction` of the lowest natural frequency of the tool on the sensor
springs (flange held; from the tool's inertia and the sensor stiffness): the loop senses the
tool's ringing, weakly damped on a compliant sensor (a crossover of ω₁/5 is unstable with
the paper's tool at T0 = 2 ms). |L(jω_c)| = 1 then gives kp = ω_c T0 / (k √(1 + r²)) and
ki = kp r ω_c T0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from fcctl.config.models import ExperimentConfig, servo_time_constant

AXIS_INDEX = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class DirectGains:
    """Gains of the direct law per translational tcp axis (zero on axes it does not control).

    Attributes:
        kp: increment per force error [m/N].
        ki: increment per summed force error [m/N].
        stiffness: the stiffness k the gains were tuned for [N/m] (NaN off the axes).
        crossover: the tuned crossover ω_c [rad/s]; None if both gains were given.
        delay: the loop delay τ of the tuning [s].
    """

    kp: np.ndarray
    ki: np.ndarray
    stiffness: np.ndarray
    crossover: float | None
    delay: float


def servo_delay(config: ExperimentConfig) -> float:
    """Low-frequency phase lag of the joint servo as a delay [s]: 3/ω_s (PID, triple pole at
    ω_s) or 2ζ/ω_s (PD)."""
    servo = config.robot.servo
    factor = 3.0 if servo.type == "pid" else 2.0 * servo.damping_ratio
    return factor * servo_time_constant(config)


def tool_natural_frequency(mass_matrix: np.ndarray, stiffness: np.ndarray) -> float:
    """Lowest natural frequency of the tool on the sensor springs, flange held [rad/s].

    Args:
        mass_matrix: 6×6 spatial inertia of the tool about the sensor origin, sensor axes.
        stiffness: 6×6 sensor stiffness, sensor frame.
    """
    eigenvalues = np.linalg.eigvals(np.linalg.solve(mass_matrix, stiffness)).real
    return float(np.sqrt(eigenvalues.min()))


def tune(
    config: ExperimentConfig, compliance_tcp: np.ndarray, tool_frequency: float
) -> DirectGains:
    """Gains of `controller.direct`: those given, the others by the rule above.

    Args:
        config: the experiment (interface, servo and controller.direct).
        compliance_tcp: the controller's assumed 6×6 compliance at the tcp, tcp frame: 1/C_jj
            is the stiffness of axis j unless `direct.contact_stiffness` is given.
        tool_frequency: lowest natural frequency of the tool on the sensor [rad/s].
    """
    direct = config.controller.direct
    period = config.interface.period
    delay = (config.interface.latency_cycles + 1) * period + servo_delay(config)
    r = direct.zero_ratio
    phase = math.radians(90.0 - math.degrees(math.atan(r)) - direct.phase_margin)
    if direct.crossover is not None:
        crossover = direct.crossover
    else:
        crossover = min(phase / delay, direct.resonance_fraction * tool_frequency)
    kp, ki = np.zeros(3), np.zeros(3)
    stiffness = np.full(3, np.nan)
    for name in direct.axes:
        j = AXIS_INDEX[name]
        k = direct.contact_stiffness or 1.0 / float(compliance_tcp[j, j])
        stiffness[j] = k
        kp[j] = direct.kp if direct.kp is not None else crossover * period / (k * math.hypot(1, r))
        ki[j] = direct.ki if direct.ki is not None else kp[j] * r * crossover * period
    given = direct.kp is not None and direct.ki is not None
    return DirectGains(kp, ki, stiffness, None if given else crossover, delay)


class DirectLaw:
    """The PI increment law; its state is the summed error and the commanded offset."""

    def __init__(self, gains: DirectGains) -> None:
        self.gains = gains
        self.error_sum = np.zeros(3)  # Σe [N cycles]
        self.offset = np.zeros(3)  # x_cmd − x_r, tcp axes [m]

    def step(self, error: np.ndarray) -> np.ndarray:
        """Advance by one cycle with the force error e = f_d − f (tcp axes) [N]; returns the
        new offset of the commanded position from the reference [m]."""
        self.error_sum += error
        self.offset += self.gains.kp * error + self.gains.ki * self.error_sum
        return self.offset


class DirectContact:
    """Direct control in contact: the next commanded pose and its one- or two-knot segment.

    Args:
        law: the tuned increment law.
        axes: indices of the controlled translational tcp axes.
        period: interface period T0 [s].
        knot_delay: cycles from sending to execution (latency + 1): the target takes effect
            one period after it arrives; no prediction.
        increment: `execution: increment`: a second knot one more increment on gives the
            robot's interpolator the increment's rate.
    """

    def __init__(
        self, law: DirectLaw, axes: list[int], period: float, knot_delay: int, increment: bool
    ) -> None:
        self.law = law
        self.axes = axes
        self.period = period
        self.knot_delay = knot_delay
        self.increment = increment

    @property
    def gains(self) -> DirectGains:
        return self.law.gains

    def step(
        self,
        t: float,
        T_w_r: pin.SE3,
        T_w_a: pin.SE3,
        wrench_tcp: np.ndarray,
        w_d: np.ndarray,
        previous: pin.SE3,
    ) -> tuple[pin.SE3, list[pin.SE3], np.ndarray]:
        """The commanded pose x_r displaced by the integrated increments along the controlled
        tcp axes (the others hold the reference), and the segment's knots and times.

        Args:
            t: now [s]; T_w_r, T_w_a: reference and actual nominal tcp poses.
            wrench_tcp, w_d: measured and desired tcp wrench [N, N m].
            previous: the pose commanded in the previous cycle.
        """
        error = np.zeros(3)
        axes = self.axes
        error[axes] = (w_d[:3] - wrench_tcp[:3])[axes]
        offset_tcp = self.law.step(error)
        R_ra = T_w_r.rotation.T @ T_w_a.rotation
        T_w_d = pin.SE3(T_w_r.rotation, T_w_r.translation + T_w_r.rotation @ (R_ra @ offset_tcp))
        if self.increment:
            knots = [T_w_d, T_w_d * (previous.inverse() * T_w_d)]
            knot_times = t + self.period * np.array([self.knot_delay, self.knot_delay + 1])
        else:
            knots = [T_w_d]
            knot_times = np.array([t + self.knot_delay * self.period])
        return T_w_d, knots, knot_times
