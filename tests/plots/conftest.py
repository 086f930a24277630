"""Real run directories, simulated once per test session, and copies to change.

The compensation stages are being implemented elsewhere: the four curves of a run may
coincide today. Tests that must tell stages apart use `mixed_run`, whose stages come from
runs that differ by construction.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from fcctl.config import load_experiment
from fcctl.experiment.run_dir import simulate
from tests.conftest import CONFIGS

STAGES = ["none", "4.2", "4.3", "4.4"]
SHORT = ["task.duration=3.0"]


def copy_run(run: Path, target: Path) -> Path:
    """A copy of a run directory that a test may change."""
    shutil.copytree(run, target)
    return target


@pytest.fixture(scope="session")
def point_surface_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("point_surface") / "run"
    result = simulate(load_experiment(None, SHORT), out, STAGES)
    assert result.summary["status"] == "complete"
    return out


@pytest.fixture(scope="session")
def form_fit_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("form_fit") / "run"
    result = simulate(load_experiment(CONFIGS / "paper" / "form_fit.yaml", SHORT), out, STAGES)
    assert result.summary["status"] == "complete"
    return out


@pytest.fixture(scope="session")
def mixed_run(tmp_path_factory: pytest.TempPathFactory, point_surface_run: Path) -> Path:
    """The point-surface run with stage 4.2 a copy of stage none (identical curves) and
    stage 4.3 from a run with another seed and desired force (a different curve)."""
    base = tmp_path_factory.mktemp("mixed")
    other = base / "other"
    loaded = load_experiment(
        None, [*SHORT, "seed=2", "controller.desired_wrench=[0, 0, 150, 0, 0, 0]"]
    )
    simulate(loaded, other, ["4.3"])
    run = copy_run(point_surface_run, base / "run")
    shutil.rmtree(run / "4.2")
    shutil.copytree(run / "none", run / "4.2")
    shutil.rmtree(run / "4.3")
    shutil.copytree(other / "4.3", run / "4.3")
    return run


@pytest.fixture(scope="session")
def failed_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Without the drives' reflected inertia the first stage diverges at contact
    (tests/experiment/test_run_dir.py): the run holds only ``none.failed``."""
    out = tmp_path_factory.mktemp("failed") / "run"
    result = simulate(load_experiment(None, [*SHORT, "robot.armature=null"]), out, ["none", "4.2"])
    assert result.summary["status"] == "failed"
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["none.failed"]
    return out
