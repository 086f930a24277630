"""Every failure inside a run is a reported failure, and no outcome is reported that did not
happen (issue 11, requirements 2 and 6).

Real runs of the shipped point-surface experiment, changed the way a user would change it: a
config that diverges, a record that does not fit in memory, a log that cannot be written, an
object never reached or one that moves away. A failed run says once, on stderr, when and what
(`run failed: t = … s: …`), exits 1, keeps what was recorded in `<stage>.failed/` and leaves a
summary.json that is valid JSON and says `failed`, never `running`.
"""

from __future__ import annotations

import json
import math
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import fcctl
from fcctl.control.controller import CycleOutput
from fcctl.errors import ConfigError, SimulationError
from fcctl.experiment.metrics import json_ready
from fcctl.experiment.runner import check_decision
from fcctl.logs import read_stage

REPO = Path(__file__).resolve().parents[2]
#: Configs that really diverge, with what the failure names.
DIVERGING = {
    # A 2 kHz position loop at a 1 kHz servo step: the integration blows up at once.
    "servo-bandwidth": (["robot.servo.bandwidth=2000"], "plant state"),
    # A 1 g tool on the stiff sensor rings far above what a 1 ms step integrates; the springs'
    # pre-stress, set for the design's 60 kg tool, throws it off in the first step.
    "tiny-tool-mass": (["tool.mass=0.001"], "plant state"),
    # A sensor 1000 times softer than the §5 design: the 60 kg tool sags past its range.
    "soft-sensor": (
        ["sensor.design=null", "sensor.stiffness_diagonal=[1000, 1000, 1000, 10, 10, 10]"],
        "sensor deflection",
    ),
}


def _strict_json(path: Path) -> dict:
    """summary.json as a strict JSON reader sees it: NaN and Infinity are not JSON."""

    def refuse(constant: str) -> None:
        raise AssertionError(f"{path.name} holds {constant}")

    data: dict = json.loads(path.read_text(), parse_constant=refuse)
    return data


def _simulate(
    tmp_path: Path,
    *sets: str,
    stage: str | None = None,
    preexec: Callable[[], None] | None = None,
    env: dict[str, str] | None = None,
) -> subprocess.CompletedProcess[str]:
    argv = [sys.executable, "-m", "fcctl", "simulate", "--out", "run"]
    argv += [arg for s in sets for arg in ("--set", s)]
    argv += ["--stage", stage] if stage else []
    return subprocess.run(
        argv,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        preexec_fn=preexec,
        env={**os.environ, "PYTHONPATH": str(REPO), **(env or {})},
    )


def _one_failure_line(done: subprocess.CompletedProcess[str]) -> str:
    """The run's single `run failed:` line on stderr; nothing else that looks like a crash."""
    everything = done.stdout + done.stderr
    assert "Traceback" not in everything and "Warning" not in everything, everything
    assert done.returncode == 1, everything
    lines = [line for line in done.stderr.splitlines() if line.startswith("run failed: ")]
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith("run failed: t = "), lines[0]
    return lines[0].removeprefix("run failed: ")


@pytest.mark.parametrize("name", DIVERGING)
def test_a_diverging_run_is_one_reported_failure(tmp_path: Path, name: str) -> None:
    sets, quantity = DIVERGING[name]
    done = _simulate(tmp_path, "task.duration=0.5", *sets)
    reason = _one_failure_line(done)
    assert quantity in reason
    run = tmp_path / "run"
    summary = _strict_json(run / "summary.json")
    assert summary["status"] == "failed" and summary["error"] == reason
    stage = summary["stages"]["none"]
    assert stage["status"] == "failed" and stage["log"] == "none.failed"
    assert stage["flags"] == {}  # the failure is the reason; no flags on top
    assert not (run / "none").exists()
    kept = read_stage(run / "none.failed")  # what was recorded up to the failure
    assert kept.status == "failed" and 0 < len(kept.plant_time) < 500


def test_non_finite_metrics_are_written_as_null(tmp_path: Path) -> None:
    """A desired force that overflows the metrics (|f_d| = ∞ in double precision): the run
    fails when the robot cannot reach the pose it asks for, and the summary stays JSON."""
    done = _simulate(tmp_path, "task.duration=1.0", "controller.desired_wrench=[0,0,1e300,0,0,0]")
    assert "joint target" in _one_failure_line(done)
    stage = _strict_json(tmp_path / "run" / "summary.json")["stages"]["none"]
    assert stage["status"] == "failed"
    assert stage["desired_normal_force_N"] is None  # ∞ is no number JSON can hold


def test_json_ready_replaces_every_non_finite_number_and_names_it() -> None:
    clean, found = json_ready({"a": math.nan, "b": [1.0, -math.inf], "c": {"d": math.inf}, "e": 2})
    assert clean == {"a": None, "b": [1.0, None], "c": {"d": None}, "e": 2}
    assert found == ["a", "b[1]", "c.d"]
    json.dumps(clean, allow_nan=False)


def test_a_non_finite_controller_decision_stops_the_run() -> None:
    """The loop's check of the controller's decision names the quantity that is not finite."""
    pose = pin.SE3.Identity()
    out = CycleOutput(
        time=0.25,
        phase=3,
        reference_pose=pose,
        desired_pose=pose,
        actual_pose=pose,
        measured_wrench_tcp=np.array([0.0, 0.0, math.nan, 0.0, 0.0, 0.0]),
        desired_wrench_tcp=np.zeros(6),
        measured_rotation_tcp=np.zeros(3),
        detection=None,
        segment=None,  # type: ignore[arg-type]  # not looked at by the check
    )
    with pytest.raises(SimulationError, match=r"t = 0\.2500 s: controller measured wrench"):
        check_decision(out)
    check_decision(
        CycleOutput(**{**out.__dict__, "measured_wrench_tcp": np.zeros(6)})
    )  # finite: no error


def test_the_api_raises_simulation_error_with_the_partial_run(tmp_path: Path) -> None:
    overrides = {"task.duration": 0.5, "robot.servo.bandwidth": 2000.0}
    for out in (None, tmp_path / "run"):
        with pytest.raises(SimulationError, match="plant state") as caught:
            fcctl.simulate("paper/point_surface", overrides=overrides, out=out)
        run = caught.value.run
        assert run.status == "failed" and "plant state" in run.error
        stage = run["none"]
        assert stage.status == "failed" and stage.metrics["status"] == "failed"
        assert 0 < len(stage.record.plant_time) < 500
    assert fcctl.load_run(tmp_path / "run").status == "failed"


def _limit_address_space() -> None:
    """The child's address space: what the imports and a short run take (about 350 MB with
    one BLAS thread), and some room, but not that of a long run's record."""
    resource.setrlimit(resource.RLIMIT_AS, (640 * 2**20, 640 * 2**20))


def test_a_record_that_does_not_fit_in_memory_is_a_failed_run(tmp_path: Path) -> None:
    """25 minutes of simulated time record about 530 MB: beyond the child's address space,
    the allocation raises MemoryError, which must end as a failed run."""
    done = _simulate(
        tmp_path,
        "task.duration=1500",
        preexec=_limit_address_space,
        # one BLAS thread: a smaller, steadier address space; a memory budget that lets the
        # config past validation (config/record.py), so that it is the run that meets the limit
        env={"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "FCCTL_MEMORY_BUDGET": "100G"},
    )
    reason = _one_failure_line(done)
    assert reason.startswith("t = 0.0000 s: record: out of memory"), reason
    assert "task.duration" in reason  # what to change
    run = tmp_path / "run"
    summary = _strict_json(run / "summary.json")
    assert summary["status"] == "failed" and summary["stages"]["none"]["log"] == "none.failed"
    assert len(read_stage(run / "none.failed").plant_time) == 0  # nothing was recorded


def _limit_file_size() -> None:
    """Files of at most 100 kB: config.yaml and summary.json fit, a stage's log does not
    (the write fails with EFBIG; Python ignores SIGXFSZ)."""
    resource.setrlimit(resource.RLIMIT_FSIZE, (100_000, 100_000))


def test_a_log_that_cannot_be_written_fails_the_run_and_says_why(tmp_path: Path) -> None:
    done = _simulate(tmp_path, "task.duration=0.5", preexec=_limit_file_size)
    reason = _one_failure_line(done)
    assert "log none" in reason and "File too large" in reason
    run = tmp_path / "run"
    summary = _strict_json(run / "summary.json")
    assert summary["status"] == "failed" and summary["error"] == reason
    stage = summary["stages"]["none"]
    assert stage["status"] == "failed" and stage["log"] is None
    assert "File too large" in stage["log_error"]
    assert sorted(p.name for p in run.iterdir()) == ["config.yaml", "summary.json"]


def _make_unwritable(directory: Path) -> Callable[[], None] | None:
    """Take away the right to create files in `directory` (chmod, or for root, which chmod
    does not stop, the immutable attribute); the undo, or None where neither works here."""
    root = os.geteuid() == 0

    def undo() -> None:
        if root:
            subprocess.run(["chattr", "-i", str(directory)], check=False, capture_output=True)
        else:
            directory.chmod(0o755)

    if not root:
        directory.chmod(0o555)
    elif (
        shutil.which("chattr") is None
        or subprocess.run(["chattr", "+i", str(directory)], capture_output=True).returncode
    ):
        return None
    try:
        (directory / "probe").touch()
    except OSError:
        return undo
    (directory / "probe").unlink()  # the right is still there: this system cannot take it
    undo()
    return None


def test_a_run_directory_that_becomes_unwritable_mid_run_fails_the_run(tmp_path: Path) -> None:
    """The run directory loses its write permission while the first of four stages runs:
    its log cannot be written; summary.json, still writable in place, says failed and why."""
    run = tmp_path / "run"
    argv = [sys.executable, "-m", "fcctl", "simulate", "--out", "run", "--stage", "all"]
    argv += ["--set", "task.duration=3.0"]
    proc = subprocess.Popen(
        argv,
        cwd=tmp_path,
        text=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    deadline = time.monotonic() + 60
    while not (run / "summary.json").exists():  # the run has started
        assert time.monotonic() < deadline and proc.poll() is None
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGSTOP)  # hold it while the permission goes
    undo = _make_unwritable(run)
    os.kill(proc.pid, signal.SIGCONT)
    if undo is None:
        proc.kill()
        proc.communicate()
        pytest.skip("no way to make a directory unwritable here")
    try:
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        undo()
    reason = _one_failure_line(subprocess.CompletedProcess(argv, proc.returncode, stdout, stderr))
    assert "log " in reason and ("Permission denied" in reason or "not permitted" in reason)
    summary = _strict_json(run / "summary.json")
    assert summary["status"] == "failed" and summary["error"] == reason
    failed = [m for m in summary["stages"].values() if m["status"] == "failed"]
    assert len(failed) == 1 and failed[0]["log"] is None and failed[0]["log_error"]
    assert not list(run.glob("*.partial"))


# -- requirement 6: outcomes that did not happen are not reported ------------------------------


def _run(**overrides: object) -> dict:
    """One stage in memory, `a__b=v` for the override a.b = v; its metrics as summary.json
    holds them."""
    values = {key.replace("__", "."): value for key, value in overrides.items()}
    run = fcctl.simulate("paper/point_surface", overrides=values)
    return dict(run["none"].metrics)


def test_an_object_never_reached_is_no_contact(tmp_path: Path) -> None:
    """The hub 5 cm further than programmed: the approach ends in free space, where the
    heavy tool rings as the robot stops; the controller takes that for contact, but the tool
    never touched anything, and neither the summary nor the terminal may say it did."""
    done = _simulate(tmp_path, "task.duration=3.0", "contact.object.offset.position=[0, 0, 0.05]")
    assert done.returncode == 0, done.stderr
    assert "\n  no contact\n" in done.stdout
    assert not re.search(r"^\s*contact at", done.stdout, re.MULTILINE)
    assert "flagged: the tool never touched the object" in done.stdout
    summary = _strict_json(tmp_path / "run" / "summary.json")
    assert summary["status"] == "complete"
    stage = summary["stages"]["none"]
    assert stage["contact_time_s"] is None and stage["touch_time_s"] is None
    assert stage["contact_declared_s"] is not None  # the controller's mistake stays visible
    assert "no_contact" in stage["flags"]
    assert "normal_force_final_mean_N" not in stage  # no force was held: no force figures


def test_no_contact_is_not_flagged_where_no_object_is_configured() -> None:
    metrics = _run(task__duration=3.0, contact__type="none")
    assert metrics["contact_time_s"] is None and metrics["flags"] == {}


def test_contact_lost_when_the_object_moves_away_is_reported(tmp_path: Path) -> None:
    """The car body drives off along the surface normal at 2 cm/s from 2.5 s, faster than
    the controller's 0.15 s smoothing lets the tool follow."""
    conveyor = "contact.object.conveyor={velocity: [0.02, 0, 0], start: 2.5}"
    done = _simulate(tmp_path, "task.duration=4.0", conveyor)
    assert done.returncode == 0, done.stderr
    assert "lost at" in done.stdout and "flagged: contact lost" in done.stdout
    stage = _strict_json(tmp_path / "run" / "summary.json")["stages"]["none"]
    assert stage["status"] == "complete"
    assert 2.5 <= stage["contact_lost_s"] < 3.0
    assert 0.5 < stage["contact_lost_duration_s"] <= 4.0 - stage["contact_lost_s"]
    assert "contact_lost" in stage["flags"]


def test_a_held_contact_is_not_lost() -> None:
    metrics = _run(task__duration=4.0)
    assert metrics["contact_lost_s"] is None and metrics["contact_lost_duration_s"] == 0.0
    assert metrics["touch_time_s"] <= metrics["contact_time_s"]


@pytest.mark.parametrize(
    ("wrench", "words"),
    [("[0, 0, -100, 0, 0, 0]", "pulls the tool away"), ("[100, 0, 0, 0, 0, 0]", "does not press")],
)
def test_a_desired_force_that_does_not_press_is_refused_at_validation(
    tmp_path: Path, wrench: str, words: str
) -> None:
    config = tmp_path / "pull.yaml"
    config.write_text(
        f"extends: paper/point_surface\ncontroller:\n  desired_wrench: {wrench}\n",
        encoding="utf-8",
    )
    with pytest.raises(ConfigError) as caught:
        fcctl.load_config(config)
    (problem,) = caught.value.problems
    assert problem.path == "controller.desired_wrench" and words in problem.message
    assert (problem.location.source, problem.location.line) == (str(config), 3)


def test_the_normal_is_the_objects_so_a_turned_object_takes_the_force_it_pushes_back() -> None:
    """An object turned upside down (its normal along −z of the tcp) is pressed by −z."""
    config = fcctl.load_config(
        "paper/point_surface",
        overrides={
            "controller.desired_wrench": [0, 0, -100, 0, 0, 0],
            "contact.object.offset.rotvec": [3.1, 0, 0],
        },
    )
    assert config.controller.desired_wrench[2] == -100.0


def test_a_short_run_that_never_reaches_the_hold_is_flagged() -> None:
    metrics = _run(task__duration=1.5)
    assert metrics["status"] == "complete"
    assert "no_hold" in metrics["flags"] and "force_error" in metrics["flags"]


def test_a_contact_declared_on_noise_is_flagged() -> None:
    """A contact threshold below the sensor noise: the controller declares contact in free
    space, before the tool reaches the hub."""
    metrics = _run(task__duration=3.0, controller__contact_threshold=0.001)
    assert metrics["contact_declared_s"] < metrics["touch_time_s"]
    assert "early_contact" in metrics["flags"]


def test_a_missed_force_is_flagged_not_failed_and_the_tolerance_is_configurable() -> None:
    """Form fit with the per-axis compliance model presses about twice the desired force
    (docs/results/form-fit.md): a true miss, flagged with the force and the tolerance; with a
    tolerance of 150 % it is not."""
    run = fcctl.simulate("paper/form_fit")
    metrics = run["none"].metrics
    assert run.status == "complete" and metrics["normal_force_final_error"] > 0.9
    error = 100.0 * metrics["normal_force_final_error"]
    assert f"+{error:.1f} %" in metrics["flags"]["force_error"]
    assert "20 %" in metrics["flags"]["force_error"]
    lenient = fcctl.simulate("paper/form_fit", overrides={"task.force_tolerance": 1.5})
    assert lenient["none"].metrics["flags"] == {}
