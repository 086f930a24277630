"""Figures of a sweep: each metric against the swept axis or axes, from its records.

One swept axis: a panel per metric, for each stage a line of the mean over seeds with a band
from the smallest to the largest seed's value. Two swept axes: per metric, a heat map of the
mean over seeds for each stage, one colour scale for all stages. Failed runs are left out (a
point where every seed failed is a gap, counted in the title). matplotlib on an Agg canvas,
never shown (no pyplot state).

The data are plain: the resolved spec (`sweep.yaml` as a dict) and the run records (one dict
per run, as `fcctl.sweeps.results` writes them); `fcctl.sweeps.plot_sweep` reads them from a
sweep directory and hands them here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fcctl.errors import FcctlError
from fcctl.files import slug
from fcctl.plots.files import save_figure
from fcctl.plots.style import new_figure
from fcctl.status import COMPLETE

_LINE_STYLES = ("-", "--", "-.", ":")
_MARKERS = ("o", "s", "^", "x")


class PlotError(FcctlError):
    """A sweep that cannot be plotted (no sweep, nothing recorded, too many axes)."""


@dataclass(frozen=True)
class AxisInfo:
    path: str
    title: str
    values: tuple[Any, ...]  # in spec order, as recorded


@dataclass(frozen=True)
class Series:
    """One stage's values of one metric over one axis: per axis value, over the seeds."""

    x: tuple[Any, ...]
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    count: np.ndarray  # complete runs with a value, per axis value
    failed: int


def _key(value: Any) -> str:
    import json

    return json.dumps(value, sort_keys=True)


def swept_axes(spec: dict[str, Any], records: list[dict[str, Any]]) -> list[AxisInfo]:
    """Axes with more than one value; zipped axes count as one (the first one's values)."""
    axes = []
    for axis in spec.get("axes", []):
        seen: dict[str, Any] = {}
        for record in sorted(records, key=lambda r: int(r["index"])):
            value = record["values"].get(axis["path"])
            seen.setdefault(_key(value), value)
        if len(seen) > 1:
            title = axis.get("label") or axis["path"]
            axes.append(AxisInfo(axis["path"], title, tuple(seen.values())))
    if spec.get("combine") == "zip" and len(axes) > 1:
        first = axes[0]
        others = ", ".join(a.title for a in axes[1:])
        return [AxisInfo(first.path, f"{first.title} (with {others})", first.values)]
    return axes


def aggregate(records: list[dict[str, Any]], axis: AxisInfo, metric: str, stage: str) -> Series:
    """Mean, min and max over seeds (complete runs only) per value of `axis`, for `stage`."""
    groups: dict[str, list[float]] = {_key(v): [] for v in axis.values}
    failed = 0
    for record in records:
        if record["stage"] != stage:
            continue
        if record["status"] != COMPLETE:
            failed += 1
            continue
        value = record["metrics"].get(metric)
        if isinstance(value, int | float) and math.isfinite(value):
            groups[_key(record["values"].get(axis.path))].append(float(value))
    stats = [np.array(groups[_key(v)]) for v in axis.values]
    nan = float("nan")
    return Series(
        x=axis.values,
        mean=np.array([s.mean() if len(s) else nan for s in stats]),
        low=np.array([s.min() if len(s) else nan for s in stats]),
        high=np.array([s.max() if len(s) else nan for s in stats]),
        count=np.array([len(s) for s in stats]),
        failed=failed,
    )


def grid_mean(
    records: list[dict[str, Any]], rows: AxisInfo, cols: AxisInfo, metric: str, stage: str
) -> np.ndarray:
    """Mean over seeds (complete runs) on the grid rows × cols; NaN where nothing completed."""
    sums = np.zeros((len(rows.values), len(cols.values)))
    counts = np.zeros_like(sums)
    r_index = {_key(v): i for i, v in enumerate(rows.values)}
    c_index = {_key(v): j for j, v in enumerate(cols.values)}
    for record in records:
        value = record["metrics"].get(metric)
        if record["stage"] != stage or record["status"] != COMPLETE:
            continue
        if not (isinstance(value, int | float) and math.isfinite(value)):
            continue
        i = r_index[_key(record["values"].get(rows.path))]
        j = c_index[_key(record["values"].get(cols.path))]
        sums[i, j] += value
        counts[i, j] += 1
    with np.errstate(invalid="ignore"):
        return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)


def _numeric(values: tuple[Any, ...]) -> bool:
    return all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)


def _label(value: Any) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def write_sweep_figures(
    spec: dict[str, Any], records: list[dict[str, Any]], out: Path
) -> list[Path]:
    """Draw the figures of a sweep into the directory `out` (created), as PNG and PDF.

    Args:
        spec: the resolved sweep spec (axes, combine, stages, seeds, metrics, name).
        records: one record per recorded run (index, values, stage, status, metrics).
        out: where the figures go (a sweep directory's `figures/`).

    Returns:
        The PNG and PDF paths written.

    Raises:
        PlotError: no swept axis or more than two (nothing is written then).
    """
    axes = swept_axes(spec, records)
    if len(axes) not in (1, 2):
        raise PlotError(
            f"{out.parent}: {len(axes)} swept axes; the sweep figures show one or two "
            "(the results table has them all)"
        )
    stages = [s for s in spec.get("stages", []) if any(r["stage"] == s for r in records)]
    metrics = list(spec.get("metrics", []))
    out.mkdir(exist_ok=True)
    if len(axes) == 1:
        return _line_figure(out, spec, records, axes[0], stages, metrics)
    written: list[Path] = []
    for metric in metrics:
        written += _heat_map(out, spec, records, axes, stages, metric)
    return written


def _line_figure(
    out: Path,
    spec: dict[str, Any],
    records: list[dict[str, Any]],
    axis: AxisInfo,
    stages: list[str],
    metrics: list[str],
) -> list[Path]:
    numeric = _numeric(axis.values)
    x = np.array(axis.values, dtype=float) if numeric else np.arange(len(axis.values))
    fig = new_figure((6.4, 1.2 + 2.0 * len(metrics)), layout=None)
    panels = fig.subplots(len(metrics), 1, sharex=True, squeeze=False)
    seeds = len(spec.get("seeds", [])) or 1
    for panel, metric in zip(panels[:, 0], metrics, strict=True):
        failed = 0
        for k, stage in enumerate(stages):
            series = aggregate(records, axis, metric, stage)
            failed += series.failed
            (line,) = panel.plot(  # styles differ, so that stages that coincide still show
                x,
                series.mean,
                linestyle=_LINE_STYLES[k % len(_LINE_STYLES)],
                marker=_MARKERS[k % len(_MARKERS)],
                markersize=4,
                markerfacecolor="none",
                label=f"stage {stage}",
            )
            if seeds > 1:
                panel.fill_between(x, series.low, series.high, color=line.get_color(), alpha=0.2)
        panel.set_ylabel(metric, fontsize=8)
        panel.grid(True, alpha=0.3)
        if failed:
            panel.set_title(f"{failed} failed run(s) left out", fontsize=8, color="tab:red")
    bottom = panels[-1, 0]
    bottom.set_xlabel(axis.title)
    if not numeric:
        bottom.set_xticks(x, [_label(v) for v in axis.values], rotation=30, fontsize=7)
    panels[0, 0].legend(fontsize=7, ncols=min(4, len(stages)), loc="best")
    band = f"mean over {seeds} seeds, band min–max" if seeds > 1 else "one seed"
    fig.suptitle(f"{spec.get('name', 'sweep')}: {band}", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, out / f"metrics_vs_{slug(axis.path)}")


def _heat_map(
    out: Path,
    spec: dict[str, Any],
    records: list[dict[str, Any]],
    axes: list[AxisInfo],
    stages: list[str],
    metric: str,
) -> list[Path]:
    rows, cols = axes
    grids = [grid_mean(records, rows, cols, metric, stage) for stage in stages]
    finite = np.concatenate([g[np.isfinite(g)] for g in grids])
    vmin, vmax = (float(finite.min()), float(finite.max())) if len(finite) else (0.0, 1.0)
    fig = new_figure((1.0 + 3.6 * len(stages), 3.8), layout=None)
    panels = fig.subplots(1, len(stages), squeeze=False, sharey=True)
    image = None
    for panel, stage, grid in zip(panels[0], stages, grids, strict=True):
        image = panel.imshow(
            grid, origin="lower", aspect="auto", vmin=vmin, vmax=vmax, cmap="viridis"
        )
        panel.set_title(f"stage {stage}", fontsize=9)
        panel.set_xticks(range(len(cols.values)), [_label(v) for v in cols.values], fontsize=7)
        panel.set_yticks(range(len(rows.values)), [_label(v) for v in rows.values], fontsize=7)
        panel.set_xlabel(cols.title, fontsize=8)
        if grid.size <= 64:
            for (i, j), value in np.ndenumerate(grid):
                text = "–" if not np.isfinite(value) else f"{value:.3g}"
                bright = np.isfinite(value) and (value - vmin) > 0.6 * (vmax - vmin)
                color = "k" if bright else "w"
                panel.text(j, i, text, ha="center", va="center", fontsize=7, color=color)
    panels[0, 0].set_ylabel(rows.title, fontsize=8)
    assert image is not None  # a recorded stage has a panel
    fig.colorbar(image, ax=panels[0].tolist(), label=metric, shrink=0.9)
    seeds = len(spec.get("seeds", [])) or 1
    fig.suptitle(f"{spec.get('name', 'sweep')}: {metric}, mean over {seeds} seed(s)", fontsize=10)
    return save_figure(fig, out / slug(metric))
