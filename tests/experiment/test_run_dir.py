"""The run directory contract (docs/design.md §5): logs, summary, failure and interruption marks."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from fcctl.config import load_experiment
from fcctl.experiment.run_dir import simulate
from fcctl.logs import read_stage, typestore
from fcctl.signals import PLANT_RATE

SHORT = ["task.duration=2.0"]


def _fcctl(*args: str, cwd: Path) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "fcctl", *args],
        cwd=cwd,
        text=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )


def test_logs_read_back_through_rosbags_equal_the_recorded_arrays(tmp_path: Path) -> None:
    result = simulate(load_experiment(None, SHORT), tmp_path / "run", ["none"])
    assert result.summary["status"] == "complete"
    record = result.outcomes["none"].record
    back = read_stage(tmp_path / "run" / "none")
    for name in ("controller_time", "plant_time"):
        np.testing.assert_allclose(getattr(back, name), getattr(record, name), atol=1e-9)
    for name in (
        "reference_pose",
        "desired_pose",
        "actual_pose",
        "measured_deflection",
        "measured_wrench_tcp",
        "desired_wrench_tcp",
        "phi0",
        "measured_rotation_tcp",
        "tcp_pose",
        "contact_wrench_tcp",
        "joint_position",
        "joint_velocity",
        "joint_effort",
        "delta",
        "phase",
        "contact_detected",
        "saturated",
    ):
        assert np.array_equal(getattr(back, name), getattr(record, name)), name
    assert back.joint_names == record.joint_names
    # An independent look with AnyReader: every contract topic is there, plant topics at
    # the plant rate, controller topics at the controller rate, all on the simulation clock.
    counts = {}
    with AnyReader([tmp_path / "run" / "none"], default_typestore=typestore()) as reader:
        for connection in reader.connections:
            counts[connection.topic] = connection.msgcount
        last = max(ts for _, ts, _ in reader.messages())
    n_c, n_p = len(record.controller_time), len(record.plant_time)
    assert counts == {
        "/fcctl/reference_pose": n_c,
        "/fcctl/desired_pose": n_c,
        "/fcctl/actual_pose": n_c,
        "/fcctl/sensor/deflection": n_c,
        "/fcctl/controller/state": n_c,
        "/tf": len(record.plant_time[::10]),  # 100 Hz (logging.tf_rate) of the 1 kHz plant
        "/tf_static": 1,
        "/robot_description": 1,
        "/fcctl/tcp_pose": n_p,
        "/fcctl/contact/wrench": n_p,
        "/joint_states": n_p,
    }
    assert last == round(record.plant_time[-1] * 1e9)
    assert {"tcp_pose", "joint_position"} <= PLANT_RATE
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["stages"]["none"]["log"] == "none"
    assert (tmp_path / "run" / "config.yaml").read_text().startswith("name: point_surface")


def test_same_config_and_seed_give_identical_logs(tmp_path: Path) -> None:
    for name, seed in (("a", 1), ("b", 1), ("c", 2)):
        simulate(load_experiment(None, [*SHORT, f"seed={seed}"]), tmp_path / name, ["none"])
    data = {n: (tmp_path / n / "none" / "none.mcap").read_bytes() for n in "abc"}
    assert data["a"] == data["b"]
    assert data["a"] != data["c"]  # the seed drives the sensor noise


def test_bad_input_exits_2_with_a_message_and_leaves_no_run_directory(tmp_path: Path) -> None:
    out = tmp_path / "run"
    for args, message in (
        (["simulate", str(tmp_path / "missing.yaml")], "missing.yaml: no such file"),
        (["simulate", "--set", "tool.mass=-1"], "tool.mass: Input should be greater than 0"),
        (["simulate", "--set", "robot.urdf=/nonexistent.urdf"], "robot.urdf: file not found"),
        (["simulate", "--set", "controller.stage=4.9"], "controller.stage: Input should be"),
    ):
        proc = _fcctl(*args, "--out", str(out), cwd=tmp_path)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 2, err
        assert message in err and "Traceback" not in err
        assert not out.exists()


def test_an_existing_run_directory_is_not_overwritten(tmp_path: Path) -> None:
    out = tmp_path / "run"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    proc = _fcctl("simulate", "--out", str(out), cwd=tmp_path)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2
    assert "exists and is not empty" in err
    assert (out / "keep.txt").read_text() == "mine"


def test_a_diverging_run_stops_with_exit_1_and_is_marked_failed(tmp_path: Path) -> None:
    """Without the drives' reflected inertia the wrist servo exceeds the explicit damping
    limit of the integrator: the run diverges and must say when and what (the plant state or
    the sensor deflection, whichever of the two per-cycle checks trips first)."""
    out = tmp_path / "run"
    proc = _fcctl("simulate", "--out", str(out), "--set", "robot.armature=null", cwd=tmp_path)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err
    assert "run failed: t = " in err and "diverged" in err
    assert "sensor deflection" in err or "plant state: state is not finite" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed"
    assert summary["stages"]["none"]["status"] == "failed"
    assert summary["stages"]["none"]["log"] == "none.failed"
    assert not (out / "none").exists()
    back = read_stage(out / "none.failed")  # what was recorded up to the failure is kept
    assert back.status == "failed" and 0 < back.controller_time[-1] < 12.0


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_stopped_run_is_marked_interrupted(tmp_path: Path, signum: int) -> None:
    out = tmp_path / "run"
    # Long enough (about 7 s of simulation here) that the signal lands in the run whatever
    # the machine's speed: a 120 s run was over before the signal once the loop got faster.
    proc = _fcctl("simulate", "--out", str(out), "--set", "task.duration=600", cwd=tmp_path)
    deadline = time.monotonic() + 60
    while not (out / "summary.json").exists():  # the loop has started, handlers installed
        assert time.monotonic() < deadline and proc.poll() is None
        time.sleep(0.05)
    time.sleep(0.5)  # into the set-up or the loop: both must end interrupted
    os.kill(proc.pid, signum)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 1
    assert f"interrupted by {signal.Signals(signum).name}" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    assert summary["stages"]["none"]["log"] == "none.interrupted"
    assert not (out / "none").exists()
    back = read_stage(out / "none.interrupted")
    assert back.status == "interrupted"
    # What was recorded up to the signal is kept (nothing if it came before the first step).
    assert len(back.plant_time) == 0 or back.plant_time[-1] < 600.0
