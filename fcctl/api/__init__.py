"""fcctl's Python API: what the commands do, from a notebook or a script (docs/api.md).

    run = fcctl.simulate("paper/point_surface", stage="4.4", overrides={"task.duration": 3.0})
    run.metrics["4.4"]["drift_x_mm"]
    run["4.4"].signal("desired_pose").values      # (n, 7) with .time [s]
    run.figures()                                   # the figures of `fcctl plot`

`fcctl` itself exports these names lazily (PEP 562), so that `import fcctl` stays cheap.
"""

from fcctl.api.configs import ConfigLike, Overrides, StageLike, load_config
from fcctl.api.runs import Run, StageRun, load_run, simulate
from fcctl.api.studies import (
    ComparisonResults,
    SensorDesignResult,
    SweepResults,
    compare,
    design_sensor,
    load_comparison_results,
    load_sweep_results,
    sweep,
)
from fcctl.api.tables import Series, Signals

__all__ = [
    "ComparisonResults",
    "ConfigLike",
    "Overrides",
    "Run",
    "SensorDesignResult",
    "Series",
    "Signals",
    "StageLike",
    "StageRun",
    "SweepResults",
    "compare",
    "design_sensor",
    "load_comparison_results",
    "load_config",
    "load_run",
    "load_sweep_results",
    "simulate",
    "sweep",
]
