"""The general spring model against the paper's closed forms (31)-(36) and its invariants."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from fcctl.sensor_design.model import (
    pattern_positions,
    spring_stiffness_matrix,
    springs_stiffness_matrix,
    units_stiffness_matrix,
    weakest_direction,
)
from fcctl.sensor_design.spec import PatternSpec

# The paper's §5 numbers (and the shipped design's): springs on r = 0.2 m, sx = 3.0e5 N/m,
# syz = 1.5e5 N/m.
R, SX, SYZ = 0.2, 3.0e5, 1.5e5

lengths = st.floats(-0.5, 0.5, allow_nan=False)
stiffnesses = st.floats(1e3, 1e7)
angles = st.floats(-360.0, 360.0, allow_nan=False)


def ring_pair(
    radius: float = R,
    angles_deg: tuple[float, ...] = (90.0, 210.0, 330.0),
    offset: float = 0.0,
    rotation: float = 0.0,
) -> np.ndarray:
    return pattern_positions(
        PatternSpec(
            radius=radius,
            angles_deg=angles_deg,
            rings=2,
            ring_offset=offset,
            ring_rotation_deg=rotation,
        )
    )


def rotation_about_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    rotation = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    block = np.zeros((6, 6))
    block[:3, :3] = block[3:, 3:] = rotation
    return block


@pytest.mark.parametrize("angles_deg", [(90.0, 210.0, 330.0), (0.0, 120.0, 240.0)])
@pytest.mark.parametrize("rotation", [0.0, 60.0])
def test_symmetric_2x3_layout_reproduces_the_closed_forms(
    angles_deg: tuple[float, ...], rotation: float
) -> None:
    # Paper §5, eq. (31)-(36), for 2 x 3 springs on radius r and the sensor centre in the plane
    # where the springs act (h = 0); a ring turned by 60° changes nothing.
    stiffness = springs_stiffness_matrix(
        ring_pair(angles_deg=angles_deg, rotation=rotation), SX, SYZ
    )
    expected = np.diag(
        [
            6 * SX,  # (31) fx = 6 sx x
            6 * SYZ,  # (32) fy = 6 syz y
            6 * SYZ,  # (33) fz = 6 syz z
            6 * R**2 * SYZ,  # (34) mx = 6 r² syz α
            (2 + 4 * math.cos(math.radians(60)) ** 2) * R**2 * SX,  # (35) my
            4 * math.sin(math.radians(60)) ** 2 * R**2 * SX,  # (36) mz
        ]
    )
    np.testing.assert_allclose(stiffness, expected, rtol=1e-12, atol=1e-9 * SX * R**2)


def test_factors_of_35_and_36_count_lever_arms_of_springs_on_the_z_axis() -> None:
    # (35): about y, 2 springs at lever |z| = r and 4 at r cos 60°: one spring of each ring on
    # the z axis, θ = 90° in (y, z) = r (cos θ, sin θ). (36): about z, 4 springs at r sin 60°.
    positions = ring_pair(angles_deg=(90.0, 210.0, 330.0))
    levers_y = np.sort(np.abs(positions[:, 2]))
    levers_z = np.sort(np.abs(positions[:, 1]))
    np.testing.assert_allclose(levers_y, [R / 2] * 4 + [R] * 2, rtol=1e-12)
    np.testing.assert_allclose(
        levers_z, [0.0] * 2 + [R * math.sin(math.radians(60))] * 4, atol=1e-15
    )


@given(direction=angles)
def test_tilt_stiffness_is_independent_of_its_direction_in_the_yz_plane(direction: float) -> None:
    # §5 after (36): "Since the factors in (35) and (36) are equal, the stiffness in the
    # yz-plane is independent of orientation."
    stiffness = springs_stiffness_matrix(ring_pair(), SX, SYZ)
    theta = math.radians(direction)
    axis = np.array([0.0, 0.0, 0.0, 0.0, math.cos(theta), math.sin(theta)])
    assert axis @ stiffness @ axis == pytest.approx(3 * R**2 * SX, rel=1e-12)


@given(offset=st.floats(1e-3, 0.1))
def test_ring_offset_adds_the_lateral_lever_the_closed_forms_omit(offset: float) -> None:
    # Hand derivation: rings at x = ±h add syz h² per spring about y and z through the lateral
    # stiffness; (35)-(36) hold for h = 0 only. (31)-(34) do not depend on h; the couplings
    # z-β and y-γ of the two rings cancel.
    stiffness = springs_stiffness_matrix(ring_pair(offset=offset), SX, SYZ)
    at_centre = springs_stiffness_matrix(ring_pair(offset=0.0), SX, SYZ)
    extra = np.zeros((6, 6))
    extra[4, 4] = extra[5, 5] = 6 * SYZ * offset**2
    np.testing.assert_allclose(stiffness, at_centre + extra, rtol=1e-12, atol=1e-9 * SX * R**2)


@given(
    position=st.tuples(lengths, lengths, lengths),
    deflection=st.tuples(*[st.floats(-1e-3, 1e-3)] * 6),
    axial=stiffnesses,
    lateral=stiffnesses,
)
def test_spring_matrix_is_the_wrench_of_the_displaced_attachment_point(
    position: tuple[float, float, float],
    deflection: tuple[float, ...],
    axial: float,
    lateral: float,
) -> None:
    # Independent derivation with cross products: the point p moves by u = v + φ × p, the
    # spring pushes back with k u along its own axes, which is (k u, p × k u) at the centre.
    p, d = np.array(position), np.array(deflection)
    force = np.diag([axial, lateral, lateral]) @ (d[:3] + np.cross(d[3:], p))
    expected = np.concatenate([force, np.cross(p, force)])
    actual = spring_stiffness_matrix(p, axial, lateral) @ d
    np.testing.assert_allclose(actual, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


@given(
    angles_deg=st.lists(angles, min_size=1, max_size=6).map(tuple),
    radius=st.floats(0.01, 1.0),
    offset=st.floats(0.0, 0.1),
    rotation=angles,
    turn=angles,
)
def test_turning_any_pattern_about_x_turns_its_stiffness(
    angles_deg: tuple[float, ...], radius: float, offset: float, rotation: float, turn: float
) -> None:
    # Covariance: K of the pattern turned by ψ about x is T K Tᵀ, T = diag(Rx(ψ), Rx(ψ)).
    before = springs_stiffness_matrix(ring_pair(radius, angles_deg, offset, rotation), SX, SYZ)
    turned = tuple(a + turn for a in angles_deg)
    after = springs_stiffness_matrix(ring_pair(radius, turned, offset, rotation), SX, SYZ)
    transform = rotation_about_x(math.radians(turn))
    scale = np.sqrt(np.outer(np.diag(before), np.diag(before))).max()
    np.testing.assert_allclose(after, transform @ before @ transform.T, atol=1e-9 * scale)


@given(
    count=st.integers(3, 8),
    radius=st.floats(0.01, 1.0),
    offset=st.floats(0.0, 0.1),
    rotation=angles,
    turn=angles,
)
def test_turning_an_evenly_spaced_pattern_leaves_the_stiffness_unchanged(
    count: int, radius: float, offset: float, rotation: float, turn: float
) -> None:
    # Three or more springs at equal angles have an isotropic second moment in the yz-plane.
    evenly = tuple(360.0 * k / count for k in range(count))
    before = springs_stiffness_matrix(ring_pair(radius, evenly, offset, rotation), SX, SYZ)
    turned = tuple(a + turn for a in evenly)
    after = springs_stiffness_matrix(ring_pair(radius, turned, offset, rotation), SX, SYZ)
    np.testing.assert_allclose(after, before, rtol=1e-9, atol=1e-9 * float(before.max()))


@given(
    angles_deg=st.lists(angles, min_size=1, max_size=6).map(tuple),
    radius=st.floats(0.01, 1.0),
    factor=st.floats(0.1, 10.0),
    rotation=angles,
)
def test_scaling_the_radius_scales_the_rotational_stiffness_by_its_square(
    angles_deg: tuple[float, ...], radius: float, factor: float, rotation: float
) -> None:
    # With the springs acting in the plane of the centre (h = 0) every lever arm is ∝ r:
    # translational block unchanged, coupling ∝ r, rotational block ∝ r² (cf. (34)-(36)).
    small = springs_stiffness_matrix(ring_pair(radius, angles_deg, 0.0, rotation), SX, SYZ)
    large = springs_stiffness_matrix(ring_pair(factor * radius, angles_deg, 0.0, rotation), SX, SYZ)
    atol = 1e-9 * SX * max(1.0, (factor * radius) ** 2)
    np.testing.assert_allclose(large[:3, :3], small[:3, :3], atol=atol)
    np.testing.assert_allclose(large[:3, 3:], factor * small[:3, 3:], atol=atol)
    np.testing.assert_allclose(large[3:, 3:], factor**2 * small[3:, 3:], atol=atol)


@given(
    points=st.lists(st.tuples(lengths, lengths, lengths), min_size=3, max_size=8),
    axial=stiffnesses,
    lateral=stiffnesses,
)
def test_springs_not_on_one_line_are_positive_definite(
    points: list[tuple[float, float, float]], axial: float, lateral: float
) -> None:
    # Zero energy would need every attachment point to stay put, which three points off one
    # line (seen along x) allow only for the rigid body at rest.
    positions = np.array(points)
    (_, y1, z1), (_, y2, z2), (_, y3, z3) = positions[:3]
    area = abs((y2 - y1) * (z3 - z1) - (y3 - y1) * (z2 - z1))
    assume(area > 0.01)
    stiffness = springs_stiffness_matrix(positions, axial, lateral)
    np.testing.assert_array_equal(stiffness, stiffness.T)
    root = np.sqrt(np.diag(stiffness))
    assert np.linalg.eigvalsh(stiffness / np.outer(root, root))[0] > 0.0
    assert weakest_direction(stiffness) is None


@pytest.mark.parametrize(
    ("positions", "lateral", "axis"),
    [
        ([[0.0, -0.2, 0.0], [0.0, 0.2, 0.0]], SYZ, 4),  # on the y axis: no lever for β
        ([[0.0, 0.0, -0.2], [0.0, 0.0, 0.2], [0.0, 0.1, 0.0]], 0.0, 1),  # no lateral stiffness
        ([[0.0, 0.0, 0.0]], SYZ, 3),  # one spring on the axis: nothing carries α
    ],
)
def test_layouts_that_cannot_carry_a_direction_name_it(
    positions: list[list[float]], lateral: float, axis: int
) -> None:
    stiffness = springs_stiffness_matrix(np.array(positions), SX, lateral)
    assert weakest_direction(stiffness) == axis


def test_units_in_series_add_their_compliances() -> None:
    # Two equal springs in series: half the stiffness, per axis (the unit's own numbers, §5).
    unit = (
        3.0e5,
        3.0e5,
        3.0e5,
        15.0 / math.radians(1),
        7.0 / math.radians(1),
        7.0 / math.radians(1),
    )
    stiffness = units_stiffness_matrix(unit, 2)
    np.testing.assert_allclose(np.linalg.inv(stiffness), 2 * np.linalg.inv(np.diag(unit)))
    np.testing.assert_allclose(np.diag(stiffness)[[0, 3, 4]], [1.5e5, 429.718, 200.535], rtol=1e-5)


def test_asymmetric_layout_couples_force_and_tilt() -> None:
    # Hand derivation: row x of X_i is (1, 0, 0, 0, z_i, -y_i), so K_xβ = sx Σ z_i and
    # K_xγ = -sx Σ y_i; here only the fifth spring breaks the symmetry.
    positions = np.array(
        [[0.0, 0.25, 0.0], [0.0, -0.25, 0.0], [0.0, 0.0, 0.25], [0.0, 0.0, -0.25], [0.02, 0.1, 0.1]]
    )
    stiffness = springs_stiffness_matrix(positions, 2.0e5, 1.0e5)
    assert stiffness[0, 4] == pytest.approx(2.0e5 * 0.1, rel=1e-12)
    assert stiffness[0, 5] == pytest.approx(-2.0e5 * 0.1, rel=1e-12)
    assert stiffness[2, 4] == pytest.approx(-1.0e5 * 0.02, rel=1e-12)  # lateral z at x = 0.02
