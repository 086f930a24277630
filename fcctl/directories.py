"""The directories fcctl writes, told apart by the file that marks them, and their figures.

    DIR/sweep.yaml     a sweep (`fcctl sweep`): figures by `fcctl.sweeps.plot_sweep`
    DIR/compare.yaml   a comparison (`fcctl compare`): `fcctl.comparisons.plot_comparison`
    anything else      a run (`fcctl simulate`): `fcctl.plots.plot_run`

This sits above fcctl.sweeps and fcctl.comparisons (which read their directories and call the
figure code in fcctl.plots), so that fcctl.plots never imports either of them. The sweep and
comparison packages are imported only for their kind of directory, by name, so that a run
is plotted without them.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from pathlib import Path
from typing import cast

from fcctl.errors import ConfigError

#: A directory holding this file is a sweep, not a run.
SWEEP_FILE = "sweep.yaml"
#: A directory holding this file is a comparison (`fcctl compare`).
COMPARE_FILE = "compare.yaml"

#: Per kind of directory: the file that marks it, what it is, and the module and function
#: that write its figures.
PLOTTERS = (
    (SWEEP_FILE, "sweep", "fcctl.sweeps", "plot_sweep"),
    (COMPARE_FILE, "comparison", "fcctl.comparisons", "plot_comparison"),
)


def plot_directory(path: Path) -> list[Path]:
    """Write the figures of a run, sweep or comparison directory; returns the files written.

    Raises:
        ConfigError: see `fcctl.plots.plot_run`; for a sweep or comparison, also when its
            plots are not available in this installation.
        FcctlError: the sweep's or comparison's own errors (`fcctl.plots.sweep.PlotError`).
    """
    path = Path(path)
    for marker, kind, module, function in PLOTTERS:
        if (path / marker).is_file():
            return _plotter(path, marker, kind, module, function)(path)
    from fcctl.plots import plot_run

    return plot_run(path)


def _plotter(
    path: Path, marker: str, kind: str, module_name: str, function: str
) -> Callable[[Path], list[Path]]:
    """`module_name.function`, imported only for a directory of its kind."""
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name != module_name:
            raise  # a broken dependency inside the package is a bug, not bad input
        module = None
    plotter = getattr(module, function, None)
    if plotter is None:
        raise ConfigError.single(
            str(path),
            f"is a {kind} directory ({marker}) but {kind} plots are not available in this "
            f"installation (no {module_name}.{function})",
        )
    return cast(Callable[[Path], list[Path]], plotter)
