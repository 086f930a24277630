"""All of fcctl's figures: paper-style figures of a run, from its logs alone (paper §6,
Fig. 9-12), and those of sweeps, comparisons and sensor designs.

`plot_run(run_dir)` reads a run directory written by `fcctl simulate` (`read_run`), builds the
figures (`run_figures`: `position_figure`, `orientation_figure`, `delta_force_figure` and
those of the §2 features, each a matplotlib `Figure` that is never shown) and writes each as
PNG and PDF into the run directory, named after the paper figure it reproduces
(`figure_names`). A run in memory gives the same figures through `RunLogs.from_records`.

    fcctl.plots.sweep        each metric of a sweep against its axes (from its records)
    fcctl.plots.comparison   the metrics, time series and trade-off of a comparison
    fcctl.plots.sensor       the layout of a sensor design (paper §5, Fig. 7)

The sweep and comparison figures take plain data (the records, the summary); reading those
directories is `fcctl.sweeps` and `fcctl.comparisons`, which call down here, never the reverse
(`fcctl.directories.plot_directory` tells the kinds of directory apart for `fcctl plot`).

matplotlib is imported only inside the functions that draw (Agg canvas, no pyplot state).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from fcctl.plots.figures import (
    LEGEND,
    FigureNames,
    delta_force_figure,
    figure_names,
    orientation_figure,
    position_figure,
    stage_label,
)
from fcctl.plots.files import FORMATS, save_figure, save_figures
from fcctl.plots.run import RunLogs, StageLog, read_run

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "FORMATS",
    "LEGEND",
    "FigureNames",
    "RunLogs",
    "StageLog",
    "delta_force_figure",
    "figure_names",
    "incomplete_note",
    "orientation_figure",
    "plot_run",
    "position_figure",
    "read_run",
    "run_figures",
    "save_figure",
    "save_figures",
    "stage_label",
    "write_run_figures",
]


def plot_run(run_dir: Path) -> list[Path]:
    """Write the figures of a run into its directory, from its logs alone.

    For an experiment NAME: desired x [mm] and desired tilt β [mrad] over time, one curve per
    stage (``fig09_x``/``fig10_beta`` for point_surface, ``fig11_x``/``fig12_beta`` for
    form_fit, else ``NAME_x``/``NAME_beta``), and δ with the contact force
    (``fig09_10_delta_force``, ``fig11_12_delta_force``, else ``NAME_delta_force``); and
    for the §2 features a run used (their topics are in its logs) ``NAME_interface``,
    ``NAME_tracking``, ``NAME_impedance``, ``NAME_feedforward`` (`FEATURE_FIGURES`); each
    as .png and .pdf. Existing files of these names are replaced.

    Args:
        run_dir: run directory written by `fcctl simulate` (config.yaml, summary.json, logs).

    Returns:
        The written files, PNG before PDF for each figure.

    Raises:
        ConfigError: not a run directory, no stage logs, an unreadable log, or the figures
            cannot be written; the message names the path.
        IncompleteRunError: a run that is not complete and has no stage log at all (one
            with some is drawn, with the note `incomplete_note`).
    """
    return write_run_figures(read_run(Path(run_dir)))


def write_run_figures(run: RunLogs) -> list[Path]:
    """Write the figures of a run read back (`read_run`) into its directory, as `plot_run`
    does; a run that is not complete says so in each figure and in the files' metadata
    (PNG Description, PDF Subject)."""
    if run.directory is None:
        raise ValueError("a run in memory has no directory to write its figures into")
    directory = run.directory
    figures = [(figure, directory / stem) for stem, figure in run_figures(run)]
    return save_figures(figures, note=incomplete_note(run))


def incomplete_note(run: RunLogs) -> str | None:
    """``incomplete: stage 4.4 killed, logged up to t = 3.20 s; ...``, or None for a run
    that completed."""
    return f"incomplete: {'; '.join(run.incomplete)}" if run.incomplete else None


def run_figures(run: RunLogs) -> list[tuple[str, Figure]]:
    """The figures `plot_run` writes, as (file stem, matplotlib Figure), in its order.

    `run` is a run directory read back (`read_run`) or a run in memory
    (`RunLogs.from_records`). A run that is not complete (`RunLogs.incomplete`) carries the
    note `incomplete_note` above each figure (a text with gid ``incomplete``).
    """
    names = figure_names(run.name)
    figures = [
        (names.x, position_figure(run)),
        (names.beta, orientation_figure(run)),
        (names.delta_force, delta_force_figure(run)),
        *_feature_figures(run),
    ]
    note = incomplete_note(run)
    if note is not None:  # above everything else, in red: the curves are not the whole run
        for _, figure in figures:
            figure.text(
                0.5,
                1.0,
                note,
                ha="center",
                va="bottom",
                color="#b00000",
                fontsize=10.0,
                gid="incomplete",
            )
    return figures


#: Figures of the §2 features a run used: (file suffix, the record group that marks the
#: feature, panels of `fcctl.plots.time_series.SIGNALS`).
FEATURE_FIGURES = (
    ("interface", "interface", ("interface", "normal_force")),
    ("tracking", "tracking", ("tracking", "normal_force", "modification")),
    ("impedance", "impedance", ("modification", "normal_force")),
    ("feedforward", "feedforward", ("pose_error", "normal_force")),
)


def _feature_figures(run: RunLogs) -> list[tuple[str, Figure]]:
    """NAME_interface, NAME_tracking, NAME_impedance, NAME_feedforward: for each §2 feature
    that a stage log recorded, its signals over time, one line per stage."""
    from fcctl.plots.time_series import stage_signals, time_series_figure

    present = [
        (kind, panels)
        for kind, group, panels in FEATURE_FIGURES
        if any(log.record.has(group) for log in run.stages)
    ]
    if not present:
        return []
    curves = [(stage_label(log), stage_signals(log.record)) for log in run.stages]
    return [
        (f"{run.name}_{kind}", time_series_figure(curves, panels, f"experiment {run.name}: {kind}"))
        for kind, panels in present
    ]
