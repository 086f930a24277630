"""The shipped §5 design, configs/sensors/large_scale_2x3.yaml, against hand-derived numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fcctl.sensor_design import design_from_file
from fcctl.sensor_design.model import SensorDesign
from tests.sensor_design.conftest import SHIPPED_SPEC, Variant

G = 9.81
R, H = 0.2, 0.01  # m: spring radius and ring offset of the shipped spec
DEG = math.radians(1.0)


@pytest.fixture(scope="module")
def design() -> SensorDesign:
    return design_from_file(SHIPPED_SPEC)


def test_springs_are_sized_by_eq_31(design: SensorDesign) -> None:
    # §5: "1/6 of the maximum force is reached with the maximum deflection of 2 mm":
    # sx = 3600 N / 6 / 2 mm, syz = 1800 N / 6 / 2 mm.
    assert design.axial_stiffness == pytest.approx(3600.0 / 6 / 0.002, rel=1e-12)
    assert design.lateral_stiffness == pytest.approx(1800.0 / 6 / 0.002, rel=1e-12)


def test_stiffness_diagonal_matches_the_experiment_comment(design: SensorDesign) -> None:
    # configs/paper/point_surface.yaml, sensor comment: kx = 6 sx + 1.5e5, ky = kz = 6 syz +
    # 1.5e5, kα = 6 r² syz + 430 -> [1.95e6, 1.05e6, 1.05e6, 3.643e4] to its 4 digits.
    # kβ = kγ: the comment's 3 r² sx + 200 = 3.62e4 follows (35)-(36), which omit the lateral
    # springs at x = ±h; the model adds 6 syz h² = 90 N m/rad (hand derivation, +0.25 %).
    stiffness = np.diag(design.stiffness_matrix)
    np.testing.assert_allclose(stiffness[:4], [1.95e6, 1.05e6, 1.05e6, 3.643e4], rtol=2e-4)
    tilt = 3 * R**2 * 3.0e5 + 6 * 1.5e5 * H**2 + 7.0 / DEG / 2
    np.testing.assert_allclose(stiffness[4:], [tilt, tilt], rtol=1e-12)
    assert stiffness[4] == pytest.approx(3.62e4 + 90.0, rel=2e-4)
    off_diagonal = design.stiffness_matrix - np.diag(stiffness)
    np.testing.assert_array_equal(off_diagonal, 0.0)
    np.testing.assert_allclose(design.stiffness_matrix @ design.compliance_matrix, np.eye(6))


def test_two_units_double_the_range_of_one(design: SensorDesign) -> None:
    # §5: "twice as big as the original ±1 mm and ±1°"
    np.testing.assert_allclose(design.range, [2e-3] * 3 + [2 * DEG] * 3, rtol=1e-12)
    # force / torque at full deflection per axis, K_jj · range_j; α..γ are (34)-(36)
    np.testing.assert_allclose(
        design.load_at_range[:3], [1.95e6 * 2e-3, 1.05e6 * 2e-3, 1.05e6 * 2e-3], rtol=1e-12
    )
    np.testing.assert_allclose(
        design.load_at_range[3:], np.diag(design.stiffness_matrix)[3:] * 2 * DEG, rtol=1e-12
    )


@pytest.mark.parametrize("count", [1, 2, 3])
def test_count_units_in_series(spec_variant: Variant, count: int) -> None:
    # longer springs: three units' ±3 mm, ±3° would lift the shipped springs off their seats
    path, _ = spec_variant(
        ("  count: 2 ", f"  count: {count} "),
        ("  preload: 0.015 ", "  preload: 0.025 "),
        ("  max_compression: 0.030 ", "  max_compression: 0.050 "),
    )
    design = design_from_file(path)
    np.testing.assert_allclose(design.range[:3], [count * 1e-3] * 3, rtol=1e-12)
    np.testing.assert_allclose(np.diag(design.units_stiffness)[:3], [3e5 / count] * 3, rtol=1e-12)


def test_prestress_carries_the_tool_weight(design: SensorDesign) -> None:
    # Hand derivation: 60 kg at c = (0.22, 0, 0.08) m hanging along x gives fx = 588.6 N and
    # my = 0.08 m · 588.6 N = 47.09 N m. Six equal springs share -fx and balance my through
    # their levers z: F_i = -fx/6 - my z_i / Σ z² with Σ z² = 2 (r² + 2 (r/2)²) = 3 r².
    fx, my = 60.0 * G, 0.08 * 60.0 * G
    z = design.positions[:, 2]
    expected = -fx / 6 - my * z / (3 * R**2)
    np.testing.assert_allclose(design.prestress_force, expected, rtol=1e-12)
    np.testing.assert_allclose(design.prestress_force[[0, 1]], [-176.58, -58.86], rtol=1e-12)
    np.testing.assert_allclose(design.nut_travel, expected / 3.0e5, rtol=1e-12)
    np.testing.assert_array_equal(design.weight_not_prestressed, 0.0)


def test_spring_compression_over_the_range(design: SensorDesign) -> None:
    # Spring 1 at (y, z) = (0, r): axial travel 2 mm + r · 2° at the corner of the range,
    # plus its 0.589 mm nut travel, around the 15 mm preload.
    reserve = 2e-3 + R * 2 * DEG + 176.58 / 3.0e5
    assert design.compression_min[0] == pytest.approx(0.015 - reserve, rel=1e-9)
    assert design.compression_max[0] == pytest.approx(0.015 + reserve, rel=1e-9)


def test_task_check_names_the_axis_closest_to_its_limit(design: SensorDesign) -> None:
    # Tool weight 588.6 N along x over kx = 1.95e6 N/m is 0.302 mm of 2 mm (15.1 %); the 100 N
    # push along z is 0.095 mm (4.8 %); about y the weight's 47.09 N m and the push's
    # 0.35 m · 100 N = 35 N m add to 82.09 N m over kβ (6.5 % of 2°).
    weight, loaded = design.load_cases
    assert weight.utilisation[0] == pytest.approx(588.6 / 1.95e6 / 2e-3, rel=1e-9)
    assert loaded.utilisation[2] == pytest.approx(100.0 / 1.05e6 / 2e-3, rel=1e-9)
    k_beta = design.stiffness_matrix[4, 4]
    assert loaded.utilisation[4] == pytest.approx((47.088 + 35.0) / k_beta / (2 * DEG), rel=1e-9)
    assert (design.critical_case, design.critical_axis) == (0, 0)
    assert design.critical_utilisation == pytest.approx(588.6 / 1.95e6 / 2e-3, rel=1e-9)
