"""The whole experiment: one model with a field per section, checked across sections."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator
from pydantic_core import PydanticCustomError

from fcctl.config.checks import cross_field_problems
from fcctl.config.contact import ContactConfig
from fcctl.config.controller import ControllerConfig
from fcctl.config.interface import InterfaceConfig
from fcctl.config.plant import LoggingConfig, PlantConfig
from fcctl.config.robot import RobotConfig
from fcctl.config.sensor import SensorConfig
from fcctl.config.task import TaskConfig
from fcctl.config.tool import ToolConfig
from fcctl.config.tracking import TrackingConfig
from fcctl.schema import CROSS_SECTION_ERROR, Model


class ExperimentConfig(Model):
    """One simulated experiment."""

    name: str = "experiment"
    description: str = ""
    seed: Annotated[int, Field(ge=0)] = 0
    robot: RobotConfig = RobotConfig()
    tool: ToolConfig
    sensor: SensorConfig
    contact: ContactConfig = ContactConfig()
    interface: InterfaceConfig = InterfaceConfig()
    tracking: TrackingConfig = TrackingConfig()
    controller: ControllerConfig
    task: TaskConfig
    plant: PlantConfig = PlantConfig()
    logging: LoggingConfig = LoggingConfig()

    @model_validator(mode="after")
    def _consistent_across_sections(self) -> ExperimentConfig:
        # One error carrying every problem with its own field path: the loader locates each
        # at its field (a plain ValueError here would point at the document as a whole).
        problems = cross_field_problems(self)
        if problems:
            raise PydanticCustomError(
                CROSS_SECTION_ERROR,
                "{summary}",
                {
                    "summary": "; ".join(f"{path}: {message}" for path, message in problems),
                    "problems": tuple(problems),
                },
            )
        return self
