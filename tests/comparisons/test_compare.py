"""fcctl compare: the table and contrasts of summary.json, the runs, the figures."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fcctl.comparisons import load_comparison, plot_comparison, run_comparison
from fcctl.comparisons.run import contrast
from fcctl.directories import plot_directory

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
SPEC = f"""name: small
base: {CONFIGS / "section2" / "pressing.yaml"}
overrides: {{task.duration: 1.5}}
variants:
  - name: predictive
  - name: direct
    config: {CONFIGS / "section2" / "direct.yaml"}
axis: {{path: interface.period, values: [0.005, 0.01], scale: 1000, unit: ms}}
metrics: [peak_normal_force_N, force_error_rms_contact_N, interface.horizon_cycles]
contrasts:
  - {{name: c, a: predictive, b: direct, metrics: [peak_normal_force_N, force_error_rms_contact_N]}}
keep: runs
figures: {{time_series: [normal_force, interface], time_series_at: 0.01}}
"""


@pytest.fixture(scope="module")
def small(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("compare")
    (root / "spec.yaml").write_text(SPEC)
    result = run_comparison(load_comparison(root / "spec.yaml"), root / "out", workers=1)
    assert result.summary["status"] == "complete" and result.failed == 0
    return root / "out"


def test_the_table_holds_every_variant_at_every_axis_value(small: Path) -> None:
    summary = json.loads((small / "summary.json").read_text())
    table = summary["table"]
    assert table["columns"] == [
        "variant",
        "interface.period",
        "status",
        "peak_normal_force_N",
        "force_error_rms_contact_N",
        "interface.horizon_cycles",
    ]
    assert [row[:3] for row in table["rows"]] == [
        ["predictive", 0.005, "complete"],
        ["predictive", 0.01, "complete"],
        ["direct", 0.005, "complete"],
        ["direct", 0.01, "complete"],
    ]
    # 6 servo time constants (79.6 ms) in whole cycles: 16 of 5 ms, 8 of 10 ms
    assert [row[-1] for row in table["rows"]] == [16, 8, 16, 8]
    for row, result in zip(table["rows"], summary["results"], strict=True):
        assert row[3:] == [result["metrics"][m] for m in summary["metrics"]]
        assert (small / result["run"] / "summary.json").is_file()  # keep: runs
    csv = (small / "results.csv").read_text().splitlines()
    assert csv[0] == ",".join(table["columns"]) and len(csv) == 5


def test_the_contrast_says_which_variant_is_better_from_the_table(small: Path) -> None:
    summary = json.loads((small / "summary.json").read_text())
    (entry,) = summary["contrasts"]
    assert sorted(entry["by_metric"]) == ["force_error_rms_contact_N", "peak_normal_force_N"]
    values = {(r["variant"], r["value"]): r["metrics"] for r in summary["results"]}
    count = {"a": 0, "b": 0, "tie": 0}
    for metric, rows in entry["by_metric"].items():
        for row in rows:
            a, b = (
                values[("predictive", row["value"])][metric],
                values[("direct", row["value"])][metric],
            )
            assert (row["a"], row["b"]) == (a, b)
            expected = (
                "tie"
                if abs(abs(a) - abs(b)) <= 0.05 * max(abs(a), abs(b))
                else "a"
                if abs(a) < abs(b)
                else "b"
            )
            assert row["better"] == expected
            count[expected] += 1
    assert entry["count"] == count


def test_contrast_of_missing_values() -> None:
    """A run that failed, or a metric it could not compute, loses to one that has a value."""
    results = [
        {"variant": "a", "value": 1, "status": "complete", "metrics": {"m": 1.0}},
        {"variant": "b", "value": 1, "status": "failed", "metrics": {"m": 0.5}},
        {"variant": "a", "value": 2, "status": "complete", "metrics": {"m": None}},
        {"variant": "b", "value": 2, "status": "complete", "metrics": {"m": 3.0}},
        {"variant": "a", "value": 3, "status": "complete", "metrics": {"m": -2.0}},
        {"variant": "b", "value": 3, "status": "complete", "metrics": {"m": 2.05}},
    ]
    entry = contrast(results, ["m"], "x", "a", "b")
    assert [row["better"] for row in entry["by_metric"]["m"]] == ["a", "b", "tie"]


def test_the_figures_show_the_table_and_the_logs(small: Path) -> None:
    written = plot_directory(small)  # fcctl plot dispatches on compare.yaml
    assert [p.name for p in written] == [
        "small_metrics.png",
        "small_metrics.pdf",
        "small_time.png",
        "small_time.pdf",
    ]
    summary = json.loads((small / "summary.json").read_text())
    from fcctl.plots.comparison import metrics_figure

    figure = metrics_figure(summary)
    first = figure.axes[0]
    lines = [line for line in first.get_lines() if not line.get_label().startswith("_")]
    assert [line.get_label() for line in lines] == ["predictive", "direct"]
    np.testing.assert_allclose(lines[0].get_xdata(), [5.0, 10.0])  # ms
    expected = [r["metrics"]["peak_normal_force_N"] for r in summary["results"][:2]]
    np.testing.assert_allclose(lines[0].get_ydata(), expected)


def test_keep_metrics_writes_no_runs_and_the_same_numbers_on_two_workers(
    small: Path, tmp_path: Path
) -> None:
    spec = tmp_path / "spec.yaml"
    spec.write_text(SPEC.replace("keep: runs", "keep: metrics"))
    result = run_comparison(load_comparison(spec), tmp_path / "out", workers=2)
    assert not (tmp_path / "out" / "runs").exists()
    before = json.loads((small / "summary.json").read_text())
    assert result.summary["table"]["rows"] == before["table"]["rows"]
    assert plot_comparison(tmp_path / "out")[0].name == "small_metrics.png"  # no time series
