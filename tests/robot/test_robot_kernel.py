"""The compiled robot kernel (fcctl._sim.Robot) against its Python reference: inverse
kinematics, knot tangents and the planned servo steps of an interface period."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from fcctl.config import load_experiment
from fcctl.experiment.world import SimulatedWorld
from fcctl.robot.inner_loop import PythonRobotKernel, compiled_robot_kernel


def _kernels(overrides: list[str]) -> tuple[SimulatedWorld, PythonRobotKernel, object]:
    setup = SimulatedWorld(load_experiment(None, overrides).config)
    inner = setup.inner
    args = (inner.kin, setup.servo, inner.period, inner.step, inner.steps_per_tick, setup.q0)
    return setup, PythonRobotKernel(*args), compiled_robot_kernel(*args)


def _targets(setup: SimulatedWorld, count: int, seed: int) -> list[pin.SE3]:
    """Poses around the start pose: up to 5 cm and 0.1 rad away."""
    rng = np.random.default_rng(seed)
    start = setup.inner.kin.tcp_pose(setup.q0)
    return [
        start * pin.exp6(np.concatenate((rng.uniform(-0.05, 0.05, 3), rng.uniform(-0.1, 0.1, 3))))
        for _ in range(count)
    ]


def test_inverse_kinematics_agrees_and_reaches_the_target() -> None:
    setup, reference, compiled = _kernels([])
    for target in _targets(setup, 30, seed=1):
        ok_a, q_a = reference.inverse(target.homogeneous, setup.q0, 1e-10, 50)
        ok_b, q_b = compiled.inverse(target.homogeneous, setup.q0, 1e-10, 50)
        assert ok_a and ok_b
        np.testing.assert_allclose(q_b, q_a, rtol=0, atol=1e-12)
        reached = setup.inner.kin.tcp_pose(q_b)
        assert np.abs(pin.log6(reached.inverse() * target).vector).max() < 1e-9


def test_an_unreachable_target_is_reported_by_both() -> None:
    setup, reference, compiled = _kernels([])
    far = setup.inner.kin.tcp_pose(setup.q0)
    far.translation = far.translation + np.array([5.0, 0.0, 0.0])  # 5 m beyond the reach
    for kernel in (reference, compiled):
        converged, _ = kernel.inverse(far.homogeneous, setup.q0, 1e-10, 50)
        assert not converged


def test_knot_velocities_agree_and_follow_the_segment() -> None:
    """The tangent at a knot, mapped through the tcp Jacobian, moves the tcp along the
    central difference of its neighbours (checked by a finite step of q)."""
    setup, reference, compiled = _kernels([])
    kin = setup.inner.kin
    before, at, after = _targets(setup, 3, seed=2)
    ok, q_i = compiled.inverse(at.homogeneous, setup.q0, 1e-10, 50)
    assert ok
    for first in (True, False):
        args = (q_i, before.homogeneous, at.homogeneous, after.homogeneous, 0.02, first)
        v_a, v_b = reference.knot_velocity(*args), compiled.knot_velocity(*args)
        np.testing.assert_allclose(v_b, v_a, rtol=1e-10, atol=1e-12)
        twist = pin.log6(at.inverse() * after).vector
        if not first:
            twist = twist + pin.log6(before.inverse() * at).vector
        np.testing.assert_allclose(kin.tcp_jacobian_local(q_i) @ v_b, twist / 0.02, atol=1e-9)


@pytest.mark.parametrize("feedforward", [True, False])
def test_the_planned_period_agrees(feedforward) -> None:
    """Two successive replans (the second from inside the first period) give the same
    Hermite coefficients, command rows, feed-forward and command torques; the plan starts
    at the command where the last one was left (C¹) and ends on the target."""
    setup, reference, compiled = _kernels([f"robot.servo.feedforward={str(feedforward).lower()}"])
    rng = np.random.default_rng(3)
    n = len(setup.q0)
    for s in (0.0, 0.01):
        target = setup.q0 + rng.uniform(-1e-3, 1e-3, n)
        v_target = rng.uniform(-0.05, 0.05, n)
        tau_contact = rng.uniform(-10.0, 10.0, n)
        before = compiled.plan.copy()
        for kernel in (reference, compiled):
            kernel.replan(s, target, v_target, tau_contact)
        for name in ("coeffs", "plan", "feedforward", "command_torque"):
            np.testing.assert_allclose(
                getattr(compiled, name), getattr(reference, name), rtol=1e-12, atol=1e-9
            )
        plan = compiled.plan
        if s == 0.01:  # continues from the end of the previous period's plan
            np.testing.assert_allclose(plan[0, :2], before[-1, :2], atol=1e-12)
        np.testing.assert_allclose(plan[-1, 0], target, atol=1e-12)
        np.testing.assert_allclose(plan[-1, 1], v_target, atol=1e-9)
        if feedforward:  # RNEA of the payload model: the gravity of a 1 t arm
            assert np.abs(compiled.feedforward).max() > 100.0
        else:  # only the contact feed-forward is left
            np.testing.assert_allclose(compiled.feedforward, np.tile(tau_contact, (10, 1)))
