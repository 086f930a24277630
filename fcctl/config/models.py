"""Every config model and field type under one name, for importers that want them together.

The models live in one module per section (`fcctl.config.robot`, `.tool`, `.sensor`,
`.contact`, `.interface`, `.tracking`, `.controller`, `.task`, `.plant`), the field types
shared with the other config formats in `fcctl.schema`, those of experiments only in
`fcctl.config.common`, the whole experiment in `fcctl.config.experiment`, its
checks across sections in `fcctl.config.checks` and derived quantities in
`fcctl.config.derived`.
"""

from fcctl.config.checks import cross_field_problems
from fcctl.config.common import PoseConfig
from fcctl.config.contact import (
    ContactConfig,
    ConveyorConfig,
    FrictionConfig,
    ObjectConfig,
    SurfaceStepConfig,
)
from fcctl.config.controller import (
    STAGES,
    ControllerConfig,
    DetectionConfig,
    DirectConfig,
    ImpedanceConfig,
    Stage,
    TareConfig,
    TcpAxis,
)
from fcctl.config.derived import (
    horizon_from_time_constants,
    interface_cycles,
    resolve_derived,
    servo_time_constant,
)
from fcctl.config.experiment import ExperimentConfig
from fcctl.config.interface import InterfaceConfig, PacketConfig, PacketIndices, Probability
from fcctl.config.plant import LoggingConfig, PlantConfig
from fcctl.config.robot import RobotConfig, ServoConfig
from fcctl.config.sensor import SensorConfig, check_stiffness_matrix
from fcctl.config.task import ApproachConfig, MoveConfig, TaskConfig
from fcctl.config.tool import ToolConfig
from fcctl.config.tracking import TrackingConfig
from fcctl.schema import (
    Finite,
    Matrix6,
    Model,
    NonNegative,
    NonNegativeVec6,
    Positive,
    PositiveVec6,
    Vec3,
    Vec6,
)

__all__ = [
    "STAGES",
    "ApproachConfig",
    "ContactConfig",
    "ControllerConfig",
    "ConveyorConfig",
    "DetectionConfig",
    "DirectConfig",
    "ExperimentConfig",
    "Finite",
    "FrictionConfig",
    "ImpedanceConfig",
    "InterfaceConfig",
    "LoggingConfig",
    "Matrix6",
    "Model",
    "MoveConfig",
    "NonNegative",
    "NonNegativeVec6",
    "ObjectConfig",
    "PacketConfig",
    "PacketIndices",
    "PlantConfig",
    "PoseConfig",
    "Positive",
    "PositiveVec6",
    "Probability",
    "RobotConfig",
    "SensorConfig",
    "ServoConfig",
    "Stage",
    "SurfaceStepConfig",
    "TareConfig",
    "TaskConfig",
    "TcpAxis",
    "ToolConfig",
    "TrackingConfig",
    "Vec3",
    "Vec6",
    "check_stiffness_matrix",
    "cross_field_problems",
    "horizon_from_time_constants",
    "interface_cycles",
    "resolve_derived",
    "servo_time_constant",
]
