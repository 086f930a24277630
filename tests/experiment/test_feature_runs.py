"""The paper's §2 on real runs of the shipped configs: the interface in time constants, direct
control and its tuning, moving objects with and without extrapolation, force feed-forward,
and the impedance trade-off. Reference values from the closed forms in the docstrings."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from fcctl.config import load_experiment
from fcctl.config.models import servo_time_constant
from fcctl.control.direct import servo_delay, tool_natural_frequency
from fcctl.experiment.run_dir import measure_stage
from fcctl.model.arm import MountGeometry
from fcctl.plant.multibody import sensor_stiffness

FEATURES = Path(__file__).resolve().parents[2] / "configs" / "section2"


@pytest.mark.parametrize(
    ("period", "cycles"), [(0.002, 40), (0.004, 20), (0.010, 8), (0.012, 7), (0.020, 4)]
)
def test_the_segment_in_servo_time_constants_becomes_whole_cycles(period, cycles) -> None:
    """6 τ with τ = 1/(2π 12 Hz) = 13.26 ms is 79.6 ms: ⌈79.6 ms / T0⌉ cycles."""
    config = load_experiment(FEATURES / "pressing.yaml", [f"interface.period={period}"]).config
    assert servo_time_constant(config) == pytest.approx(1 / (2 * math.pi * 12.0))
    assert config.interface.horizon_cycles == cycles == math.ceil(6 * 0.0132629 / period)


def test_the_shipped_4_and_12_ms_interfaces_keep_the_segment_length() -> None:
    for name, cycles in (("interface_4ms.yaml", 20), ("interface_12ms.yaml", 7)):
        config = load_experiment(FEATURES / name).config
        assert config.interface.horizon_cycles == cycles
        _, metrics = measure_stage(
            config.model_copy(update={"task": config.task.model_copy(update={"duration": 2.0})})
        )
        assert metrics["status"] == "complete" and metrics["interface"]["starved_ticks"] == 0


@pytest.mark.parametrize("period", [0.002, 0.010, 0.020])
def test_direct_gains_follow_the_tuning_rule(period) -> None:
    """ω_c = min((90° − atan 0.25 − 45°) / τ, ω₁/8), τ = 2 T0 + 3/(2π 12 Hz);
    kp = ω_c T0 / (k √(1 + 0.25²)), ki = kp 0.25 ω_c T0 with k = 2.02e5 N/m."""
    config = load_experiment(
        FEATURES / "direct.yaml", [f"interface.period={period}", "task.duration=1.0"]
    ).config
    _, metrics = measure_stage(config)
    delay = 2 * period + 3 / (2 * math.pi * 12.0)
    assert servo_delay(config) == pytest.approx(3 / (2 * math.pi * 12.0))
    mount = MountGeometry.from_config(config)
    omega_1 = tool_natural_frequency(mount.tool_inertia.matrix(), sensor_stiffness(config))
    assert omega_1 / (2 * math.pi) == pytest.approx(11.91, abs=0.01)  # the tool's first mode
    crossover = min(math.radians(90 - math.degrees(math.atan(0.25)) - 45) / delay, omega_1 / 8)
    direct = metrics["direct"]
    assert direct["crossover_rad_s"] == pytest.approx(crossover)
    kp = crossover * period / (2.02e5 * math.hypot(1, 0.25))
    assert direct["kp_m_per_N"] == pytest.approx(kp)
    assert direct["ki_m_per_N"] == pytest.approx(kp * 0.25 * crossover * period)
    # at 2 ms the tool's mode limits (9.35 rad/s), at 20 ms the delay (6.7 rad/s)
    assert (crossover == omega_1 / 8) == (period == 0.002)


def test_direct_control_holds_the_force_and_has_no_desired_pose_to_compensate() -> None:
    """The baseline presses 100 N within 1 % at T0 = 10 ms; a §4 stage is refused."""
    _, metrics = measure_stage(load_experiment(FEATURES / "direct.yaml").config)
    assert abs(metrics["normal_force_final_error"]) < 0.01
    assert metrics["force_error_rms_N"] < 2.0
    with pytest.raises(Exception, match="direct controller computes none"):
        load_experiment(FEATURES / "direct.yaml", ["controller.stage=4.3"])


@pytest.fixture(scope="module")
def conveyor() -> dict[str, dict]:
    """The conveyor at constant speed, the measurement 60 ms late: extrapolated or held."""
    out = {}
    for name, extra in (("extrapolated", []), ("held", ["controller.extrapolation=none"])):
        config = load_experiment(FEATURES / "conveyor.yaml", ["tracking.delay=0.06", *extra]).config
        out[name] = measure_stage(config)[1]
    return out


def test_extrapolating_the_deviation_keeps_the_force_on_a_moving_car_body(conveyor) -> None:
    """§2: with the reference and the deviation extrapolated over the measurement's age and
    the segment, the force error while the car body moves is a third of the held one."""
    extrapolated, held = conveyor["extrapolated"], conveyor["held"]
    assert extrapolated["object_travel_mm"] > 250.0  # 2.8 s at 0.1 m/s
    assert extrapolated["force_error_rms_N"] < held["force_error_rms_N"] / 2.5
    assert extrapolated["tool_slip_mm"] < held["tool_slip_mm"] / 3.0


def test_without_extrapolation_the_estimate_lags_by_speed_times_age(conveyor) -> None:
    """Held, the reference is the newest measurement: 60-70 ms old (taken every 20 ms, read
    every 10 ms), at 0.1 m/s 6-7 mm behind
    (RMS over the run, ramps and stand-still included: some mm); extrapolated, the α-β
    tracker follows a constant velocity without lag (its error is the speed-up)."""
    assert conveyor["held"]["tracking_error_rms_mm"] > 4.0
    assert conveyor["extrapolated"]["tracking_error_rms_mm"] < 1.0
    # The oldest a held measurement gets: it arrives tracking.delay = 60 ms after it is taken
    # and is replaced by the next one tracking.period = 20 ms later; the controller reads it
    # every interface.period = 10 ms, the last time one cycle before the next arrives.
    assert conveyor["held"]["measurement_age_max_s"] == pytest.approx(0.06 + 0.02 - 0.01)


@pytest.mark.parametrize(("feedforward", "servo"), [(True, "pd"), (False, "pd"), (False, "pid")])
def test_force_feedforward_removes_the_pose_error_of_a_finite_stiffness_servo(
    feedforward, servo
) -> None:
    """§2.1, 1 kN: a PD servo stands ≈ f / K_servo short of x_d and the force with it
    (f = f_d / (1 + 1/(C K))); with fd and τcd = Jᵀ fd the error is gone; an integrating
    servo removes it without feed-forward. The sensor stays in range."""
    config = load_experiment(
        FEATURES / "feedforward.yaml",
        [f"controller.force_feedforward={str(feedforward).lower()}", f"robot.servo.type={servo}"],
    ).config
    _, metrics = measure_stage(config)
    assert metrics["saturated_readings"] == 0
    if feedforward or servo == "pid":
        assert abs(metrics["pose_error_final_mm"]) < 0.05
        assert abs(metrics["normal_force_final_error"]) < 0.02
    else:
        assert metrics["pose_error_final_mm"] < -1.0
        assert metrics["normal_force_final_error"] < -0.3


def test_impedance_trades_force_error_for_path_deviation() -> None:
    """§2.2 over the step: K = 3 gives up a third of the path deviation of explicit force
    control (x_d = x_e / K) and pays with a larger force error; D with K = 1 changes the
    path little and the force at the step."""

    def run(*overrides: str) -> dict:
        return measure_stage(
            load_experiment(FEATURES / "contour_step.yaml", list(overrides)).config
        )[1]

    explicit = run()
    stiff = run(
        "controller.impedance.enabled=true", "controller.impedance.stiffness=[1, 1, 3, 1, 1, 1]"
    )
    damped = run(
        "controller.impedance.enabled=true", "controller.impedance.damping=[0, 0, 0.2, 0, 0, 0]"
    )
    assert stiff["path_deviation_rms_mm"] < 0.5 * explicit["path_deviation_rms_mm"]
    assert stiff["force_error_rms_N"] > 2.0 * explicit["force_error_rms_N"]
    assert damped["path_deviation_rms_mm"] == pytest.approx(
        explicit["path_deviation_rms_mm"], rel=0.05
    )
    # D: eq. (2) weights the rate of the modification over the horizon of explicit control's
    # own prediction; over an infinite horizon min ∫ (K u − x_e)² + (D u̇)² is the two-sided
    # exponential smoother of x_e/K, time constant τ = D/K = 0.2 s. The modification starts
    # rising ahead of the edge (5 mm at 20 mm/s: 0.25 s), so the peak force error comes down,
    # by well over the 5 % band. It cannot come down to nothing: even smoothing the true
    # surface (0.5 mm cubic over 0.25 s) with τ = 0.2 s leaves 0.14 mm at the edge's ends,
    # 33 N at 230 N/mm.
    assert 30.0 < damped["force_error_max_N"] < 0.85 * explicit["force_error_max_N"]
    assert explicit["force_error_max_N"] > 30.0  # the step is felt: 0.5 mm at 230 N/mm, lagged
