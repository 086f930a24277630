"""Stiffness, ranges and checks of a large compliant sensor (paper §5), for any spring layout.

Spring i acts on the moving flange at its attachment point p_i (sensor frame). A small deflection
δ = (v, φ) of the moving flange, at the sensor centre in sensor axes, moves that point by
u_i = v + φ × p_i, i.e. the spring sees the motion X_i δ with X_i = [[I, -[p_i]×], [0, I]]
(the motion transform from the centre to a frame at p_i with the same axes). Its restoring force
f_i = -k_i u_i, k_i = diag(sx, syz, syz), acts at p_i, which is the wrench (f_i, p_i × f_i) =
X_iᵀ (f_i, 0) at the centre. Hence

    K_i = X_iᵀ diag(sx, syz, syz, 0, 0, 0) X_i,      K_springs = Σ K_i.

The measurement units sit in series (their compliances add, C_units = n · C_unit) and the stack
is in parallel with the springs: K = K_springs + C_units⁻¹, C = K⁻¹. For the paper's symmetric
2×3 layout this reproduces (31)-(36); see tests/sensor_design/test_model.py.

Every function here raises `SpecError` (field path + message) for a spec that validates field
by field but not as a design; `fcctl.sensor_design.files` locates it in the YAML file.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fcctl.sensor_design.spec import (
    AXES,
    PatternSpec,
    SensorDesignSpec,
    SpringsSpec,
)

FieldPath = tuple[str | int, ...]

#: Two springs closer than this count as coincident [m].
COINCIDENCE_TOLERANCE = 1e-6

#: A normalised stiffness eigenvalue below this counts as singular [-].
SINGULAR_TOLERANCE = 1e-9

DIRECTIONS = (
    "x (force along x)",
    "y (force along y)",
    "z (force along z)",
    "α (torque about x)",
    "β (torque about y)",
    "γ (torque about z)",
)


class SpecError(ValueError):
    """A design spec that is valid field by field but not as a design.

    Attributes:
        path: the offending field, as keys from the document root (e.g. ("springs", "preload")).
        message: what is wrong and, where possible, what would fix it.
    """

    def __init__(self, path: FieldPath, message: str) -> None:
        self.path = path
        self.message = message
        super().__init__(f"{'.'.join(str(k) for k in path)}: {message}")


@dataclass(frozen=True)
class LoadCase:
    """A static load on the sensor and the deflection it causes.

    Attributes:
        name: what is loading the sensor.
        wrench: (force [N], torque [N m]) on the tool, at the sensor centre, sensor frame.
        deflection: C · wrench, (m ×3, rad ×3), sensor frame.
        utilisation: |deflection| / range per axis [-].
    """

    name: str
    wrench: np.ndarray
    deflection: np.ndarray
    utilisation: np.ndarray


@dataclass(frozen=True)
class SensorDesign:
    """A computed large compliant sensor. Sensor frame, order (x, y, z, α, β, γ), SI units.

    Attributes:
        spec: the design spec it was computed from.
        positions: (n, 3) spring attachment points on the moving flange [m].
        axial_stiffness: sx of every spring [N/m] (given or solved from the targets).
        lateral_stiffness: syz of every spring [N/m].
        springs_stiffness: 6×6 stiffness of the external springs alone at the sensor centre.
        units_stiffness: 6×6 stiffness of the stack of measurement units in series.
        stiffness_matrix: K = springs + units, 6×6 (N/m, N/rad; N m/m, N m/rad).
        compliance_matrix: C = K⁻¹, 6×6 (m/N, m/(N m); rad/N, rad/(N m)).
        range: ± measurable deflection per axis, count × one unit's range [m, rad].
        load_at_range: K_jj · range_j, force [N] or torque [N m] that deflects axis j alone
            by its full range (for j = α, β, γ the tolerable moments of (34)-(36)).
        prestress_force: (n,) axial force of each spring on the moving flange along +x at zero
            deflection that carries the tool weight [N] (negative: holding the tool up).
        prestress_wrench: the wrench of those forces on the moving flange at the sensor centre,
            sensor frame [N, N m]: at zero deflection it holds the tool weight of the spec's
            orientation (`tool.gravity`), up to `weight_not_prestressed`.
        nut_travel: (n,) shift of each spring's nut (its seat on the fixed side) along +x that
            sets `prestress_force` [m].
        weight_not_prestressed: the part of the weight wrench that axial pre-stress cannot
            carry (forces across x, torque about x), sensor frame [N, N m].
        axial_travel: (n,) largest axial travel of each spring within the range [m].
        compression_min: (n,) smallest compression within the range, with nut travel [m].
        compression_max: (n,) largest compression within the range, with nut travel [m].
        load_cases: the tool weight alone and weight + task loads.
        critical_case: index into `load_cases` of the case closest to the limit.
        critical_axis: index (0..5) of the axis closest to its limit in that case.
    """

    spec: SensorDesignSpec
    positions: np.ndarray
    axial_stiffness: float
    lateral_stiffness: float
    springs_stiffness: np.ndarray
    units_stiffness: np.ndarray
    stiffness_matrix: np.ndarray
    compliance_matrix: np.ndarray
    range: np.ndarray
    load_at_range: np.ndarray
    prestress_force: np.ndarray
    prestress_wrench: np.ndarray
    nut_travel: np.ndarray
    weight_not_prestressed: np.ndarray
    axial_travel: np.ndarray
    compression_min: np.ndarray
    compression_max: np.ndarray
    load_cases: tuple[LoadCase, ...]
    critical_case: int
    critical_axis: int

    @property
    def critical_utilisation(self) -> float:
        """Share of the range used on the critical axis in the critical case [-]."""
        return float(self.load_cases[self.critical_case].utilisation[self.critical_axis])


def point_motion_transform(position: np.ndarray | tuple[float, ...]) -> np.ndarray:
    """X = [[I, -[p]×], [0, I]]: deflection (v, φ) at the centre → motion (v + φ × p, φ) at p.

    Numpy only (no pinocchio import), so that loading a config with a design spec stays fast.

    Args:
        position: p, the point in the sensor frame [m].
    """
    x, y, z = (float(c) for c in position)
    transform = np.eye(6)
    # -[p]×, so that the top rows give v - p × φ = v + φ × p
    transform[:3, 3:] = [[0.0, z, -y], [-z, 0.0, x], [y, -x, 0.0]]
    return transform


def spring_stiffness_matrix(
    position: np.ndarray | tuple[float, ...], axial: float, lateral: float
) -> np.ndarray:
    """6×6 stiffness at the sensor centre of one spring parallel to x attached at `position`.

    Args:
        position: attachment point on the moving flange, sensor frame [m].
        axial: sx, stiffness along the spring axis x [N/m].
        lateral: syz, stiffness across it, along y and z [N/m].
    """
    transform = point_motion_transform(position)
    local = np.diag([axial, lateral, lateral, 0.0, 0.0, 0.0])
    return transform.T @ local @ transform


def springs_stiffness_matrix(positions: np.ndarray, axial: float, lateral: float) -> np.ndarray:
    """Sum of `spring_stiffness_matrix` over the springs at `positions` ((n, 3), [m])."""
    total = np.zeros((6, 6))
    for position in np.asarray(positions, dtype=float):
        total += spring_stiffness_matrix(position, axial, lateral)
    return _drop_round_off(total)


def units_stiffness_matrix(unit_stiffness: tuple[float, ...], count: int) -> np.ndarray:
    """Stiffness of `count` identical units in series: compliances add, K = diag(k) / count."""
    return np.diag(np.asarray(unit_stiffness, dtype=float) / count)


def pattern_positions(pattern: PatternSpec) -> np.ndarray:
    """Attachment points (n, 3) [m] of a pattern; ring 1 at x = -h (or +h alone), ring 2 at +h."""
    rings = [(-pattern.ring_offset, 0.0), (pattern.ring_offset, pattern.ring_rotation_deg)]
    if pattern.rings == 1:
        rings = [(pattern.ring_offset, 0.0)]
    points = [
        (x, pattern.radius * np.cos(theta), pattern.radius * np.sin(theta))
        for x, rotation in rings
        for theta in np.radians(np.asarray(pattern.angles_deg) + rotation)
    ]
    positions = np.array(points, dtype=float)
    positions[np.abs(positions) <= 1e-15 * pattern.radius] = 0.0  # cos 90° is 6e-17, not 0
    return positions


def spring_positions(springs: SpringsSpec) -> np.ndarray:
    """Attachment points (n, 3) [m] of the springs, checked for coincidence.

    Raises:
        SpecError: two springs at the same point, naming the field that places them.
    """
    if springs.positions is not None:
        positions = np.array(springs.positions, dtype=float)
    else:
        assert springs.pattern is not None  # the spec's validator requires one of them
        positions = pattern_positions(springs.pattern)
    for j in range(len(positions)):
        for i in range(j):
            if np.linalg.norm(positions[i] - positions[j]) < COINCIDENCE_TOLERANCE:
                raise SpecError(*_coincidence(springs, positions, i, j))
    return positions


def _coincidence(
    springs: SpringsSpec, positions: np.ndarray, i: int, j: int
) -> tuple[FieldPath, str]:
    at = "(" + ", ".join(f"{c:.4g}" for c in positions[j]) + ") m"
    if springs.pattern is None:
        return ("springs", "positions", j), f"spring {j + 1} coincides with spring {i + 1} at {at}"
    per_ring = len(springs.pattern.angles_deg)
    if i // per_ring == j // per_ring:
        return (
            ("springs", "pattern", "angles_deg", j % per_ring),
            f"spring {j + 1} coincides with spring {i + 1} at {at}: the same angle twice",
        )
    return (
        ("springs", "pattern", "ring_offset"),
        f"the two rings coincide (spring {j + 1} on spring {i + 1} at {at}): give the rings "
        "a ring_offset h > 0 or turn the second ring by ring_rotation_deg",
    )


def weakest_direction(stiffness: np.ndarray) -> int | None:
    """Axis (0..5) along which a 6×6 stiffness cannot carry load, or None when it can.

    The matrix is normalised by its diagonal first, so the test does not depend on units
    (N/m against N m/rad); the axis is the largest component of the weakest eigenvector.
    """
    diagonal = np.diag(stiffness)
    for block in (slice(0, 3), slice(3, 6)):
        # a vanishing diagonal entry (round-off of an exactly zero sum) within its own units
        scale = float(np.abs(diagonal[block]).max())
        zero = np.flatnonzero(diagonal[block] <= 1e-15 * scale)
        if zero.size:
            return int(zero[0]) + block.start
    root = np.sqrt(diagonal)
    eigenvalues, eigenvectors = np.linalg.eigh(stiffness / np.outer(root, root))
    if eigenvalues[0] > SINGULAR_TOLERANCE:
        return None
    return int(np.argmax(np.abs(eigenvectors[:, 0])))


def design_sensor(spec: SensorDesignSpec) -> SensorDesign:
    """Stiffness, ranges, pre-stress and the task check of a sensor design.

    Args:
        spec: a validated design spec.

    Returns:
        The computed design, sensor frame, SI units.

    Raises:
        SpecError: coincident or singular springs, unreachable targets, springs that lift off
            or are over-compressed within the range, loads beyond the range with the margin.
    """
    units = spec.measurement_units
    springs = spec.springs
    positions = spring_positions(springs)
    units_stiffness = units_stiffness_matrix(units.unit_stiffness, units.count)
    sensor_range = units.count * np.asarray(units.range, dtype=float)
    axial, lateral = _solve_spring_stiffness(springs, positions, units_stiffness, sensor_range)

    springs_stiffness = springs_stiffness_matrix(positions, axial, lateral)
    axis = weakest_direction(springs_stiffness)
    if axis is not None:
        hint = " (their lateral stiffness is 0)" if lateral == 0.0 and axis in (1, 2, 3) else ""
        raise SpecError(
            ("springs", "pattern" if springs.pattern is not None else "positions"),
            f"the springs cannot carry load along {DIRECTIONS[axis]}{hint}: their stiffness is "
            "singular in that direction, so the small measurement units would carry it alone",
        )
    stiffness = springs_stiffness + units_stiffness
    compliance = _drop_round_off(np.linalg.inv(stiffness))
    load_at_range = np.diag(stiffness) * sensor_range
    _check_torque_targets(springs, load_at_range)

    weight = _weight_wrench(spec)
    # Unit wrench at the centre of an axial force along +x at p: (x̂, p × x̂) = (1,0,0, 0, z, -y)
    axial_wrenches = np.zeros((6, len(positions)))
    axial_wrenches[0] = 1.0
    axial_wrenches[4] = positions[:, 2]
    axial_wrenches[5] = -positions[:, 1]
    # Least-norm axial forces whose wrench balances the weight: the springs hold the tool
    prestress, *_ = np.linalg.lstsq(axial_wrenches, -weight, rcond=None)
    weight_not_prestressed = _drop_small(weight + axial_wrenches @ prestress, weight)
    nut_travel = prestress / axial
    axial_travel = np.abs(axial_wrenches).T @ sensor_range
    reserve = axial_travel + np.abs(nut_travel)
    compression_min = springs.preload - reserve
    compression_max = springs.preload + reserve
    _check_compression(springs, compression_min, compression_max, axial_travel, nut_travel)

    load_cases, critical_case, critical_axis = _check_loads(spec, compliance, sensor_range)
    return SensorDesign(
        spec=spec,
        positions=positions,
        axial_stiffness=axial,
        lateral_stiffness=lateral,
        springs_stiffness=springs_stiffness,
        units_stiffness=units_stiffness,
        stiffness_matrix=stiffness,
        compliance_matrix=compliance,
        range=sensor_range,
        load_at_range=load_at_range,
        prestress_force=prestress,
        prestress_wrench=axial_wrenches @ prestress,
        nut_travel=nut_travel,
        weight_not_prestressed=weight_not_prestressed,
        axial_travel=axial_travel,
        compression_min=compression_min,
        compression_max=compression_max,
        load_cases=load_cases,
        critical_case=critical_case,
        critical_axis=critical_axis,
    )


def _solve_spring_stiffness(
    springs: SpringsSpec,
    positions: np.ndarray,
    units_stiffness: np.ndarray,
    sensor_range: np.ndarray,
) -> tuple[float, float]:
    """(sx, syz) [N/m], given or solved from the targets; K is linear in both."""
    if springs.stiffness is not None:
        return springs.stiffness.axial, springs.stiffness.lateral
    targets = springs.targets
    assert targets is not None  # the spec's validator requires one of them
    per_axial = springs_stiffness_matrix(positions, 1.0, 0.0)[0, 0]
    per_lateral = springs_stiffness_matrix(positions, 0.0, 1.0)[1, 1]
    solved = []
    for name, axis, per_unit_stiffness in (
        ("max_axial_force", 0, per_axial),
        ("max_lateral_force", 1, per_lateral),
    ):
        deflection = targets.max_deflection or float(sensor_range[axis])
        needed = getattr(targets, name) / deflection  # generalised (31)-(33)
        if targets.include_units:
            needed -= units_stiffness[axis, axis]
        if needed <= 0.0:
            raise SpecError(
                ("springs", "targets", name),
                f"the measurement units alone carry {units_stiffness[axis, axis] * deflection:.4g}"
                f" N along {AXES[axis]} at {deflection:g} m, more than the target: no springs "
                "needed along this axis",
            )
        solved.append(float(needed / per_unit_stiffness))
    return solved[0], solved[1]


def _check_torque_targets(springs: SpringsSpec, load_at_range: np.ndarray) -> None:
    targets = springs.targets
    if targets is None:
        return
    for name, axes in (("max_twist_torque", (3,)), ("max_tilt_torque", (4, 5))):
        target = getattr(targets, name)
        if target is None:
            continue
        for axis in axes:
            if load_at_range[axis] < target:
                raise SpecError(
                    ("springs", "targets", name),
                    f"the design carries only {load_at_range[axis]:.4g} N m about "
                    f"{'xyz'[axis - 3]} ({AXES[axis]}) at its full range, below the target "
                    f"{target:g} N m: place the springs on a larger radius or make them stiffer",
                )


def _check_compression(
    springs: SpringsSpec,
    compression_min: np.ndarray,
    compression_max: np.ndarray,
    axial_travel: np.ndarray,
    nut_travel: np.ndarray,
) -> None:
    """Every spring stays compressed, and within its allowed compression, over the range."""
    i = int(np.argmin(compression_min))
    if compression_min[i] <= 0.0:
        raise SpecError(
            ("springs", "preload"),
            f"spring {i + 1} lifts off its seat within the measurable range: it needs more than "
            f"{(axial_travel[i] + abs(nut_travel[i])) * 1e3:.3g} mm of preload "
            f"({axial_travel[i] * 1e3:.3g} mm axial travel at full deflection + "
            f"{abs(nut_travel[i]) * 1e3:.3g} mm nut travel), got {springs.preload * 1e3:.3g} mm",
        )
    limit_name = "max_compression" if springs.max_compression is not None else "free_length"
    limit = springs.max_compression or springs.free_length
    i = int(np.argmax(compression_max))
    if compression_max[i] > limit:
        raise SpecError(
            ("springs", limit_name),
            f"spring {i + 1} is compressed by up to {compression_max[i] * 1e3:.3g} mm within the "
            f"measurable range, beyond its {limit_name} of {limit * 1e3:.3g} mm: use longer "
            "springs or less preload",
        )


def _weight_wrench(spec: SensorDesignSpec) -> np.ndarray:
    """Tool weight (m g, c × m g) at the sensor centre, sensor frame [N, N m]."""
    force = spec.tool.mass * np.asarray(spec.tool.gravity, dtype=float)
    return np.concatenate([force, np.cross(spec.tool.center_of_mass, force)])


def _task_wrenches(spec: SensorDesignSpec) -> dict[FieldPath, np.ndarray]:
    """Reaction of the object on the tool at the sensor centre, split by the field it comes from.

    The robot exerts (f, m) on the object at the tcp, so the tool carries (-f, -m) there, i.e.
    (-f, d × (-f) - m) at the sensor centre (wrench transform of (17)-(18) for ˢR_a = I).
    """
    force = -np.asarray(spec.task.desired_force, dtype=float)
    zero = np.zeros(3)
    return {
        ("task", "desired_force"): np.concatenate([force, zero]),
        ("task", "lever_arm"): np.concatenate([zero, np.cross(spec.task.lever_arm, force)]),
        ("task", "desired_torque"): np.concatenate(
            [zero, -np.asarray(spec.task.desired_torque, dtype=float)]
        ),
    }


def _check_loads(
    spec: SensorDesignSpec, compliance: np.ndarray, sensor_range: np.ndarray
) -> tuple[tuple[LoadCase, ...], int, int]:
    """The load cases, the one closest to the limit and its axis; SpecError beyond the limit."""
    parts = {("tool", "mass"): _weight_wrench(spec), **_task_wrenches(spec)}
    cases = []
    for name, keys in (
        ("tool weight", [("tool", "mass")]),
        ("weight + task", list(parts)),
    ):
        wrench = sum((parts[k] for k in keys), np.zeros(6))
        deflection = compliance @ wrench
        cases.append(LoadCase(name, wrench, deflection, np.abs(deflection) / sensor_range))
    utilisation = np.array([case.utilisation for case in cases])
    case_index, axis = (int(i) for i in np.unravel_index(np.argmax(utilisation), utilisation.shape))
    allowed = 1.0 - spec.task.margin
    if utilisation[case_index, axis] > allowed:
        keys = [("tool", "mass")] if case_index == 0 else list(parts)
        total = cases[case_index].deflection[axis]
        # the field whose load pushes this axis furthest towards its limit
        culprit = max(keys, key=lambda k: float((compliance @ parts[k])[axis] * np.sign(total)))
        raise SpecError(
            culprit,
            f"the loads ({cases[case_index].name}) use {utilisation[case_index, axis]:.0%} of the "
            f"measurable range along {AXES[axis]}, more than the {allowed:.0%} allowed with "
            f"task.margin {spec.task.margin:g}; this field's load is the largest part",
        )
    return tuple(cases), case_index, axis


def _drop_round_off(matrix: np.ndarray) -> np.ndarray:
    """Symmetrise and zero entries at float round-off of the diagonal (e.g. Σ sin θ_i = 0).

    Zeroes |M_ij| ≤ 1e-12 · sqrt(|M_ii M_jj|), the residue of sums that vanish for symmetric
    layouts, so that written matrices read as what they are.
    """
    symmetric = 0.5 * (matrix + matrix.T)
    root = np.sqrt(np.abs(np.diag(symmetric)))
    symmetric[np.abs(symmetric) <= 1e-12 * np.outer(root, root)] = 0.0
    return symmetric


def _drop_small(vector: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Zero the components of `vector` at float round-off of the force / torque in `reference`."""
    result = vector.copy()
    for block in (slice(0, 3), slice(3, 6)):
        scale = float(np.abs(reference[block]).max())
        result[block][np.abs(result[block]) <= 1e-12 * scale] = 0.0
    return result


__all__ = [
    "DIRECTIONS",
    "LoadCase",
    "SensorDesign",
    "SpecError",
    "design_sensor",
    "pattern_positions",
    "point_motion_transform",
    "spring_positions",
    "spring_stiffness_matrix",
    "springs_stiffness_matrix",
    "units_stiffness_matrix",
    "weakest_direction",
]
