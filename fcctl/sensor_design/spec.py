"""The design spec models, which moved to `fcctl.config.sensor_design_spec` (an experiment
config may name a spec, and the config depends on nothing above it); re-exported here."""

from fcctl.config.sensor_design_spec import (
    AXES,
    LOAD_UNITS,
    MeasurementUnitsSpec,
    PatternSpec,
    SensorDesignSpec,
    SpringsSpec,
    SpringStiffnessSpec,
    SpringTargetsSpec,
    TaskSpec,
    ToolSpec,
)

__all__ = [
    "AXES",
    "LOAD_UNITS",
    "MeasurementUnitsSpec",
    "PatternSpec",
    "SensorDesignSpec",
    "SpringStiffnessSpec",
    "SpringTargetsSpec",
    "SpringsSpec",
    "TaskSpec",
    "ToolSpec",
]
