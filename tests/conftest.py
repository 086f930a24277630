"""Shared fixtures: the shipped configs, and seeded random poses."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

REPO = Path(__file__).resolve().parent.parent
CONFIGS = REPO / "configs"


@pytest.fixture
def point_surface_path() -> Path:
    return CONFIGS / "paper" / "point_surface.yaml"


def random_poses(count: int, seed: int) -> list[pin.SE3]:
    """Uniformly random rotations (normalised Gaussian quaternions) with Gaussian translations,
    drawn from a seeded generator: ``pin.SE3.Random()`` draws from Eigen's own unseeded one, so
    a test built on it sees different poses on every run."""
    rng = np.random.default_rng(seed)
    quats = rng.normal(size=(count, 4))
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    return [
        pin.SE3(pin.Quaternion(q[0], q[1], q[2], q[3]).toRotationMatrix(), p)
        for q, p in zip(quats, rng.normal(size=(count, 3)), strict=True)
    ]
