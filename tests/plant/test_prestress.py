"""The sensor's pre-stress (paper §5): its springs are set by their nuts so that, at zero
deflection, they hold the tool's weight in the design's orientation; turning the tool changes
the load they see, and the sensor deflects by its compliance times that change."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from fcctl.config import load_experiment
from fcctl.experiment.world import SimulatedWorld
from fcctl.sensor_design import design_from_file
from fcctl.spatial import skew
from tests.plant.test_plant import ENGINES, IDEAL, _settle

SPEC = Path(__file__).resolve().parents[2] / "configs" / "sensors" / "large_scale_2x3.yaml"


def _settled(engine: str, *overrides: str) -> tuple[SimulatedWorld, np.ndarray]:
    """The shipped experiment's plant (its sensor from the §5 design) in free space, settled
    at rest from zero deflection; and the weight wrench the tool puts on the sensor then,
    sensor frame (f = m ˢR_w g at the centre of mass, moved by the deflection)."""
    loaded = load_experiment(
        None,
        [
            *IDEAL,
            f"plant.engine={engine}",
            "contact.type=none",
            "sensor.damping_diagonal=[3000, 3000, 3000, 100, 100, 100]",  # settles in 3 s
            *overrides,
        ],
    )
    setup = SimulatedWorld(loaded.config)
    plant = setup.plant
    n = plant.ids.n_arm
    plant.q[n:] = pin.neutral(plant.model)[n:]
    _settle(setup, 3.0)
    assert np.abs(plant.v).max() < 1e-9
    tool = loaded.config.tool
    R_w_s = plant.frame_pose(plant.ids.sensor_frame).rotation
    f = tool.mass * R_w_s.T @ np.array(loaded.config.plant.gravity, dtype=float)
    T_s_sp = pin.XYZQUATToSE3(plant.q[n:])
    com = T_s_sp.translation + T_s_sp.rotation @ np.array(tool.center_of_mass)
    return setup, np.concatenate((f, skew(com) @ f))


def test_the_design_pre_stress_holds_the_design_tool_weight() -> None:
    """The springs' wrench at zero deflection is minus the weight wrench (m g, c × m g) of the
    spec's tool with the spec's gravity (along the main axis x: the tool hangs below)."""
    design = design_from_file(SPEC)
    spec = design.spec
    force = spec.tool.mass * np.array(spec.tool.gravity)
    weight = np.concatenate((force, np.cross(spec.tool.center_of_mass, force)))
    np.testing.assert_allclose(design.prestress_wrench, -weight, atol=1e-9 * np.abs(weight).max())
    assert weight[0] > 500.0 and abs(weight[4]) > 40.0  # 589 N along x and 47 N m about y
    config = load_experiment(None).config
    np.testing.assert_allclose(config.sensor.prestress, design.prestress_wrench)


@ENGINES
def test_free_space_deflection_is_zero_in_the_nominal_orientation(engine: str) -> None:
    """In the experiment's orientation (the tool hanging along the sensor's x, as the design
    assumes) the pre-stress carries the weight: the settled deflection is below 1 % of the sag
    without pre-stress (1.3 mrad, 0.3 mm at the sensor centre)."""
    stressed, _ = _settled(engine)
    slack, _ = _settled(engine, "sensor.prestress=[0, 0, 0, 0, 0, 0]")
    sag = slack.plant.deflection
    assert np.linalg.norm(sag[3:]) > 1e-3 and np.linalg.norm(sag[:3]) > 2.5e-4
    delta = stressed.plant.deflection
    assert np.linalg.norm(delta[:3]) < 0.01 * np.linalg.norm(sag[:3])
    assert np.linalg.norm(delta[3:]) < 0.01 * np.linalg.norm(sag[3:])


@pytest.mark.parametrize("axis", [(0.0, 1.0, 0.0), (1.0, 0.0, 0.0)])
@ENGINES
def test_turned_by_30_degrees_the_deflection_is_compliance_times_the_change_of_the_weight(
    engine: str, axis: tuple[float, float, float]
) -> None:
    """Gravity turned by 30° against the tool (the same as turning the tool): δ = C (w − w_n),
    w the weight wrench now and w_n = −pre-stress the one the springs were set for. What
    remains is second order, two terms of the whole weight the springs carry (pre-stress and
    deflection), not only of its change: the linearisation of the rotation (Jlog₃ ≈ I + ½[φ]×,
    as in test_static_deflection_is_compliance_times_wrench) and the pre-stress, constant in
    the deflection's coordinates, turning with the moving flange (R ≈ I + [φ]×). Each is at
    most |φ| times the tilt that whole weight would cause, |C w|; together 2 |φ| |C w| (the
    run: 0.25 % of δ at 30°, 1.2 |φ| |C w|)."""
    g = pin.exp3(np.radians(30.0) * np.array(axis)) @ np.array([0.0, 0.0, -9.81])
    setup, weight = _settled(engine, f"plant.gravity=[{g[0]}, {g[1]}, {g[2]}]")
    plant = setup.plant
    nominal = -np.array(setup.config.sensor.prestress)
    expected = np.linalg.solve(plant.K, weight - nominal)
    delta = plant.deflection
    assert np.linalg.norm(weight - nominal) > 0.4 * np.linalg.norm(nominal)  # a real change
    np.testing.assert_allclose(delta[:3], expected[:3], rtol=0, atol=1e-12)
    rotation = np.linalg.norm(delta[3:])
    whole = np.linalg.norm(np.linalg.solve(plant.K, weight)[3:])
    assert np.linalg.norm(delta[3:] - expected[3:]) <= 2.0 * rotation * whole
