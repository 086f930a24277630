"""Design of a large compliant force-torque sensor from small units and springs (paper §5).

`design_from_file(spec)` computes a design spec, `write_sensor_design(spec, out)` also writes
`sensor.yaml` (key `stiffness_matrix`, for `sensor: {design: ...}` in an experiment), and
`stiffness_from_design_file(path)` is what the experiment loader calls. The layout figure is
drawn by `fcctl.plots.sensor`.
"""

from fcctl.sensor_design.files import (
    SENSOR_FILE,
    WrittenDesign,
    design_from_file,
    sensor_file_text,
    stiffness_from_design_file,
    write_sensor_design,
)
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
    "SENSOR_FILE",
    "LoadCase",
    "SensorDesign",
    "SensorDesignSpec",
    "SpecError",
    "WrittenDesign",
    "design_from_file",
    "design_sensor",
    "sensor_file_text",
    "spring_stiffness_matrix",
    "springs_stiffness_matrix",
    "stiffness_from_design_file",
    "units_stiffness_matrix",
    "write_sensor_design",
]
