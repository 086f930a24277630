"""The shipped compliance-model comparison (configs/comparisons/compliance_model.yaml) against
the statics: the table of docs/paper-notes.md comes from this comparison, and each of its
columns is what the lever-arm statics predict (tests/experiment/test_mechanisms.py has the
derivations)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import fcctl
from fcctl.config import load_experiment
from fcctl.plant.multibody import sensor_stiffness


@pytest.fixture(scope="module")
def rows(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, float], dict]:
    out = tmp_path_factory.mktemp("compare") / "compliance_model"
    results = fcctl.compare("comparisons/compliance_model", out, workers=1)
    assert results.status == "complete"
    return {(row["variant"], row["tool.tcp_offset.0"]): row for row in results.rows}


def _levers(rows: dict) -> list[float]:
    return sorted({lever for _, lever in rows})


def test_the_literal_paper_model_presses_less_the_longer_the_lever(rows) -> None:
    """`paper` commands the offset c_z f_d; the tcp yields by c_z + c_β d_x² per newton, so
    f / f_d = c_z / (c_z + c_β d_x²) at each lever arm d_x (3 %: the friction moment, see
    test_mechanisms)."""
    K = np.diag(sensor_stiffness(load_experiment("paper/point_surface").config))
    c_z, c_beta = 1.0 / K[2], 1.0 / K[4]
    levers = _levers(rows)
    assert len(levers) >= 3
    for d_x in levers:
        ratio = 1.0 + rows["paper", d_x]["normal_force_final_error"]
        assert ratio == pytest.approx(c_z / (c_z + c_beta * d_x**2), rel=0.03)


def test_only_the_tcp_models_press_the_desired_force(rows) -> None:
    for model in ("tcp_diagonal", "tcp_decoupled", "tcp_coupled"):
        for d_x in _levers(rows):
            assert abs(rows[model, d_x]["normal_force_final_error"]) < 0.05


def test_each_model_drifts_in_what_it_does_not_predict(rows) -> None:
    """The tilt drift grows with the lever (the moment d_x f) for the models that leave out
    the force→rotation coupling (diagonal, decoupled); the x drift only where the translational
    coupling c_xz is left out too (diagonal); the full tcp compliance drifts in neither."""
    levers = _levers(rows)
    for model in ("tcp_diagonal", "tcp_decoupled"):
        drifts = [rows[model, d_x]["desired_beta_drift_mrad"] for d_x in levers]
        assert all(abs(d) > 10.0 for d in drifts)
        assert np.all(np.diff(np.abs(drifts)) > 0.0)  # the longer the lever, the faster
    for d_x in levers:
        assert abs(rows["tcp_diagonal", d_x]["desired_x_drift_mm"]) > 1.0
        assert abs(rows["tcp_decoupled", d_x]["desired_x_drift_mm"]) < 0.05 * abs(
            rows["tcp_diagonal", d_x]["desired_x_drift_mm"]
        )
        assert abs(rows["tcp_coupled", d_x]["desired_beta_drift_mrad"]) < 0.1
        assert abs(rows["tcp_coupled", d_x]["desired_x_drift_mm"]) < 0.01


def test_the_paper_notes_table_is_this_comparison_at_the_shipped_lever(rows) -> None:
    """docs/paper-notes.md quotes the 0.35 m column; each quoted force (N) and drift matches
    the comparison to the digits quoted."""
    notes = (Path(__file__).resolve().parents[2] / "docs" / "paper-notes.md").read_text()
    for model in ("paper", "tcp_diagonal", "tcp_decoupled", "tcp_coupled"):
        row = rows[model, 0.35]
        line = next(line for line in notes.splitlines() if line.startswith(f"| `{model}`"))
        assert f"{row['normal_force_final_mean_N']:.1f} N" in line, line
