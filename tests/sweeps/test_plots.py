"""plot_sweep and fcctl.plots.sweep: the numbers drawn (means and spread over seeds), the files."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from fcctl.plots.sweep import PlotError, aggregate, grid_mean, swept_axes
from fcctl.sweeps import InProcessExecutor, load_sweep, plot_sweep, read_records, run_sweep
from fcctl.sweeps.points import read_resolved

from .conftest import METRICS, SHORT

Write = Callable[[str], Path]


def _run(write_spec: Write, tmp_path: Path, axes: str, seeds: int = 2) -> Path:
    spec = write_spec(
        f"""name: plot test
base: BASE
overrides: {{{SHORT}, sensor.noise_std: [1.0e-5, 1.0e-5, 1.0e-5, 1.0e-4, 1.0e-4, 1.0e-4]}}
stages: [none, 4.2]
axes:
{axes}
seeds: {seeds}
metrics: {METRICS}
"""
    )
    out = tmp_path / "out"
    run_sweep(load_sweep(spec), out, executor=InProcessExecutor())
    return out


def _png(path: Path) -> bool:
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_one_axis_line_is_the_mean_over_seeds_with_min_max(
    write_spec: Write, tmp_path: Path
) -> None:
    out = _run(
        write_spec, tmp_path, "  - {path: contact.friction.coefficient, values: [0.05, 0.2]}"
    )
    records = list(read_records(out).values())
    (axis,) = swept_axes(read_resolved(out / "sweep.yaml"), records)
    series = aggregate(records, axis, "desired_x_mm_end", "none")
    by_value = {
        v: [
            r["metrics"]["desired_x_mm_end"]
            for r in records
            if r["stage"] == "none" and r["values"]["contact.friction.coefficient"] == v
        ]
        for v in (0.05, 0.2)
    }
    assert list(series.x) == [0.05, 0.2]
    np.testing.assert_array_equal(series.mean, [np.mean(by_value[0.05]), np.mean(by_value[0.2])])
    np.testing.assert_array_equal(series.low, [min(by_value[0.05]), min(by_value[0.2])])
    assert all(len(v) == 2 for v in by_value.values()) and series.low[0] < series.high[0]
    paths = plot_sweep(out)
    names = sorted(p.name for p in paths)
    stem = "metrics_vs_contact.friction.coefficient"
    assert names == [f"{stem}.pdf", f"{stem}.png"]
    assert all(p.parent == out / "figures" for p in paths)
    assert _png(out / "figures" / f"{stem}.png")


def test_two_axes_give_a_heat_map_per_metric(write_spec: Write, tmp_path: Path) -> None:
    out = _run(
        write_spec,
        tmp_path,
        "  - {path: contact.friction.coefficient, values: [0.05, 0.2]}\n"
        "  - {path: tool.tcp_offset.0, values: [0.3, 0.35, 0.4]}",
        seeds=1,
    )
    records = list(read_records(out).values())
    rows, cols = swept_axes(read_resolved(out / "sweep.yaml"), records)
    grid = grid_mean(records, rows, cols, "peak_normal_force_N", "4.2")
    assert grid.shape == (2, 3)
    one = next(
        r
        for r in records
        if r["stage"] == "4.2"
        and r["values"] == {"contact.friction.coefficient": 0.2, "tool.tcp_offset.0": 0.35}
    )
    # The sensor noise of this spec trips the contact threshold in free space; the tool never
    # reaches the hub in 1 s, so there is no peak contact force: an empty (NaN) cell.
    peak = one["metrics"]["peak_normal_force_N"]
    assert grid[1, 1] == peak if peak is not None else np.isnan(grid[1, 1])
    names = sorted(p.name for p in plot_sweep(out))
    assert names == [
        "desired_x_mm_end.pdf",
        "desired_x_mm_end.png",
        "peak_normal_force_N.pdf",
        "peak_normal_force_N.png",
    ]


def test_not_a_sweep_directory(tmp_path: Path) -> None:
    with pytest.raises(PlotError, match="not a sweep directory"):
        plot_sweep(tmp_path)
