"""The design model (stiffness, ranges and checks of the sensor), which moved to
`fcctl.config.sensor_design_model` (loading an experiment config computes a design spec it
names, and the config depends on nothing above it); re-exported here."""

from fcctl.config.sensor_design_model import (
    COINCIDENCE_TOLERANCE,
    DIRECTIONS,
    SINGULAR_TOLERANCE,
    FieldPath,
    LoadCase,
    SensorDesign,
    SpecError,
    design_sensor,
    pattern_positions,
    point_motion_transform,
    spring_positions,
    spring_stiffness_matrix,
    springs_stiffness_matrix,
    units_stiffness_matrix,
    weakest_direction,
)

__all__ = [
    "COINCIDENCE_TOLERANCE",
    "DIRECTIONS",
    "SINGULAR_TOLERANCE",
    "FieldPath",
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
