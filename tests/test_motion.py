"""The minimum-jerk profile shared by the programmed path and the conveyor."""

from __future__ import annotations

import numpy as np
import pytest

from fcctl.motion import minimum_jerk, minimum_jerk_integral


def test_profile_boundaries_and_symmetry() -> None:
    assert minimum_jerk(0.0) == 0.0 and minimum_jerk(1.0) == 1.0 and minimum_jerk(0.5) == 0.5
    assert minimum_jerk(-1.0) == 0.0 and minimum_jerk(2.0) == 1.0
    s = np.linspace(0.0, 1.0, 101)
    values = np.array([minimum_jerk(x) for x in s])
    np.testing.assert_allclose(values + values[::-1], 1.0, atol=1e-15)
    slope = np.gradient(values, s)
    assert abs(slope[0]) < 1e-3 and abs(slope[-1]) < 1e-3  # starts and ends at rest


def test_the_profile_stays_within_zero_and_one_under_rounding() -> None:
    """10s³ − 15s⁴ + 6s⁵ evaluated as written rounds to 1 + 4e-16 just below s = 1 (found by
    the conveyor test: a speed beyond full speed); the mirrored evaluation cannot."""
    s = np.concatenate((1.0 - np.geomspace(1e-16, 1e-3, 2000), np.geomspace(1e-16, 1e-3, 2000)))
    values = np.array([minimum_jerk(x) for x in s])
    assert values.min() >= 0.0 and values.max() <= 1.0


def test_the_integral_is_the_integral() -> None:
    u = np.linspace(-0.2, 1.5, 1701)
    integral = np.array([minimum_jerk_integral(x) for x in u])
    np.testing.assert_allclose(
        np.gradient(integral, u)[5:-5], [minimum_jerk(x) for x in u[5:-5]], atol=1e-5
    )
    assert minimum_jerk_integral(1.0) == pytest.approx(0.5)  # half the time at full speed
    assert minimum_jerk_integral(2.0) == pytest.approx(1.5)
