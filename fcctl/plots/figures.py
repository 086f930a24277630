"""The paper-style figures of a run (paper §6, Fig. 9-12), built from `RunLogs`.

Every function returns a matplotlib `Figure` on an Agg canvas and never shows it (no pyplot
state); save it with `figure.savefig(path)`. One curve per stage in the order none, 4.2, 4.3,
4.4, labelled with the paper's caption of Fig. 9; stages that failed or were interrupted are
dashed and say so in the legend. The legend sits below the axes, never on the data. Later
stages are drawn thinner on top of earlier ones, so that coinciding curves stay visible as
nested lines, and the legend's title names the stages whose plotted data are identical.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fcctl.plots.run import RunLogs, StageLog
from fcctl.plots.style import new_figure, paper_style
from fcctl.status import COMPLETE

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: Legend text of each stage: the caption of the paper's Fig. 9.
LEGEND = {
    "none": "without compensation",
    "4.2": "with compensation according to Section 4.2",
    "4.3": "with compensation according to Section 4.3",
    "4.4": "with compensation according to Section 4.4",
}

#: The data a stage plots in a figure, compared to tell coinciding curves.
Signals = Callable[[StageLog], tuple[np.ndarray, ...]]

TIME_LABEL = "time [s]"
X_LABEL = "desired position x [mm]"
BETA_LABEL = "desired orientation β [mrad]"
DELTA_LABEL = "factor δ (§4.1) [-]"
FORCE_LABEL = "force along tcp z [N]"
DESIRED_FORCE_LABEL = "desired force"

_COLORS = {"none": "tab:blue", "4.2": "tab:orange", "4.3": "tab:green", "4.4": "tab:red"}
_OTHER_COLORS = ("tab:purple", "tab:brown", "tab:pink", "tab:gray")
_WIDTHS = (2.6, 2.0, 1.4, 0.9)


@dataclass(frozen=True)
class FigureNames:
    """File stems of a run's figures and the paper figures they reproduce.

    Attributes:
        x, beta, delta_force: file stems (without .png / .pdf).
        x_figure, beta_figure: the paper's figure, e.g. "Fig. 9", or None for an experiment
            that is not one of the paper's.
        situation: the paper's description of the experiment (its caption), or "".
    """

    x: str
    beta: str
    delta_force: str
    x_figure: str | None = None
    beta_figure: str | None = None
    situation: str = ""


_PAPER = {
    "point_surface": FigureNames(
        "fig09_x",
        "fig10_beta",
        "fig09_10_delta_force",
        "Fig. 9",
        "Fig. 10",
        "point-surface contact without lateral forces",
    ),
    "form_fit": FigureNames(
        "fig11_x",
        "fig12_beta",
        "fig11_12_delta_force",
        "Fig. 11",
        "Fig. 12",
        "point-surface contact with the screws fixed by the form fit",
    ),
}


def figure_names(experiment: str) -> FigureNames:
    """Figure names of an experiment: the paper's for its two experiments, else by name."""
    paper = _PAPER.get(experiment)
    if paper is not None:
        return paper
    return FigureNames(f"{experiment}_x", f"{experiment}_beta", f"{experiment}_delta_force")


def stage_label(log: StageLog) -> str:
    """Legend text of a stage: the paper's caption, marked if the stage did not complete."""
    label = LEGEND.get(log.stage, f"stage {log.stage}")
    return label if log.status == COMPLETE else f"{label} ({log.status})"


def position_figure(run: RunLogs) -> Figure:
    """Vertical component x of the desired position over time, one curve per stage.

    x = 1000 × the x row of the desired pose relative to the reference pose, reference frame
    [mm] (paper Fig. 9 / 11).
    """
    names = figure_names(run.name)
    return _deviation_figure(
        run, 0, 1e3, X_LABEL, "vertical component x of the desired position", names.x_figure
    )


def orientation_figure(run: RunLogs) -> Figure:
    """Tilt β of the desired pose over time, one curve per stage.

    β = 1000 × the β row (rotation about y) of the desired pose relative to the reference
    pose, reference frame [mrad] (paper Fig. 10 / 12).
    """
    names = figure_names(run.name)
    return _deviation_figure(
        run, 4, 1e3, BETA_LABEL, "tilting angle β of the desired pose", names.beta_figure
    )


def delta_force_figure(run: RunLogs) -> Figure:
    """Two panels over time: factor δ of §4.1, and the contact force with the desired force.

    Upper panel: δ of each stage (/fcctl/controller/state). Lower panel: the force the robot
    exerts along tcp z, −f_z of the contact wrench on the tool (/fcctl/contact/wrench, tcp
    frame, ground truth) [N], and the desired force from the controller state, dashed black.
    """
    figure = new_figure((7.5, 7.2))
    with paper_style():
        upper, lower = figure.subplots(2, 1, sharex=True)
        for k, log in enumerate(run.stages):
            _stage_line(upper, k, log, log.controller_time, log.delta)
            _stage_line(lower, k, log, log.plant_time, log.contact_force)
        drawn: list[tuple[np.ndarray, np.ndarray]] = []
        for log in run.stages:  # one desired line per distinct desired-force history
            curve = (log.controller_time, log.desired_force)
            if any(_same(curve, other) for other in drawn):
                continue
            lower.plot(
                *curve,
                color="black",
                linestyle=(0, (5.0, 3.0)),
                linewidth=1.3,
                label=_desired_force_label(run) if not drawn else "_nolegend_",
                zorder=5,
            )
            drawn.append(curve)
        upper.set_ylabel(DELTA_LABEL)
        upper.set_ylim(-0.05, 1.05)
        upper.set_title("factor δ of the point-surface detection (§4.1)")
        lower.set_ylabel(FORCE_LABEL)
        lower.set_xlabel(TIME_LABEL)
        lower.set_title("contact force exerted by the robot (−f_z at the tcp)")
        for axes in (upper, lower):
            _time_axis(axes, run)
        figure.suptitle(_headline(run, "factor δ and contact force", None), fontsize=12.0)
        _legend(
            figure,
            lower,
            run,
            lambda log: (log.controller_time, log.delta, log.plant_time, log.contact_force),
        )
    return figure


# -- helpers ---------------------------------------------------------------------------------


def _deviation_figure(
    run: RunLogs, row: int, scale: float, ylabel: str, quantity: str, paper: str | None
) -> Figure:
    figure = new_figure((7.5, 5.6))
    with paper_style():
        axes = figure.subplots()
        for k, log in enumerate(run.stages):
            _stage_line(axes, k, log, log.controller_time, scale * log.desired_deviation[:, row])
        axes.axhline(0.0, color="0.6", linewidth=0.8, zorder=0)
        axes.set_xlabel(TIME_LABEL)
        axes.set_ylabel(ylabel)
        _time_axis(axes, run)
        axes.set_title(_headline(run, quantity, paper))
        _legend(figure, axes, run, lambda log: (log.controller_time, log.desired_deviation[:, row]))
    return figure


def _stage_line(axes: Axes, index: int, log: StageLog, t: np.ndarray, values: np.ndarray) -> None:
    color = _COLORS.get(log.stage, _OTHER_COLORS[index % len(_OTHER_COLORS)])
    axes.plot(
        t,
        values,
        color=color,
        linewidth=_WIDTHS[min(index, len(_WIDTHS) - 1)],
        linestyle="-" if log.status == COMPLETE else "--",
        label=stage_label(log),
        gid=log.stage,
    )


def _time_axis(axes: Axes, run: RunLogs) -> None:
    # From 0 to the end of the longest stage, as the paper's 0-12 s axes.
    ends = [log.simulated_time for log in run.stages if log.simulated_time is not None]
    ends += [float(log.plant_time[-1]) for log in run.stages if len(log.plant_time)]
    ends += [float(log.controller_time[-1]) for log in run.stages if len(log.controller_time)]
    axes.set_xlim(0.0, max(ends) if ends and max(ends) > 0.0 else 1.0)
    axes.grid(True, color="0.88", linewidth=0.8)


def _legend(figure: Figure, axes: Axes, run: RunLogs, signals: Signals) -> None:
    # Below the axes, outside them: the legend never covers a curve.
    figure.legend(
        *axes.get_legend_handles_labels(),
        loc="outside lower center",
        ncols=1,
        frameon=False,
        title=_coincidence_note(run, signals),
    )


def _coincidence_note(run: RunLogs, signals: Signals) -> str | None:
    """Which stages plot identical data (their curves lie on top of each other), if any."""
    groups: list[list[StageLog]] = []
    for log in run.stages:
        for group in groups:
            if _same(signals(group[0]), signals(log)):
                group.append(log)
                break
        else:
            groups.append([log])
    same = [" = ".join(log.stage for log in group) for group in groups if len(group) > 1]
    if not same:
        return None
    return f"identical data, curves on top of each other: {'; '.join(same)}"


def _headline(run: RunLogs, quantity: str, paper: str | None) -> str:
    """Title: the experiment and the quantity; the paper figure it reproduces, if any."""
    names = figure_names(run.name)
    if not names.situation:
        return f"experiment {run.name}: {quantity}"
    if paper is None:  # a companion figure of the paper's experiment
        pair = f"{names.x_figure}/{(names.beta_figure or '').removeprefix('Fig. ')}"
        return f"experiment {run.name}: {quantity}\nsetting of paper {pair}: {names.situation}"
    return f"experiment {run.name}: {quantity}\nas paper {paper}: {names.situation}"


def _desired_force_label(run: RunLogs) -> str:
    return f"{DESIRED_FORCE_LABEL} (controller state; configured f_z = {run.desired_wrench[2]:g} N)"


def _same(a: tuple[np.ndarray, ...], b: tuple[np.ndarray, ...]) -> bool:
    return all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
