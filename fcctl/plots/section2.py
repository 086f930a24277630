"""§2 figures from stage logs alone: interface, tracking, impedance, force feed-forward.

`read_signals(log_dir)` reads what a stage log has of them (the optional §2 topics are there
only when the feature was configured); `time_series_figure` draws chosen signals over time,
one panel each and one line per curve (a stage of a run, or a variant of a comparison), and
returns a matplotlib `Figure` on an Agg canvas, never shown.

Signals (panel y axes):
- normal_force: the force the robot exerts along tcp z, −f_z of /fcctl/contact/wrench [N],
  and the nominal desired force (the impedance state's, else the controller state's), dashed.
- pose_error: x_a − x_d along the reference z, /fcctl/actual_pose − /fcctl/desired_pose [mm]
  (§2.1: what the contact force bends a servo of finite stiffness by).
- modification: x_d − x_r along the reference z [mm] (ʳx_d of §2.2), and ʳx_e dotted when the
  impedance state is logged.
- tracking: |estimated − true object displacement| [mm] (/fcctl/object/tracking against
  /fcctl/object/pose).
- interface: age of the segment the robot executes [ms] (/fcctl/interface/state): it grows by
  T0 for every packet lost in a row.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fcctl.errors import ConfigError
from fcctl.logs import LogError, pose_rows, read_topic
from fcctl.plots.style import new_figure, paper_style

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: Panel titles and y labels of each signal.
SIGNALS = {
    "normal_force": ("contact force exerted by the robot (−f_z at the tcp)", "force [N]"),
    "pose_error": ("pose error of the robot x_a − x_d along z (§2.1)", "x_a − x_d [mm]"),
    "modification": ("desired pose relative to the reference along z (§2.2)", "ʳx_d [mm]"),
    "tracking": ("error of the object estimate (vision / distance, §2)", "|error| [mm]"),
    "interface": ("age of the segment the robot executes (§2)", "segment age [ms]"),
}

#: Legend text of the dotted ʳx_e lines (one entry for all curves).
EXPLICIT_LABEL = "dotted, same colour: ʳx_e, the modification of explicit force control"

COLORS: tuple[str, ...] = (
    "tab:blue",
    "tab:orange",
    "tab:green",
    "tab:red",
    "tab:purple",
    "tab:brown",
    "tab:pink",
    "tab:gray",
    "tab:olive",
    "tab:cyan",
)


@dataclass(frozen=True)
class StageSignals:
    """The §2 signals of one stage log (None where the log has no such topic)."""

    controller_time: np.ndarray
    plant_time: np.ndarray
    force: np.ndarray
    desired_force: np.ndarray
    pose_error: np.ndarray  # [m]
    modification: np.ndarray  # [m]
    explicit_modification: np.ndarray | None  # [m]
    tracking_error: np.ndarray | None  # [m]
    segment_age: np.ndarray | None  # [s]


def _optional(path: Path, topic: str) -> tuple[np.ndarray, list[Any]] | None:
    try:
        return read_topic(path, topic)
    except LogError as exc:
        if "no topic" in str(exc):
            return None
        raise


def has_topic(path: Path, topic: str) -> bool:
    """True if the stage log at `path` has `topic`."""
    from rosbags.highlevel import AnyReader

    try:
        with AnyReader([Path(path)]) as reader:
            return any(c.topic == topic for c in reader.connections)
    except Exception:  # an unreadable log: the caller's reader says why
        return False


def read_signals(path: Path) -> StageSignals:
    """The §2 signals of the stage log (rosbag2 directory) at `path`.

    Raises:
        ConfigError: the log cannot be read.
    """
    from fcctl.experiment.metrics import pose_deviation

    path = Path(path)
    try:
        t_c, reference = read_topic(path, "/fcctl/reference_pose")
        _, desired = read_topic(path, "/fcctl/desired_pose")
        _, actual = read_topic(path, "/fcctl/actual_pose")
        _, states = read_topic(path, "/fcctl/controller/state")
        t_p, wrenches = read_topic(path, "/fcctl/contact/wrench")
        impedance = _optional(path, "/fcctl/impedance/state")
        tracking = _optional(path, "/fcctl/object/tracking")
        objects = _optional(path, "/fcctl/object/pose")
        interface = _optional(path, "/fcctl/interface/state")
    except LogError as exc:
        raise ConfigError.single(str(path), f"cannot read the stage log: {exc}") from None
    reference_rows, desired_rows = pose_rows(reference), pose_rows(desired)
    modification = pose_deviation(reference_rows, desired_rows)[:, 2]
    # x_a − x_d in the desired frame, along z; the desired frame is the reference's in contact.
    pose_error = pose_deviation(desired_rows, pose_rows(actual))[:, 2]
    if impedance is not None:
        desired_force = np.array([m.nominal_wrench_tcp.force.z for m in impedance[1]])
        explicit = np.array([m.explicit_modification[2] for m in impedance[1]])
    else:
        desired_force = np.array([m.desired_wrench_tcp.force.z for m in states])
        explicit = None
    tracking_error = None
    if tracking is not None and objects is not None:
        t_o, poses = objects
        position = pose_rows(poses)[:, :3]
        index = np.clip(np.searchsorted(t_o, tracking[0]), 0, len(t_o) - 1)
        true = position[index] - position[0]
        estimate = np.array(
            [
                (m.estimated_displacement.x, m.estimated_displacement.y, m.estimated_displacement.z)
                for m in tracking[1]
            ]
        ).reshape(-1, 3)
        tracking_error = np.linalg.norm(estimate - true, axis=1)
    segment_age = np.array([m.segment_age for m in interface[1]]) if interface is not None else None
    return StageSignals(
        controller_time=t_c / 1e9,
        plant_time=t_p / 1e9,
        force=-np.array([m.wrench.force.z for m in wrenches], dtype=np.float64),
        desired_force=desired_force,
        pose_error=pose_error,
        modification=modification,
        explicit_modification=explicit,
        tracking_error=tracking_error,
        segment_age=segment_age,
    )


def time_series_figure(
    curves: Sequence[tuple[str, StageSignals]],
    signals: Sequence[str],
    title: str,
    window: tuple[float, float] | None = None,
) -> Figure:
    """Panels of `signals` over time, one line per (label, signals) curve.

    Args:
        curves: legend label and signals of each curve.
        signals: names of `SIGNALS`, one panel each, top to bottom.
        title: the figure's title.
        window: time range [s]; default: all.
    """
    with paper_style():
        figure = new_figure((7.5, 1.6 + 2.3 * len(signals)))
        panels = np.atleast_1d(figure.subplots(len(signals), 1, sharex=True, squeeze=False)[:, 0])
        widths = np.linspace(2.2, 1.0, max(2, len(curves)))
        for axes, name in zip(panels, signals, strict=True):
            panel_title, ylabel = SIGNALS[name]
            drawn_desired = drawn_explicit = False
            for k, (label, s) in enumerate(curves):
                color = COLORS[k % len(COLORS)]
                style = {"color": color, "linewidth": widths[k], "label": label}
                if name == "normal_force":
                    axes.plot(s.plant_time, s.force, **style)
                    if not drawn_desired:
                        axes.plot(
                            s.controller_time,
                            s.desired_force,
                            color="black",
                            linestyle=(0, (5.0, 3.0)),
                            linewidth=1.2,
                            label="desired force (nominal)",
                            zorder=5,
                        )
                        drawn_desired = True
                elif name == "pose_error":
                    axes.plot(s.controller_time, 1e3 * s.pose_error, **style)
                elif name == "modification":
                    axes.plot(s.controller_time, 1e3 * s.modification, **style)
                    if s.explicit_modification is not None:
                        axes.plot(
                            s.controller_time,
                            1e3 * s.explicit_modification,
                            color=color,
                            linestyle=":",
                            linewidth=1.0,
                            label="_nolegend_" if drawn_explicit else EXPLICIT_LABEL,
                        )
                        drawn_explicit = True
                elif name == "tracking" and s.tracking_error is not None:
                    axes.plot(s.controller_time, 1e3 * s.tracking_error, **style)
                elif name == "interface" and s.segment_age is not None:
                    age = np.where(s.segment_age >= 0.0, 1e3 * s.segment_age, np.nan)
                    axes.step(s.controller_time, age, where="post", **style)
            axes.set_title(panel_title)
            axes.set_ylabel(ylabel)
            axes.grid(True, color="0.88", linewidth=0.8)
            if window is not None:
                axes.set_xlim(*window)
        panels[-1].set_xlabel("time [s]")
        figure.suptitle(title, fontsize=12.0)
        handles, labels = [], []
        for axes in panels:
            for handle, label in zip(*axes.get_legend_handles_labels(), strict=True):
                if label not in labels:
                    handles.append(handle)
                    labels.append(label)
        figure.legend(handles, labels, loc="outside lower center", ncols=2, frameon=False)
    return figure


def stage_log_of(run_dir: Path) -> Path:
    """The single stage log of a run directory (as a comparison's runs have).

    Raises:
        ConfigError: no summary or no stage log.
    """
    import json

    summary_path = run_dir / "summary.json"
    try:
        summary = json.loads(summary_path.read_text(encoding="utf-8"))
        stage, entry = next(iter(summary["stages"].items()))
    except (OSError, ValueError, KeyError, StopIteration) as exc:
        raise ConfigError.single(str(summary_path), f"not a finished run: {exc}") from None
    name = entry.get("log") or stage
    path = run_dir / name
    if not path.is_dir():
        raise ConfigError.single(str(path), "the stage log is missing")
    return path
