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
from typing import TYPE_CHECKING, cast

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
from fcctl.plots.files import FORMATS, save_figure
from fcctl.plots.run import RunLogs, StageLog, read_run

if TYPE_CHECKING:
    from matplotlib.figure import Figure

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
#: A directory holding this file is a sweep, not a run.
SWEEP_FILE = "sweep.yaml"
#: A directory holding this file is a comparison (`fcctl compare`).
COMPARE_FILE = "compare.yaml"


def plot_run(run_dir: Path) -> list[Path]:
    """Write the figures of a run into its directory, from its logs alone.

    For an experiment NAME: desired x [mm] and desired tilt β [mrad] over time, one curve per
    stage (``fig09_x``/``fig10_beta`` for point_surface, ``fig11_x``/``fig12_beta`` for
    form_fit, else ``NAME_x``/``NAME_beta``), and δ with the contact force
    (``fig09_10_delta_force``, ``fig11_12_delta_force``, else ``NAME_delta_force``); and
    for the §2 features a run used (their topics are in its logs) ``NAME_interface``,
    ``NAME_tracking``, ``NAME_impedance``, ``NAME_feedforward`` (`SECTION2_FIGURES`); each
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
    figures = [
        (names.x, position_figure(run)),
        (names.beta, orientation_figure(run)),
        (names.delta_force, delta_force_figure(run)),
        *_section2_figures(run),
    ]
    for stem, figure in figures:
        written += save_figure(figure, run_dir / stem)
    return written


#: §2 figures of a run: (file suffix, the topic that marks the feature, panels).
SECTION2_FIGURES = (
    ("interface", "/fcctl/interface/state", ("interface", "normal_force")),
    ("tracking", "/fcctl/object/tracking", ("tracking", "normal_force", "modification")),
    ("impedance", "/fcctl/impedance/state", ("modification", "normal_force")),
    ("feedforward", "/fcctl/robot/feedforward_wrench", ("pose_error", "normal_force")),
)


def _section2_figures(run: RunLogs) -> list[tuple[str, Figure]]:
    """NAME_interface, NAME_tracking, NAME_impedance, NAME_feedforward: for each §2 feature
    whose topic a stage log has, its signals over time, one line per stage."""
    from fcctl.plots.section2 import has_topic, read_signals, time_series_figure

    present = [
        (kind, panels)
        for kind, topic, panels in SECTION2_FIGURES
        if any(has_topic(log.path, topic) for log in run.stages)
    ]
    if not present:
        return []
    curves = [(stage_label(log), read_signals(log.path)) for log in run.stages]
    return [
        (f"{run.name}_{kind}", time_series_figure(curves, panels, f"experiment {run.name}: {kind}"))
        for kind, panels in present
    ]


def plot_directory(path: Path) -> list[Path]:
    """Write the figures of a run directory, or of a sweep directory (one with sweep.yaml).

    Raises:
        ConfigError: see `plot_run`; for a sweep, also when the sweep plots are not available
            in this installation.
    """
    path = Path(path)
    if (path / SWEEP_FILE).is_file():
        return _sweep_plotter(path)(path)
    if (path / COMPARE_FILE).is_file():
        from fcctl.compare.plots import plot_comparison

        return plot_comparison(path)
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
