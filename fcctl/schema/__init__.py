"""Field types and YAML loading with located errors, shared by every config format.

Experiment configs (`fcctl.config`), sensor design specs and results (`fcctl.sensor_design`),
sweep and comparison specs are each a pydantic model built on `Model` and the field types of
`fcctl.schema.fields`, read with `read_yaml` (held to the limits of `fcctl.schema.bounds`) and
validated with `validate`, which reports every problem as `file:line:col: dotted.path: message`
(`fcctl.schema.loader`).

This is the bottom of the config layers: it imports nothing of fcctl but `fcctl.errors`.
"""

from fcctl.schema.bounds import YamlLimits, format_bytes
from fcctl.schema.fields import (
    FileName,
    Finite,
    Integer,
    Matrix6,
    Model,
    NonNegative,
    NonNegativeVec6,
    Positive,
    PositiveVec6,
    Real,
    Vec3,
    Vec6,
    check_stiffness_matrix,
    control_characters,
    escaped,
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
    "FileName",
    "Finite",
    "Integer",
    "Matrix6",
    "Model",
    "NonNegative",
    "NonNegativeVec6",
    "PathKey",
    "Positive",
    "PositiveVec6",
    "Real",
    "Vec3",
    "Vec6",
    "YamlDocument",
    "YamlLimits",
    "apply_override_values",
    "apply_overrides",
    "check_stiffness_matrix",
    "control_characters",
    "dump_yaml",
    "escaped",
    "files_read_once",
    "format_bytes",
    "parse_yaml",
    "read_once",
    "read_yaml",
    "resolve_file",
    "shipped_configs",
    "validate",
    "yaml_data",
]
