"""Smooth motion profiles shared by the programmed path and the conveyor (on Python floats)."""

from __future__ import annotations


def minimum_jerk(s: float) -> float:
    """0 → 1 on s ∈ [0, 1] with zero velocity and acceleration at both ends."""
    if s <= 0.0:
        return 0.0
    if s >= 1.0:
        return 1.0
    if s > 0.5:  # f(s) = 1 − f(1 − s): evaluated this way it cannot round beyond 1
        u = 1.0 - s
        return 1.0 - u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
    return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))


def minimum_jerk_integral(u: float) -> float:
    """∫₀ᵘ minimum_jerk(s) ds, continued with slope 1 beyond u = 1: the distance covered
    while accelerating to unit speed with a minimum-jerk profile."""
    if u <= 0.0:
        return 0.0
    if u >= 1.0:
        return u - 0.5
    return u**4 * (2.5 + u * (-3.0 + u))
