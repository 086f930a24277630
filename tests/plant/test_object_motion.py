"""The object in the plant: the conveyor's speed profiles, the surface step, the tracking
sensor."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fcctl.config.models import ContactConfig, ConveyorConfig, SurfaceStepConfig, TrackingConfig
from fcctl.plant.contact import Contact, ObjectState
from fcctl.plant.measurement import ObjectTracker
from fcctl.plant.profiles import ConveyorProfile, SurfaceStep


@settings(max_examples=15, deadline=None)
@given(
    profile=st.sampled_from(["constant", "stop_and_go"]),
    ramp=st.one_of(st.just(0.0), st.floats(0.05, 0.3)),
    run_extra=st.floats(0.05, 1.0),
    stop=st.floats(0.05, 1.0),
    start=st.floats(0.0, 1.0),
)
def test_distance_is_the_integral_of_the_speed(profile, ramp, run_extra, stop, start) -> None:
    """∫σ dt by the trapezoidal rule against the closed form; σ in [0, 1], and continuous
    with ramps (minimum jerk: at most 1.875/ramp per second)."""
    config = ConveyorConfig(
        velocity=(0.1, 0.0, 0.0),
        profile=profile,
        start=start,
        ramp_duration=ramp,
        run_duration=2 * ramp + run_extra,
        stop_duration=stop,
    )
    conveyor = ConveyorProfile(config)
    t = np.linspace(0.0, 4.0, 8001)
    dt = t[1] - t[0]
    speed = np.array([conveyor.speed(x) for x in t])
    distance = np.array([conveyor.distance(x) for x in t])
    integral = np.concatenate(([0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * dt)))
    jumps = int(np.count_nonzero(np.abs(np.diff(speed)) > 0.5))  # without ramps: dt/2 each
    np.testing.assert_allclose(distance, integral, atol=1e-6 + (jumps + 1) * dt)
    assert speed.min() >= 0.0 and speed.max() <= 1.0
    if ramp > 0.0:
        assert jumps == 0
        assert np.abs(np.diff(speed)).max() <= dt * 1.875 / ramp * 1.001


def test_stop_and_go_stands_still_and_moves_in_cycles() -> None:
    conveyor = ConveyorProfile(
        ConveyorConfig(
            velocity=(0.1, 0.0, 0.0),
            profile="stop_and_go",
            start=1.0,
            ramp_duration=0.2,
            run_duration=0.8,
            stop_duration=0.4,
        )
    )
    assert conveyor.speed(1.5) == 1.0 and conveyor.speed(1.9) == 0.0 and conveyor.speed(2.5) == 1.0
    # one cycle covers run − ramp at full speed: 0.6 s → 60 mm at 0.1 m/s
    assert conveyor.distance(2.2) == pytest.approx(0.6) and conveyor.distance(3.4) == pytest.approx(
        1.2
    )


def test_surface_step_height_and_slope() -> None:
    step = SurfaceStep(SurfaceStepConfig(height=5e-4, position=0.03, width=0.005, axis="y"))
    assert step.height_and_slope(0.0) == (0.0, 0.0)
    assert step.height_and_slope(0.04) == (5e-4, 0.0)
    h, slope = step.height_and_slope(0.0325)  # the middle of the edge: half, steepest
    assert h == pytest.approx(2.5e-4) and slope == pytest.approx(1.5 * 5e-4 / 0.005)
    u = np.linspace(0.029, 0.036, 7001)
    heights = np.array([step.height_and_slope(x)[0] for x in u])
    slopes = np.array([step.height_and_slope(x)[1] for x in u])
    np.testing.assert_allclose(np.gradient(heights, u), slopes, atol=1e-3 * slopes.max())


def test_a_steep_step_is_refused() -> None:
    with pytest.raises(ValueError, match="too steep"):
        SurfaceStepConfig(height=0.004, position=0.0, width=0.005)


class _Tip:
    """A frame velocity of zero for `Contact.update` (the tool at rest)."""


def test_the_step_force_is_the_gradient_of_the_contact_potential(monkeypatch) -> None:
    """A tip at rest on the edge: the tangential force equals −∂V/∂u of the stored energy
    V = ½ k (pen + h(u))² (central differences): the step adds no energy source."""
    config = ContactConfig(
        type="point_surface",
        damping=0.0,
        friction={"coefficient": 0.0},
        surface_step=SurfaceStepConfig(height=5e-4, position=0.0, width=0.005, axis="y"),
        object={"stiffness": None},
    )
    obj = ObjectState(config, pin.SE3.Identity())
    contact = Contact(config, obj)
    monkeypatch.setattr(pin, "getFrameVelocity", lambda *args: pin.Motion.Zero())
    p = np.array([0.0, 0.002, 1e-5])  # 40 % up the edge, 10 µm into the surface
    tip = pin.SE3(np.eye(3), p)
    assert contact.update(tip, None, None, 0)
    eps = 1e-7

    def energy(y: float) -> float:
        return contact.energy(np.array([0.0, y, p[2]]), np.eye(3))

    force_y = -(energy(p[1] + eps) - energy(p[1] - eps)) / (2 * eps)
    up = np.array([0.0, 0.0, eps])
    force_z = -(contact.energy(p + up, np.eye(3)) - contact.energy(p - up, np.eye(3))) / (2 * eps)
    np.testing.assert_allclose(contact.wrench[1], force_y, rtol=1e-6)
    np.testing.assert_allclose(contact.wrench[2], force_z, rtol=1e-6)


def test_the_tracker_delivers_the_delayed_measurement_of_its_grid() -> None:
    """Measurements every 20 ms, 60 ms late: at t = 0.1 s the newest was taken at 0.04 s."""
    step = 0.001
    tracker = ObjectTracker(
        TrackingConfig(enabled=True, period=0.02, delay=0.06), step, 1.0, np.random.default_rng(0)
    )
    positions = np.outer(np.arange(101) * step, [0.1, 0.0, 0.0])  # 0.1 m/s along x
    measurement = tracker.read(0.1, positions, positions[0])
    assert measurement.time == pytest.approx(0.04)
    np.testing.assert_allclose(measurement.displacement, [0.004, 0.0, 0.0])
    assert tracker.read(0.03, positions[:31], positions[0]).time == 0.0  # none yet: the first
