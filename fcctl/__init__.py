"""fcctl: force control with compliant sensors for position-controlled robots.

The Python API (docs/api.md), exported here and imported on first use, so that `import fcctl`
costs nothing (PEP 562):

    import fcctl

    run = fcctl.simulate("paper/point_surface", stage="all", overrides={"task.duration": 3.0})
    run.metrics["4.4"]                  # per stage, as summary.json
    run["4.4"].signal("desired_pose")   # named arrays with their time
    fcctl.load_run("runs/point_surface")
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

if TYPE_CHECKING:  # the names as mypy and editors see them
    from fcctl.api import (
        ComparisonResults,
        Run,
        SensorDesignResult,
        Series,
        Signals,
        StageRun,
        SweepResults,
        compare,
        design_sensor,
        load_comparison_results,
        load_config,
        load_run,
        load_sweep_results,
        simulate,
        sweep,
    )
    from fcctl.errors import ConfigError, FcctlError, RunInterrupted, SimulationError

__all__ = [
    "ComparisonResults",
    "ConfigError",
    "FcctlError",
    "Run",
    "RunInterrupted",
    "SensorDesignResult",
    "Series",
    "Signals",
    "SimulationError",
    "StageRun",
    "SweepResults",
    "__version__",
    "compare",
    "design_sensor",
    "load_comparison_results",
    "load_config",
    "load_run",
    "load_sweep_results",
    "simulate",
    "sweep",
]

#: The exported names that `fcctl.errors` defines; `fcctl.api` defines the others.
_ERRORS = frozenset({"ConfigError", "FcctlError", "RunInterrupted", "SimulationError"})


def __getattr__(name: str) -> Any:
    if name not in __all__:
        raise AttributeError(f"module 'fcctl' has no attribute {name!r}")
    import importlib

    module = importlib.import_module("fcctl.errors" if name in _ERRORS else "fcctl.api")
    value = getattr(module, name)
    globals()[name] = value  # once imported, an attribute like any other
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
