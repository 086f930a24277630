"""The file behind `sensor: {design: ...}`: a `fcctl design-sensor` result or a design spec.

Either way the experiment takes the stiffness (and the range, when the file gives one) from it;
every problem in the file is a `ConfigError` located in that file, both field errors (pydantic)
and design errors (`SpecError` of the design model, located here).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, field_validator

from fcctl.config.sensor_design_model import SensorDesign, SpecError, design_sensor
from fcctl.config.sensor_design_spec import SensorDesignSpec
from fcctl.errors import ConfigError, Problem
from fcctl.schema import (
    Matrix6,
    PositiveVec6,
    YamlDocument,
    check_stiffness_matrix,
    read_yaml,
    validate,
)

#: Keys that mark a design spec (as opposed to a `fcctl design-sensor` result).
SPEC_KEYS = ("measurement_units", "springs")


class DesignResultFile(BaseModel):
    """The keys of a `sensor.yaml` that an experiment reads; the others are for people."""

    model_config = ConfigDict(frozen=True, extra="ignore")

    stiffness_matrix: Matrix6
    range: PositiveVec6 | None = None

    @field_validator("stiffness_matrix")
    @classmethod
    def _stiffness(cls, value: Matrix6) -> Matrix6:
        check_stiffness_matrix(np.array(value))
        return value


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


def stiffness_from_design_file(path: str | Path) -> tuple[Matrix6, PositiveVec6 | None]:
    """Stiffness (and range, when given) of a sensor design file, for an experiment config.

    `path` is either a result of `fcctl design-sensor` (it has `stiffness_matrix`) or a design
    spec (it has `measurement_units` and `springs`), which is computed here.

    Returns:
        The 6×6 stiffness at the sensor centre, sensor frame, SI; and the ± measurable range
        per axis [m, rad], or None when a result file does not give it.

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
            {"stiffness_matrix": _floats(design.stiffness_matrix), "range": _floats(design.range)}
        )
    else:
        result = validate(doc, DesignResultFile)
    return result.stiffness_matrix, result.range


def _floats(array: np.ndarray) -> Any:
    """Nested lists of Python floats (YAML has no numpy types)."""
    return np.asarray(array, dtype=float).tolist()
