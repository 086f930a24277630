"""Design of a large compliant force-torque sensor from small units and springs (paper §5)."""

from fcctl.sensor_design.model import (
    LoadCase,
    SensorDesign,
    SpecError,
    design_sensor,
    spring_stiffness_matrix,
    springs_stiffness_matrix,
    units_stiffness_matrix,
)
from fcctl.sensor_design.spec import SensorDesignSpec

__all__ = [
    "LoadCase",
    "SensorDesign",
    "SensorDesignSpec",
    "SpecError",
    "design_sensor",
    "spring_stiffness_matrix",
    "springs_stiffness_matrix",
    "units_stiffness_matrix",
]
