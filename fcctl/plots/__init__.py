"""Paper-style figures of a run directory, from its logs alone (paper §6, Fig. 9-12).

`plot_run(run_dir)` reads a run directory written by `fcctl simulate` (`read_run`), builds the
figures (`position_figure`, `orientation_figure`, `delta_force_figure`, each returning a
matplotlib `Figure` and never showing it) and writes each as PNG and PDF into the run
directory, named after the paper figure it reproduces (`figure_names`). `plot_directory`
also accepts a sweep directory and hands it to the sweep's own plots.

matplotlib is imported only inside the functions that draw (Agg canvas, no pyplot state).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from pathlib import Path
from typing import cast

from fcctl.errors import ConfigError
from fcctl.plots.figures import (
    LEGEND,
    FigureNames,
    delta_force_figure,
    figure_names,
    orientation_figure,
    position_figure,
    stage_label,
)
from fcctl.plots.run import RunLogs, StageLog, read_run

__all__ = [
    "FORMATS",
    "LEGEND",
    "SWEEP_FILE",
    "FigureNames",
    "RunLogs",
    "StageLog",
    "delta_force_figure",
    "figure_names",
    "orientation_figure",
    "plot_directory",
    "plot_run",
    "position_figure",
    "read_run",
    "stage_label",
]

#: File formats every figure is written in.
FORMATS = ("png", "pdf")
#: A directory holding this file is a sweep, not a run.
SWEEP_FILE = "sweep.yaml"

_PNG_DPI = 150


def plot_run(run_dir: Path) -> list[Path]:
    """Write the figures of a run into its directory, from its logs alone.

    For an experiment NAME: desired x [mm] and desired tilt β [mrad] over time, one curve per
    stage (``fig09_x``/``fig10_beta`` for point_surface, ``fig11_x``/``fig12_beta`` for
    form_fit, else ``NAME_x``/``NAME_beta``), and δ with the contact force
    (``fig09_10_delta_force``, ``fig11_12_delta_force``, else ``NAME_delta_force``); each
    as .png and .pdf. Existing files of these names are replaced.

    Args:
        run_dir: run directory written by `fcctl simulate` (config.yaml, summary.json, logs).

    Returns:
        The written files, PNG before PDF for each figure.

    Raises:
        ConfigError: not a run directory, no stage logs, an unreadable log, or the figures
            cannot be written; the message names the path.
    """
    run_dir = Path(run_dir)
    run = read_run(run_dir)
    names = figure_names(run.name)
    written: list[Path] = []
    for stem, build in (
        (names.x, position_figure),
        (names.beta, orientation_figure),
        (names.delta_force, delta_force_figure),
    ):
        figure = build(run)
        for fmt in FORMATS:
            path = run_dir / f"{stem}.{fmt}"
            try:
                figure.savefig(
                    path,
                    format=fmt,
                    dpi=_PNG_DPI,
                    bbox_inches="tight",
                    pad_inches=0.05,
                    # no creation date: the same logs give the same PDF
                    metadata={"CreationDate": None} if fmt == "pdf" else None,
                )
            except OSError as exc:
                raise ConfigError.single(str(path), f"cannot write the figure: {exc}") from None
            written.append(path)
    return written


def plot_directory(path: Path) -> list[Path]:
    """Write the figures of a run directory, or of a sweep directory (one with sweep.yaml).

    Raises:
        ConfigError: see `plot_run`; for a sweep, also when the sweep plots are not available
            in this installation.
    """
    path = Path(path)
    if (path / SWEEP_FILE).is_file():
        return _sweep_plotter(path)(path)
    return plot_run(path)


def _sweep_plotter(path: Path) -> Callable[[Path], list[Path]]:
    """`fcctl.sweep.plots.plot_sweep`, imported only for a sweep directory."""
    try:
        module = importlib.import_module("fcctl.sweep.plots")
    except ModuleNotFoundError as exc:
        if exc.name not in {"fcctl.sweep", "fcctl.sweep.plots"}:
            raise  # a broken dependency inside the sweep plots is a bug, not bad input
        module = None
    plot_sweep = getattr(module, "plot_sweep", None)
    if plot_sweep is None:
        raise ConfigError.single(
            str(path),
            f"is a sweep directory ({SWEEP_FILE}) but sweep plots are not available in this "
            "installation (no fcctl.sweep.plots.plot_sweep)",
        )
    return cast(Callable[[Path], list[Path]], plot_sweep)
