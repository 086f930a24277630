"""Figures of a comparison, from its summary and its runs' logs alone.

- ``NAME_metrics``: each metric against the axis (one line per variant), or as bars per
  variant without an axis.
- ``NAME_time``: the chosen signals over time, one line per variant (at `time_series_at`, by
  default the first axis value); needs the runs' logs (keep: runs).
- ``NAME_tradeoff``: one metric against another, one point per variant and axis value.

Each as PNG and PDF in the comparison directory; matplotlib on an Agg canvas, never shown.
The data are plain: the comparison's summary.json and resolved spec (compare.yaml) as dicts;
`fcctl.comparisons.plot_comparison` reads them from a comparison directory and hands them here.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fcctl.plots.files import save_figure
from fcctl.plots.run import read_run
from fcctl.plots.style import new_figure, paper_style
from fcctl.plots.time_series import COLORS, stage_signals, time_series_figure
from fcctl.status import COMPLETE, FAILED

if TYPE_CHECKING:
    from matplotlib.figure import Figure

_MARKERS = ("o", "s", "^", "v", "D", "x", "P", "*")

#: Axis labels of the metrics the shipped comparisons use (others: the metric's name).
METRIC_LABELS = {
    "force_error_rms_N": "force error RMS, hold [N]",
    "force_error_rms_contact_N": "force error RMS from contact [N]",
    "force_error_max_N": "largest force error, hold [N]",
    "overshoot": "overshoot at contact [-]",
    "overshoot_after_ramp": "overshoot after the ramp [-]",
    "settling_time_s": "settling time (±5 %) [s]",
    "peak_normal_force_N": "peak contact force [N]",
    "pose_error_final_mm": "pose error x_a − x_d [mm]",
    "path_deviation_rms_mm": "path deviation RMS [mm]",
    "path_deviation_max_mm": "largest path deviation [mm]",
    "normal_force_final_error": "force error, last 2 s [-]",
    "tool_slip_mm": "tool slip on the object [mm]",
    "tracking_error_rms_mm": "tracking error RMS [mm]",
    "impedance_force_bias": "adapted f_d / nominal − 1, last 2 s [-]",
    "interface.packets_lost": "packets lost [-]",
    "interface.starved_ticks": "robot ticks past the segment's end [-]",
    "saturated_readings": "saturated sensor readings [-]",
}


def write_comparison_figures(
    directory: Path, summary: dict[str, Any], spec: dict[str, Any]
) -> list[Path]:
    """Write the figures of a comparison into its directory; returns the files, PNG first.

    Args:
        directory: the comparison directory (its runs' logs under the summary's ``run``).
        summary: its summary.json (name, metrics, variants, axis, results).
        spec: its resolved spec (keep, figures).

    Raises:
        ConfigError: a run's log is missing or unreadable.
    """
    name = summary["name"]
    written: list[Path] = []
    figures: list[tuple[str, Figure]] = [(f"{name}_metrics", metrics_figure(summary))]
    series = spec.get("figures", {}).get("time_series") or []
    if spec.get("keep") == "runs" and series:
        figures.append((f"{name}_time", comparison_time_figure(directory, summary, spec)))
    tradeoff = spec.get("figures", {}).get("tradeoff")
    if tradeoff:
        figures.append((f"{name}_tradeoff", tradeoff_figure(summary, tradeoff[0], tradeoff[1])))
    for stem, figure in figures:
        written += save_figure(figure, directory / stem)
    return written


def _metric(result: dict[str, Any], metric: str) -> float:
    value = result["metrics"].get(metric) if result["status"] == COMPLETE else None
    return float(value) if isinstance(value, int | float) else float("nan")


def metrics_figure(summary: dict[str, Any]) -> Figure:
    """Each metric against the axis, one line per variant (bars without an axis).

    A run that failed is a gap; a metric it could not compute (a force that never settled)
    too, marked in the panel's title.
    """
    metrics = summary["metrics"]
    variants = summary["variants"]
    axis = summary.get("axis")
    columns = 2 if len(metrics) > 1 else 1
    rows = -(-len(metrics) // columns)
    with paper_style():
        figure = new_figure((7.5 if columns == 2 else 6.0, 1.4 + 2.6 * rows))
        grid = figure.subplots(rows, columns, squeeze=False)
        for k in range(rows * columns, len(metrics), -1):
            grid.flat[k - 1].set_visible(False)
        for panel, metric in zip(grid.flat, metrics, strict=False):
            missing = 0
            for j, variant in enumerate(variants):
                results = [r for r in summary["results"] if r["variant"] == variant["name"]]
                values = np.array([_metric(r, metric) for r in results])
                missing += int(np.isnan(values).sum())
                color, marker = COLORS[j % len(COLORS)], _MARKERS[j % len(_MARKERS)]
                if axis:
                    x = np.array([r["value"] for r in results], dtype=float) * axis["scale"]
                    panel.plot(
                        x,
                        values,
                        color=color,
                        marker=marker,
                        markersize=5,
                        markerfacecolor="none",
                        label=variant["title"],
                    )
                else:
                    panel.bar(j, values[0], color=color, label=variant["title"])
            if axis:
                unit = f" [{axis['unit']}]" if axis["unit"] else ""
                panel.set_xlabel(
                    f"{axis['title']}{unit}" if "[" not in axis["title"] else axis["title"]
                )
            else:
                panel.set_xticks(range(len(variants)), [str(j + 1) for j in range(len(variants))])
                panel.set_xlabel("variant")
            panel.set_ylabel(METRIC_LABELS.get(metric, metric), fontsize=9.0)
            panel.grid(True, color="0.88", linewidth=0.8)
            if missing:
                panel.set_title(
                    f"{missing} run(s) without a value (failed, never settled, or n/a)",
                    fontsize=8.0,
                    color="tab:red",
                )
        figure.suptitle(
            f"{summary['name']}: {summary.get('description') or ''}".strip(": "), fontsize=11.0
        )
        handles, labels = grid.flat[0].get_legend_handles_labels()
        if not axis:
            labels = [f"{j + 1}: {label}" for j, label in enumerate(labels)]
        figure.legend(handles, labels, loc="outside lower center", ncols=1, frameon=False)
    return figure


def comparison_time_figure(
    directory: Path, summary: dict[str, Any], spec: dict[str, Any]
) -> Figure:
    """The chosen signals over time, one line per variant, from the runs' logs."""
    figures = spec.get("figures", {})
    at = figures.get("time_series_at")
    axis = summary.get("axis")
    if axis and at is None:
        at = axis["values"][0]
    curves = []
    chosen = figures.get("time_series_variants")  # in this order (the last drawn on top)
    variants = summary["variants"]
    if chosen:
        by_name = {v["name"]: v for v in variants}
        variants = [by_name[name] for name in chosen]
    for variant in variants:
        for result in summary["results"]:
            if result["variant"] != variant["name"] or (axis and result["value"] != at):
                continue
            if result["run"] is None or result["status"] not in (COMPLETE, FAILED):
                continue
            (log,) = read_run(directory / result["run"]).stages  # a comparison's run: one stage
            label = variant["title"] + ("" if result["status"] == COMPLETE else f" ({FAILED})")
            curves.append((label, stage_signals(log.record)))
    title = f"{summary['name']}: over time"
    if axis:
        unit = f" {axis['unit']}" if axis["unit"] else ""
        title += f" at {axis['path']} = {at * axis['scale']:g}{unit}"
    window = figures.get("time_window")
    return time_series_figure(
        curves,
        figures.get("time_series") or ["normal_force"],
        title,
        tuple(window) if window else None,
    )


def tradeoff_figure(summary: dict[str, Any], x_metric: str, y_metric: str) -> Figure:
    """y against x, one point per variant and axis value (connected in axis order)."""
    axis = summary.get("axis")
    with paper_style():
        figure = new_figure((6.4, 5.4))
        axes = figure.subplots()
        for j, variant in enumerate(summary["variants"]):
            results = [r for r in summary["results"] if r["variant"] == variant["name"]]
            x = np.array([_metric(r, x_metric) for r in results])
            y = np.array([_metric(r, y_metric) for r in results])
            color, marker = COLORS[j % len(COLORS)], _MARKERS[j % len(_MARKERS)]
            axes.plot(
                x,
                y,
                color=color,
                marker=marker,
                markersize=7,
                linestyle="-" if axis else "",
                label=variant["title"],
            )
        axes.set_xlabel(METRIC_LABELS.get(x_metric, x_metric))
        axes.set_ylabel(METRIC_LABELS.get(y_metric, y_metric))
        axes.grid(True, color="0.88", linewidth=0.8)
        y_label = METRIC_LABELS.get(y_metric, y_metric)
        x_label = METRIC_LABELS.get(x_metric, x_metric)
        axes.set_title(f"{summary['name']}: {y_label} against {x_label}", fontsize=10.0)
        figure.legend(
            *axes.get_legend_handles_labels(), loc="outside lower center", ncols=1, frameon=False
        )
    return figure
