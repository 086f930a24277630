"""`fcctl plot RUN_DIR` and `fcctl simulate --plot`: written figures, exit codes, messages."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fcctl.cli import app
from tests.plots.conftest import copy_run

runner = CliRunner()

POINT_SURFACE_FILES = [
    f"{stem}.{fmt}"
    for stem in ("fig09_x", "fig10_beta", "fig09_10_delta_force")
    for fmt in ("png", "pdf")
]


def test_plot_writes_the_figures_and_prints_them(point_surface_run: Path, tmp_path: Path) -> None:
    run = copy_run(point_surface_run, tmp_path / "run")
    result = runner.invoke(app, ["plot", str(run)])
    assert result.exit_code == 0, result.output
    assert result.output.splitlines() == [f"wrote {run / name}" for name in POINT_SURFACE_FILES]
    for name in POINT_SURFACE_FILES:
        assert (run / name).stat().st_size > 1000


def test_plot_of_a_bad_directory_exits_2_with_the_path_and_the_problem(
    point_surface_run: Path, tmp_path: Path
) -> None:
    missing = tmp_path / "missing"
    result = runner.invoke(app, ["plot", str(missing)])
    assert result.exit_code == 2
    assert result.stderr == f"error: {missing}: no such run directory\n"

    (tmp_path / "empty").mkdir()
    result = runner.invoke(app, ["plot", str(tmp_path / "empty")])
    assert result.exit_code == 2
    assert f"error: {tmp_path / 'empty'}: not a run directory: no summary.json" in result.stderr

    run = copy_run(point_surface_run, tmp_path / "run")
    (run / "none" / "none.mcap").write_bytes(b"garbage")
    result = runner.invoke(app, ["plot", str(run)])
    assert result.exit_code == 2
    assert f"error: {run / 'none'}: cannot read the stage log" in result.stderr
    assert "Traceback" not in result.output


def test_plot_of_a_sweep_directory_without_sweep_plots_exits_2(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "sweep.yaml").write_text("name: s\n")
    monkeypatch.setitem(sys.modules, "fcctl.sweeps", None)
    result = runner.invoke(app, ["plot", str(tmp_path)])
    assert result.exit_code == 2
    assert "sweep plots are not available" in result.stderr


def test_simulate_with_plot_writes_the_figures_at_the_end(tmp_path: Path) -> None:
    out = tmp_path / "run"
    args = ["simulate", "--out", str(out), "--set", "task.duration=3.0", "--stage", "4.2"]
    result = runner.invoke(app, [*args, "--plot"])
    assert result.exit_code == 0, result.output
    assert f"wrote {out / 'fig10_beta.png'}" in result.output
    assert sorted(p.name for p in out.iterdir() if p.is_file()) == sorted(
        [*POINT_SURFACE_FILES, "config.yaml", "summary.json"]
    )


def test_simulate_with_plot_plots_a_failed_run_and_still_exits_1(tmp_path: Path) -> None:
    out = tmp_path / "run"
    args = ["simulate", "--out", str(out), "--set", "task.duration=3.0", "--plot"]
    result = runner.invoke(app, [*args, "--set", "robot.armature=null"])
    assert result.exit_code == 1
    assert "run failed: t = " in result.stderr
    assert f"wrote {out / 'fig09_x.png'}" in result.stdout
    for name in POINT_SURFACE_FILES:
        assert (out / name).is_file()


def test_without_plot_simulate_writes_no_figures(tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = runner.invoke(app, ["simulate", "--out", str(out), "--set", "task.duration=1.0"])
    assert result.exit_code == 0, result.output
    assert not list(out.glob("*.png")) and not list(out.glob("*.pdf"))


def test_the_cli_does_not_import_matplotlib_until_it_plots() -> None:
    code = (
        "import sys, fcctl.cli; "
        "print(sorted(m for m in ('matplotlib', 'fcctl.plots') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
    result = runner.invoke(app, ["--help"])
    assert result.exit_code == 0 and "plot" in result.output
    result = runner.invoke(app, ["simulate", "--help"])
    assert "--plot" in result.output
