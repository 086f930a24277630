"""Comparisons: named variants of an experiment, over one swept axis, with a verdict table.

    comparison = load_comparison("configs/comparisons/interface_period.yaml")
    result = run_comparison(comparison, Path("runs/t0"), workers=2)
    plot_comparison(Path("runs/t0"))                   # figures: fcctl.plots.comparison

See `fcctl.comparisons.run` for the directory layout and `fcctl.comparisons.spec` for the spec.
"""

from __future__ import annotations

from fcctl.comparisons.run import (
    CompareResult,
    CompareRun,
    Comparison,
    is_comparison_directory,
    load_comparison,
    plot_comparison,
    run_comparison,
    table_text,
)
from fcctl.comparisons.spec import CompareSpec

__all__ = [
    "CompareResult",
    "CompareRun",
    "CompareSpec",
    "Comparison",
    "is_comparison_directory",
    "load_comparison",
    "plot_comparison",
    "run_comparison",
    "table_text",
]
