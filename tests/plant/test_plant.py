"""The ground-truth plant: statics of the sensor spring, step convergence, passivity, the
friction cone."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from fcctl.config import load_experiment
from fcctl.experiment.runner import run_stage
from fcctl.experiment.world import SimulatedWorld
from fcctl.spatial import skew

IDEAL = ["robot.mode=ideal", "sensor.noise_std=[0,0,0,0,0,0]", "sensor.quantization=[0,0,0,0,0,0]"]


def _settle(setup: SimulatedWorld, seconds: float) -> None:
    plant = setup.plant
    hold = np.stack((setup.q0, np.zeros(6), np.zeros(6)))
    for _ in range(round(seconds / setup.config.plant.step)):
        plant.step(np.zeros(6), hold)


ENGINES = pytest.mark.parametrize("engine", ["compiled", "python"])


@pytest.mark.parametrize("gravity", [(0, 0, -9.81), (9.81, 0, 0), (0, -9.81, 0), (5, 5, 5)])
@pytest.mark.parametrize("stiffer", [1.0, 10.0])
@ENGINES
def test_static_deflection_is_compliance_times_wrench(gravity, stiffer, engine) -> None:
    """The tool settles (dynamically, from zero deflection) where δ = C_s w, with w the wrench
    that acts at the sensor: the tool's weight f = m ˢR_w g at its centre of mass, which the
    deflection has moved to ˢT_s'·c. What remains is the linearisation of the rotation
    (Jlog₃ ≈ I), second order: bounded by |φ|."""
    loaded = load_experiment(
        None,
        [
            *IDEAL,
            f"plant.engine={engine}",
            f"plant.gravity=[{gravity[0]}, {gravity[1]}, {gravity[2]}]",
            "contact.type=none",
            "sensor.design=null",
            "sensor.stiffness_diagonal="
            + str([k * stiffer for k in (1.95e6, 1.05e6, 1.05e6, 3.643e4, 3.62e4, 3.62e4)]),
            "sensor.damping_diagonal=[3000, 3000, 3000, 100, 100, 100]",
        ],
    )
    setup = SimulatedWorld(loaded.config)
    plant = setup.plant
    n = plant.ids.n_arm
    plant.q[n:] = pin.neutral(plant.model)[n:]  # start undeflected
    _settle(setup, 3.0)
    assert np.abs(plant.v).max() < 1e-9  # at rest
    cfg = loaded.config
    R_w_s = plant.frame_pose(plant.ids.sensor_frame).rotation
    f = cfg.tool.mass * R_w_s.T @ np.array(gravity, dtype=float)
    T_s_sp = pin.XYZQUATToSE3(plant.q[n:])
    com = T_s_sp.translation + T_s_sp.rotation @ np.array(cfg.tool.center_of_mass)
    wrench = np.concatenate((f, skew(com) @ f))
    expected = np.linalg.solve(plant.K, wrench)
    delta = plant.deflection
    np.testing.assert_allclose(delta[:3], expected[:3], rtol=0, atol=1e-12)  # exact
    rotation = np.linalg.norm(delta[3:])
    error = np.linalg.norm(delta[3:] - expected[3:]) / np.linalg.norm(expected[3:])
    assert error <= rotation  # exact when the tilt is about one axis (an eigenvector of Jlog₃)


def _contact_run(substeps: int, engine: str) -> dict[str, float]:
    """The default approach and press (10 mm/s onto the surface, 100 N) for 3 s: the tip's
    first contact [s], the peak contact force of the first touch (the impact; the tool
    bounces a few times before it stays, and each bounce starts from the integration error of
    the one before, so only the first has the bound of the test below) [N], how long the
    first touch lasts [s] and the steady force of the last second [N]."""
    loaded = load_experiment(
        None, ["task.duration=3.0", f"plant.substeps={substeps}", f"plant.engine={engine}"]
    )
    record = run_stage(loaded.config).record
    force = -record.contact_wrench_tcp[:, 2]
    touching = force > 0.0
    first = int(np.flatnonzero(touching)[0])
    released = first + int(np.flatnonzero(~touching[first:])[0])
    return {
        "first_contact": float(record.plant_time[first]),
        "peak": float(force[first:released].max()),
        "touch": float(record.plant_time[released] - record.plant_time[first]),
        "steady": float(force[record.plant_time >= 2.0].mean()),
    }


@ENGINES
def test_the_contact_transient_and_the_steady_force_converge_with_the_step(engine) -> None:
    """Substeps 1, 2, 4 (h = 1, 0.5, 0.25 ms) of the same run, with tolerances from the
    integration step (the record is per plant step, 1 ms, whatever the substeps).

    First contact: the tip comes at 10 mm/s; the trajectories differ by O(h) in position,
    far below the 10 µm it travels in a plant step, so the first contact is in the same
    plant step or the next: within one step. The same for the length of the first touch.

    Peak (the impact): the tip's contact spring (1e7 N/m) against the tool's effective mass
    there (≈ 25 kg: 60 kg, less with the rotation about the sensor) is an oscillation of
    ω ≈ 630 rad/s; the touch lasts half a period, π/ω ≈ 5 ms. Semi-implicit Euler conserves
    a modified energy ½v² + ½ω²x² − ½hω²xv, whose extreme x lies above the exact one by at
    most a factor 1/√(1 − (ωh)²/4) − 1 ≈ (ωh)²/8 (depending on where in a step the touch
    begins): 5.0 % at h = 1 ms, 1.2 % at 0.5 ms, 0.3 % at 0.25 ms. So the peaks differ from
    that of substeps 4 by at most 5.0 + 0.3 and 1.2 + 0.3 %; the peak sample falls at the
    same instant of the 1 ms record in every run, so the sampling does not add to it.

    Steady force: halving the step changes it by under one percent.
    """
    runs = {n: _contact_run(n, engine) for n in (1, 2, 4)}
    step = 1e-3
    for n in (1, 2):
        assert abs(runs[n]["first_contact"] - runs[4]["first_contact"]) <= step * (1 + 1e-9)
        assert abs(runs[n]["touch"] - runs[4]["touch"]) <= step * (1 + 1e-9)
    assert 3e-3 <= runs[4]["touch"] <= 8e-3  # π/ω ≈ 5 ms: the impact the tolerances are for
    assert abs(runs[1]["peak"] - runs[4]["peak"]) <= 0.053 * runs[4]["peak"]
    assert abs(runs[2]["peak"] - runs[4]["peak"]) <= 0.015 * runs[4]["peak"]
    assert runs[4]["peak"] > 1.2 * runs[4]["steady"]  # an impact above the pressing force
    f_1ms, f_half = runs[1]["steady"], runs[2]["steady"]
    assert f_1ms > 50.0  # in contact, pressing
    assert abs(f_half - f_1ms) / f_1ms < 0.01


def _drop(dissipative: bool, substeps: int, engine: str) -> np.ndarray:
    """Energy over a passive drop of the tool onto a surface under its tip (ideal robot holds
    still): the tool starts 3 mm up on its springs, falls, bounces and slides sideways."""
    return _drop_run(dissipative, substeps, engine)[0]


def _drop_run(
    dissipative: bool, substeps: int, engine: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, SimulatedWorld]:
    """The drop of `_drop`: energy change, deflection at each step's beginning and the contact
    wrench on the tool (world), per plant step."""
    damping = "[1000, 800, 800, 30, 40, 40]" if dissipative else "[0, 0, 0, 0, 0, 0]"
    loaded = load_experiment(
        None,
        [
            *IDEAL,
            f"plant.engine={engine}",
            "task.approach.distance=0",
            "task.approach.overtravel=0",
            f"plant.substeps={substeps}",
            # object frame z (into the object) along tcp x, i.e. down: a floor 0.2 mm under the tip
            "contact.object.offset={position: [0.0002, 0.0, 0.0], rotvec: [0.0, 1.5707963, 0.0]}",
            "contact.object.stiffness=null",
            f"contact.damping={2000 if dissipative else 0}",
            f"contact.friction.coefficient={0.3 if dissipative else 0}",
            f"contact.friction.stick_damping={2000 if dissipative else 0}",
            f"sensor.damping_diagonal={damping}",
        ],
    )
    setup = SimulatedWorld(loaded.config)
    plant = setup.plant
    n = plant.ids.n_arm
    plant.q[n] -= 3e-3  # lift the tool (sensor x points down)
    plant.v[n + 1] = 0.05  # and give it a sideways velocity
    hold = np.stack((setup.q0, np.zeros(6), np.zeros(6)))
    energy, deflection, wrench = [], [], []
    touches = 0
    for _ in range(400):
        plant.step(np.zeros(6), hold)
        touches += plant.in_contact
        energy.append(plant.energy())
        deflection.append(plant.step_deflection.copy())
        wrench.append(plant.contact_wrench_world.copy())
    assert touches > 10
    return np.array(energy) - energy[0], np.array(deflection), np.array(wrench), setup


@ENGINES
def test_a_passive_drop_creates_no_energy(engine) -> None:
    """Frictionless and undamped, the energy is conserved up to the integrator's O(h)
    oscillation, which halves with the step (so no model term is a source); with friction
    and dampers it never rises above its start by more than that and ends lower."""
    swing_h = np.abs(_drop(False, 4, engine)).max()
    swing_h2 = np.abs(_drop(False, 8, engine)).max()
    assert swing_h2 < 0.6 * swing_h
    dissipative = _drop(True, 8, engine)
    assert dissipative.max() <= swing_h2
    assert dissipative[-1] < -10 * swing_h2


@ENGINES
def test_the_friction_force_stays_in_the_cone_and_reaches_it_when_sliding(engine) -> None:
    """The tool lands with a sideways velocity: the tangential contact force never exceeds
    μ f_n (to rounding), and the slide brings it onto the cone's surface."""
    _, _, wrench, setup = _drop_run(True, 8, engine)
    normal = setup.T_w_o.rotation[:, 2]  # into the object: the force on the tool is along −n
    f_n = -wrench[:, :3] @ normal
    tangential = np.linalg.norm(wrench[:, :3] + np.outer(f_n, normal), axis=1)
    pressed = f_n > 1.0
    assert pressed.sum() > 10
    ratio = tangential[pressed] / f_n[pressed]
    mu = setup.config.contact.friction.coefficient
    assert ratio.max() <= mu * (1 + 1e-9)
    assert ratio.max() > 0.99 * mu  # it did slide


@ENGINES
def test_the_transient_converges_with_the_step(engine) -> None:
    """The bouncing, sliding drop (a transient, not a steady state; frictionless, so that no
    stick-slip switch breaks the smoothness) at h and h/2 against h/8: the deflection history
    converges at first order, as semi-implicit Euler should."""
    runs = {n: _drop_run(False, n, engine)[1] for n in (4, 8, 32)}
    error_h = np.abs(runs[4] - runs[32]).max()
    error_h2 = np.abs(runs[8] - runs[32]).max()
    assert error_h2 < 0.6 * error_h
