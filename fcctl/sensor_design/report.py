"""The terminal summary of a sensor design: a plain-text table, no printing here."""

from __future__ import annotations

import numpy as np

from fcctl.sensor_design.model import SensorDesign
from fcctl.sensor_design.spec import AXES, LOAD_UNITS

_STIFFNESS_UNITS = ("N/m", "N/m", "N/m", "N m/rad", "N m/rad", "N m/rad")


def design_table(design: SensorDesign) -> str:
    """Human-readable summary: stiffness, ranges, loads, pre-stress and the task check.

    Lengths are shown in mm and angles in degrees; the written `sensor.yaml` stays SI.
    """
    spec = design.spec
    springs, units = spec.springs, spec.measurement_units
    lines = [
        f"Sensor design '{spec.name}': {len(design.positions)} springs parallel to x and "
        f"{units.count} measurement unit{'s' if units.count > 1 else ''} in series (paper §5)",
        f"  springs: sx = {design.axial_stiffness:.4g} N/m, syz = {design.lateral_stiffness:.4g}"
        " N/m",
        f"    {_stiffness_origin(design)}",
        "  stiffness at the sensor centre, sensor frame (main axis x); "
        f"largest coupling {_largest_coupling(design)}",
        "",
        f"{'axis':<5}{'range':>11}{'stiffness':>21}{'springs':>12}{'units':>12}"
        f"{'load at range':>16}{'use: weight':>13}{'+ task':>9}",
    ]
    weight, loaded = design.load_cases
    for j, axis in enumerate(AXES):
        shown = design.range[j] * 1e3 if j < 3 else np.degrees(design.range[j])
        lines.append(
            f"{axis:<5}{'±' + f'{shown:.3g}' + (' mm' if j < 3 else '°'):>11}"
            f"{design.stiffness_matrix[j, j]:>13.4g} {_STIFFNESS_UNITS[j]:<7}"
            f"{design.springs_stiffness[j, j]:>12.4g}{design.units_stiffness[j, j]:>12.4g}"
            f"{design.load_at_range[j]:>11.4g} {LOAD_UNITS[j]:<4}"
            f"{weight.utilisation[j]:>13.1%}{loaded.utilisation[j]:>9.1%}"
        )
    critical = design.load_cases[design.critical_case]
    lines += [
        "",
        f"closest to its limit: {AXES[design.critical_axis]} with {critical.name}, "
        f"{design.critical_utilisation:.1%} of the range (allowed {1 - spec.task.margin:.0%}, "
        f"task.margin {spec.task.margin:g})",
        "",
        "pre-stress that carries the tool weight at zero deflection "
        f"(preload {springs.preload * 1e3:.3g} mm per spring):",
        f"{'spring':<8}{'position x, y, z [mm]':>26}{'force [N]':>12}{'nut travel [mm]':>17}"
        f"{'compression in range [mm]':>28}",
    ]
    for i, position in enumerate(design.positions):
        where = ", ".join(f"{c * 1e3:.1f}" for c in position)
        span = f"{design.compression_min[i] * 1e3:.2f} .. {design.compression_max[i] * 1e3:.2f}"
        lines.append(
            f"{i + 1:<8}{where:>26}{design.prestress_force[i]:>12.1f}"
            f"{design.nut_travel[i] * 1e3:>17.3f}{span:>28}"
        )
    lines.append("  force: on the moving flange along +x; nut travel: along +x")
    if np.any(design.weight_not_prestressed):
        rest = ", ".join(f"{v:.3g}" for v in design.weight_not_prestressed)
        lines.append(f"  weight not carried by axial pre-stress (N, N m): ({rest})")
    return "\n".join(lines)


def _stiffness_origin(design: SensorDesign) -> str:
    targets = design.spec.springs.targets
    if targets is None:
        return "given"
    deflection = targets.max_deflection or float(design.range[0])
    who = "springs and units" if targets.include_units else "springs alone, as eq. (31)"
    return (
        f"solved: {targets.max_axial_force:g} N along x, {targets.max_lateral_force:g} N along "
        f"y and z at {deflection * 1e3:.3g} mm, {who}"
    )


def _largest_coupling(design: SensorDesign) -> str:
    """The largest normalised off-diagonal |K_ij| / sqrt(K_ii K_jj), or 'none'."""
    stiffness = design.stiffness_matrix
    root = np.sqrt(np.diag(stiffness))
    normalised = np.abs(stiffness) / np.outer(root, root)
    np.fill_diagonal(normalised, 0.0)
    i, j = np.unravel_index(np.argmax(normalised), normalised.shape)
    if normalised[i, j] == 0.0:
        return "none (diagonal)"
    return f"{AXES[min(i, j)]}–{AXES[max(i, j)]}: {normalised[i, j]:.3g}"
