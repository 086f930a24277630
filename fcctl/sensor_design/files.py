"""Design specs and results as files: located loading, `sensor.yaml`, the output directory.

Every problem in a spec is a `ConfigError` with `file:line:col: dotted.path: message`, both for
field errors (pydantic) and for design errors (`SpecError` from the model, located here).
`stiffness_from_design_file` is what loading an experiment config (`fcctl.config`, which sits
above this package) calls for `sensor: {design: ...}`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, field_validator

from fcctl.errors import ConfigError, Problem
from fcctl.files import write_atomic
from fcctl.schema import (
    Matrix6,
    PositiveVec6,
    Vec6,
    YamlDocument,
    check_stiffness_matrix,
    dump_yaml,
    read_yaml,
    validate,
)
from fcctl.sensor_design.model import SensorDesign, SpecError, design_sensor
from fcctl.sensor_design.spec import SensorDesignSpec

SENSOR_FILE = "sensor.yaml"

AXIS_NAMES = ("x", "y", "z", "alpha", "beta", "gamma")

#: Keys that mark a design spec (as opposed to a `fcctl design-sensor` result).
SPEC_KEYS = ("measurement_units", "springs")

__all__ = [
    "SENSOR_FILE",
    "SPEC_KEYS",
    "DesignResultFile",
    "WrittenDesign",
    "design_from_document",
    "design_from_file",
    "sensor_file_text",
    "stiffness_from_design_file",
    "write_design",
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


class DesignResultFile(BaseModel):
    """The keys of a `sensor.yaml` that an experiment reads; the others are for people."""

    model_config = ConfigDict(frozen=True, extra="ignore")

    stiffness_matrix: Matrix6
    range: PositiveVec6 | None = None
    prestress_wrench: Vec6 | None = None

    @field_validator("stiffness_matrix")
    @classmethod
    def _stiffness(cls, value: Matrix6) -> Matrix6:
        check_stiffness_matrix(np.array(value))
        return value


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


def design_from_document(doc: YamlDocument) -> SensorDesign:
    """Validate a parsed spec and compute the design; every problem located in `doc`.

    Raises:
        ConfigError: field errors and design errors, as `file:line:col: dotted.path: message`.
    """
    spec = validate(doc, SensorDesignSpec)
    try:
        return design_sensor(spec)
    except SpecError as exc:
        location, dotted = doc.locate(exc.path)
        raise ConfigError([Problem(location, dotted, exc.message)]) from None


def design_from_file(path: str | Path) -> SensorDesign:
    """Read a design spec (YAML) and compute the sensor.

    Raises:
        ConfigError: unreadable file, YAML syntax, bad fields or an infeasible design, located.
    """
    return design_from_document(read_yaml(path))


def stiffness_from_design_file(
    path: str | Path,
) -> tuple[Matrix6, PositiveVec6 | None, Vec6 | None]:
    """Stiffness, range and pre-stress of a sensor design file, for an experiment config.

    `path` is either a result of `fcctl design-sensor` (it has `stiffness_matrix`) or a design
    spec (it has `measurement_units` and `springs`), which is computed here.

    Returns:
        The 6×6 stiffness at the sensor centre, sensor frame, SI; the ± measurable range per
        axis [m, rad]; and the springs' pre-stress wrench on the moving flange at zero
        deflection [N, N m] (`SensorDesign.prestress_wrench`). The last two are None when a
        result file does not give them.

    Raises:
        ConfigError: located, for either kind of file.
    """
    doc = read_yaml(path)
    data = doc.data
    if "stiffness_matrix" not in data:
        if not any(key in data for key in SPEC_KEYS):
            raise ConfigError.single(
                str(path),
                "sensor design has neither 'stiffness_matrix' (a `fcctl design-sensor` result) "
                "nor 'measurement_units' and 'springs' (a design spec)",
                line=1,
                column=1,
            )
        design = design_from_document(doc)
        result = DesignResultFile.model_validate(
            {
                "stiffness_matrix": _floats(design.stiffness_matrix),
                "range": _floats(design.range),
                "prestress_wrench": _floats(design.prestress_wrench),
            }
        )
    else:
        result = validate(doc, DesignResultFile)
    return result.stiffness_matrix, result.range, result.prestress_wrench


def sensor_file_text(design: SensorDesign, source: str) -> str:
    """Text of `sensor.yaml`: a header comment, then plain YAML; `source` names the spec."""
    return _HEADER.format(source=source) + dump_yaml(sensor_file_data(design))


def sensor_file_data(design: SensorDesign) -> dict[str, Any]:
    """The content of `sensor.yaml` as plain data (also `fcctl design-sensor --json`)."""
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
        "prestress_wrench": _floats(design.prestress_wrench),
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
        out_dir: output directory, created when missing; an existing sensor.yaml is
            replaced (`fcctl design-sensor` refuses a non-empty one without --overwrite).

    Raises:
        ConfigError: bad spec (located) or an output directory that cannot be written.
    """
    doc = read_yaml(spec_path)  # its source is the file read: a shipped one for a name
    return write_design(design_from_document(doc), out_dir, str(Path(doc.source).resolve()))


def write_design(design: SensorDesign, out_dir: str | Path, source: str) -> WrittenDesign:
    """Write a computed design as `sensor.yaml` into `out_dir`; `source` names its spec in
    the file's header.

    Raises:
        ConfigError: the output directory cannot be written.
    """
    from fcctl.sensor_design.report import design_table

    out = Path(out_dir)
    sensor_file = out / SENSOR_FILE
    text = sensor_file_text(design, source)
    try:
        out.mkdir(parents=True, exist_ok=True)
        write_atomic(sensor_file, text)
    except OSError as exc:
        raise ConfigError.single(str(out), f"cannot write the design: {exc}") from None
    return WrittenDesign(design, design_table(design), sensor_file)


def _floats(array: np.ndarray) -> Any:
    """Nested lists of Python floats (YAML has no numpy types)."""
    return np.asarray(array, dtype=float).tolist()
