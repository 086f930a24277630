"""Seeded random but valid stage records for the log tests."""

from __future__ import annotations

import numpy as np
import pytest

from fcctl.signals import StageRecord
from fcctl.status import FAILED

JOINTS = ("joint_a1", "joint_a2", "joint_a3", "joint_a4", "joint_a5", "joint_a6")


def unit_poses(rng: np.random.Generator, *shape: int) -> np.ndarray:
    """Poses (x, y, z, qx, qy, qz, qw) [m] with random unit quaternions."""
    pose = np.empty((*shape, 7))
    pose[..., :3] = rng.normal(scale=0.5, size=(*shape, 3))
    q = rng.normal(size=(*shape, 4))
    pose[..., 3:] = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return pose


def random_record(
    seed: int = 0, n_c: int = 120, n_p: int = 1200, groups: frozenset[str] = frozenset()
) -> StageRecord:
    """A record with every field random but valid: unit quaternions, increasing times; the
    optional §2 `groups` recorded too.

    Times start off zero and have jittered steps so that the ns rounding is exercised.
    """
    rng = np.random.default_rng(seed)
    record = StageRecord.allocate("4.3", JOINTS, n_c, n_p, groups)
    record.controller_time[:] = 0.25 + np.arange(n_c) * 0.010 + rng.uniform(0, 1e-4, n_c)
    record.plant_time[:] = 0.25 + np.arange(n_p) * 0.001 + rng.uniform(0, 1e-5, n_p)
    for name in ("reference_pose", "desired_pose", "actual_pose", "measured_deflection"):
        getattr(record, name)[:] = unit_poses(rng, n_c)
    record.tcp_pose[:] = unit_poses(rng, n_p)
    for name in (
        "measured_wrench_tcp",
        "desired_wrench_tcp",
        "phi0",
        "measured_rotation_tcp",
        "object_rotation",
        "contact_wrench_tcp",
        "joint_position",
        "joint_velocity",
        "joint_effort",
    ):
        array = getattr(record, name)
        array[:] = rng.normal(scale=100.0, size=array.shape)
    record.saturated[:] = rng.random((n_c, 6)) < 0.3
    record.phase[:] = rng.integers(0, 4, n_c)
    record.contact_detected[:] = rng.random(n_c) < 0.5
    record.delta[:] = rng.random(n_c)
    record.condition_torque[:] = rng.random(n_c)
    record.condition_orientation[:] = rng.random(n_c)
    record.object_rotation_std[:] = rng.random(n_c) * 1e-3
    record.deflection[:] = rng.normal(scale=1e-3, size=(n_p, 6))
    if "interface" in groups:
        record.packet_status[:] = rng.integers(0, 3, n_c)
        record.segment_age[:] = rng.uniform(-1.0, 0.1, n_c)
        record.starved[:] = rng.random(n_c) < 0.2
    if "object" in groups:
        record.object_pose[:] = unit_poses(rng, n_p)
    for name in (
        "object_measured",
        "object_measurement_age",
        "object_estimate",
        "object_velocity_estimate",
        "explicit_modification",
        "impedance_modification",
        "nominal_wrench_tcp",
        "feedforward_wrench",
        "feedforward_torque",
    ):
        array = getattr(record, name)
        array[:] = rng.normal(scale=1e-2, size=array.shape)
    return record


@pytest.fixture
def record() -> StageRecord:
    return random_record()


@pytest.fixture
def failed_record() -> StageRecord:
    """A run that diverged: non-finite values in the last samples, status FAILED."""
    record = random_record(seed=7, n_c=30, n_p=300)
    record.status, record.message = FAILED, "t = 0.5400 s: tcp_pose: not finite (ü)"
    record.tcp_pose[-1] = np.nan
    record.contact_wrench_tcp[-2:] = np.inf
    record.delta[-1] = -np.inf
    return record
