"""Parameter sweeps: a spec of axes over config paths, run locally or on a Dask cluster.

    sweep = load_sweep("configs/sweeps/drift_vs_friction.yaml")   # validates every run
    result = run_sweep(sweep, Path("runs/friction"), executor=LocalExecutor(2))
    plot_sweep(Path("runs/friction"))                              # into DIR/figures/

Every finished run is recorded at once under DIR/points/; running the same sweep into the same
directory again does only what is missing. See `fcctl.sweeps.results` for the directory layout.
"""

from __future__ import annotations

from fcctl.sweeps.cluster import DaskExecutor, SchedulerUnreachable
from fcctl.sweeps.executors import (
    Executor,
    ExecutorError,
    InfrastructureLost,
    InProcessExecutor,
    LocalExecutor,
)
from fcctl.sweeps.points import Run, Sweep, available_metrics, load_sweep
from fcctl.sweeps.results import is_sweep_directory, plot_sweep, read_records
from fcctl.sweeps.run import SweepProgress, SweepResult, run_sweep, write_tables
from fcctl.sweeps.spec import AxisSpec, RandomSpec, RangeSpec, SweepSpec

__all__ = [
    "AxisSpec",
    "DaskExecutor",
    "Executor",
    "ExecutorError",
    "InProcessExecutor",
    "InfrastructureLost",
    "LocalExecutor",
    "RandomSpec",
    "RangeSpec",
    "Run",
    "SchedulerUnreachable",
    "Sweep",
    "SweepProgress",
    "SweepResult",
    "SweepSpec",
    "available_metrics",
    "is_sweep_directory",
    "load_sweep",
    "plot_sweep",
    "read_records",
    "run_sweep",
    "write_tables",
]
