"""Field types and YAML loading with located errors, shared by every config format.

Experiment configs (`fcctl.config`), sensor design specs and results (`fcctl.sensor_design`),
sweep and comparison specs are each a pydantic model built on `Model` and the field types of
`fcctl.schema.fields`, read with `read_yaml` and validated with `validate`, which reports every
problem as `file:line:col: dotted.path: message` (`fcctl.schema.loader`).

This is the bottom of the config layers: it imports nothing of fcctl but `fcctl.errors`.
"""

from fcctl.schema.fields import (
    Finite,
    Matrix6,
    Model,
    NonNegative,
    NonNegativeVec6,
    Positive,
    PositiveVec6,
    Vec3,
    Vec6,
    check_stiffness_matrix,
)
from fcctl.schema.loader import (
    CROSS_SECTION_ERROR,
    PathKey,
    YamlDocument,
    apply_override_values,
    apply_overrides,
    dump_yaml,
    files_read_once,
    parse_yaml,
    read_once,
    read_yaml,
    resolve_file,
    shipped_configs,
    validate,
    yaml_data,
)

__all__ = [
    "CROSS_SECTION_ERROR",
    "Finite",
    "Matrix6",
    "Model",
    "NonNegative",
    "NonNegativeVec6",
    "PathKey",
    "Positive",
    "PositiveVec6",
    "Vec3",
    "Vec6",
    "YamlDocument",
    "apply_override_values",
    "apply_overrides",
    "check_stiffness_matrix",
    "dump_yaml",
    "files_read_once",
    "parse_yaml",
    "read_once",
    "read_yaml",
    "resolve_file",
    "shipped_configs",
    "validate",
    "yaml_data",
]
