"""Frame helpers: round trips and agreement with Pinocchio."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from fcctl.spatial import (
    deflection_to_se3,
    motion_transform,
    pose7,
    rotate_inverse,
    se3_to_deflection,
    wrench_transform,
)


def test_rotate_inverse_matches_pinocchio_rotations() -> None:
    rng = np.random.default_rng(0)
    poses = [pin.SE3.Random() for _ in range(50)]
    quats = np.array([pose7(T)[3:] for T in poses])
    vectors = rng.normal(size=(50, 3))
    expected = np.array([T.rotation.T @ v for T, v in zip(poses, vectors, strict=True)])
    np.testing.assert_allclose(rotate_inverse(quats, vectors), expected, atol=1e-14)


def test_deflection_round_trip() -> None:
    delta = np.array([1e-3, -2e-3, 0.5e-3, 2e-3, -1e-3, 3e-3])
    np.testing.assert_allclose(se3_to_deflection(deflection_to_se3(delta)), delta, atol=1e-16)


def test_wrench_and_motion_transforms_are_dual() -> None:
    """Power is frame-independent: (X* w)·ν_b = w·(X ν_b) with X* = X⁻ᵀ (twist/wrench)."""
    T = pin.SE3.Random()
    w_b = np.arange(1.0, 7.0)
    nu_b = np.array([0.3, -0.2, 0.1, 0.05, 0.02, -0.04])
    X, X_star = motion_transform(T), wrench_transform(T)
    np.testing.assert_allclose(X_star, np.linalg.inv(X).T, atol=1e-12)
    assert float((X_star @ w_b) @ (X @ nu_b)) == pytest.approx(float(w_b @ nu_b), rel=1e-12)
