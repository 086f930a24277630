"""Every experiment config model under one name, for importers that want them together.

The models live in one module per section (`fcctl.config.robot`, `.tool`, `.sensor`,
`.contact`, `.interface`, `.tracking`, `.controller`, `.controller_model`, `.task`, `.plant`),
the whole experiment in `fcctl.config.experiment`, its checks across sections in
`fcctl.config.checks` and derived quantities in `fcctl.config.derived`. The field types are
in `fcctl.schema` (shared with the other config formats) and `fcctl.config.common`.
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
from fcctl.config.controller_model import (
    ControllerModelConfig,
    SensorModelConfig,
    ToolModelConfig,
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

__all__ = [
    "STAGES",
    "ApproachConfig",
    "ContactConfig",
    "ControllerConfig",
    "ControllerModelConfig",
    "ConveyorConfig",
    "DetectionConfig",
    "DirectConfig",
    "ExperimentConfig",
    "FrictionConfig",
    "ImpedanceConfig",
    "InterfaceConfig",
    "LoggingConfig",
    "MoveConfig",
    "ObjectConfig",
    "PacketConfig",
    "PacketIndices",
    "PlantConfig",
    "PoseConfig",
    "Probability",
    "RobotConfig",
    "SensorConfig",
    "SensorModelConfig",
    "ServoConfig",
    "Stage",
    "SurfaceStepConfig",
    "TareConfig",
    "TaskConfig",
    "TcpAxis",
    "ToolConfig",
    "ToolModelConfig",
    "TrackingConfig",
    "check_stiffness_matrix",
    "cross_field_problems",
    "horizon_from_time_constants",
    "interface_cycles",
    "resolve_derived",
    "servo_time_constant",
]
