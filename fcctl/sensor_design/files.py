"""Design specs and results as files: `sensor.yaml`, the output directory.

Reading a design file (spec or result) is part of loading an experiment config, so it lives in
`fcctl.config.sensor_design_file`; its names are re-exported here. Every problem in a spec is a
`ConfigError` with `file:line:col: dotted.path: message`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fcctl.config.loader import dump_yaml, read_yaml
from fcctl.config.sensor_design_file import (
    SPEC_KEYS,
    DesignResultFile,
    design_from_document,
    stiffness_from_design_file,
)
from fcctl.config.sensor_design_model import SensorDesign
from fcctl.errors import ConfigError

SENSOR_FILE = "sensor.yaml"

AXIS_NAMES = ("x", "y", "z", "alpha", "beta", "gamma")

__all__ = [
    "SENSOR_FILE",
    "SPEC_KEYS",
    "DesignResultFile",
    "WrittenDesign",
    "design_from_document",
    "design_from_file",
    "sensor_file_text",
    "stiffness_from_design_file",
    "write_sensor_design",
]

_HEADER = """\
# Large compliant force-torque sensor written by `fcctl design-sensor` (paper §5).
# Spec: {source}
# Sensor frame s: origin at the sensor centre, main axis x (paper §5, footnote 5), springs
# parallel to x. 6-vectors and matrix rows/columns in the order (x, y, z, α, β, γ).
# SI units: stiffness_matrix [N/m, N/rad; N m/m, N m/rad] maps the deflection (m, rad) of the
# moving side to the wrench (N, N m) that holds it; compliance_matrix is its inverse; range is
# the ± measurable deflection per axis [m, rad]; load_at_range the force [N] / torque [N m]
# that deflects one axis alone by its full range.
# Use it in an experiment config: `sensor: {{design: <this file>}}` (stiffness and range).
"""


@dataclass(frozen=True)
class WrittenDesign:
    """What `write_sensor_design` computed and wrote.

    Attributes:
        design: the computed sensor.
        table: the human-readable summary (plain text, one line per row).
        sensor_file: path of `sensor.yaml`.
    """

    design: SensorDesign
    table: str
    sensor_file: Path


def design_from_file(path: str | Path) -> SensorDesign:
    """Read a design spec (YAML) and compute the sensor.

    Raises:
        ConfigError: unreadable file, YAML syntax, bad fields or an infeasible design, located.
    """
    return design_from_document(read_yaml(path))


def sensor_file_text(design: SensorDesign, source: str) -> str:
    """Text of `sensor.yaml`: a header comment, then plain YAML; `source` names the spec."""
    return _HEADER.format(source=source) + dump_yaml(_sensor_file_data(design))


def _sensor_file_data(design: SensorDesign) -> dict[str, Any]:
    spec = design.spec
    cases = {case.name: _floats(case.utilisation) for case in design.load_cases}
    return {
        "name": spec.name,
        "description": spec.description,
        "frame": "sensor",
        "axes": list(AXIS_NAMES),
        "stiffness_matrix": _floats(design.stiffness_matrix),
        "compliance_matrix": _floats(design.compliance_matrix),
        "range": _floats(design.range),
        "load_at_range": _floats(design.load_at_range),
        "springs": {
            "count": len(design.positions),
            "axial_stiffness": design.axial_stiffness,
            "lateral_stiffness": design.lateral_stiffness,
            "positions": _floats(design.positions),
            "stiffness_matrix": _floats(design.springs_stiffness),
            "preload": spec.springs.preload,
            "prestress_force": _floats(design.prestress_force),
            "nut_travel": _floats(design.nut_travel),
            "compression_min": _floats(design.compression_min),
            "compression_max": _floats(design.compression_max),
        },
        "measurement_units": {
            "count": spec.measurement_units.count,
            "unit_stiffness": list(spec.measurement_units.unit_stiffness),
            "stiffness_matrix": _floats(design.units_stiffness),
        },
        "task_check": {
            "margin": spec.task.margin,
            "utilisation": cases,
            "critical_case": design.load_cases[design.critical_case].name,
            "critical_axis": AXIS_NAMES[design.critical_axis],
        },
    }


def write_sensor_design(spec_path: str | Path, out_dir: str | Path) -> WrittenDesign:
    """Compute a design spec and write `sensor.yaml` into `out_dir`.

    Its layout figure is `fcctl.plots.sensor.write_layout_figure(written.design, out_dir)`.

    Args:
        spec_path: design spec (YAML).
        out_dir: output directory, created when missing; existing files are replaced.

    Raises:
        ConfigError: bad spec (located) or an output directory that cannot be written.
    """
    from fcctl.sensor_design.report import design_table

    design = design_from_file(spec_path)
    out = Path(out_dir)
    sensor_file = out / SENSOR_FILE
    text = sensor_file_text(design, str(Path(spec_path).resolve()))
    try:
        out.mkdir(parents=True, exist_ok=True)
        sensor_file.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise ConfigError.single(str(out), f"cannot write the design: {exc}") from None
    return WrittenDesign(design, design_table(design), sensor_file)


def _floats(array: np.ndarray) -> Any:
    """Nested lists of Python floats (YAML has no numpy types)."""
    return np.asarray(array, dtype=float).tolist()
