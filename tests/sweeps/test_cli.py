"""`fcctl sweep` as a user runs it: killed hard and run again, Ctrl-C, bad input."""

from __future__ import annotations

import csv
import json
import signal
from collections.abc import Callable
from pathlib import Path

import psutil

from .conftest import METRICS, sweep_process, wait_for_records

Write = Callable[[str], Path]

# 24 runs of 6 s (about 0.08 s each, 1 s for the sweep on 2 workers): long enough to be caught
# part-way well after the third record, short for the suite.
SPEC = f"""name: kill
base: BASE
overrides: {{task.duration: 6.0}}
axes:
  - path: contact.friction.coefficient
    range: {{start: 0.02, stop: 0.3, num: 12}}
seeds: 2
metrics: {METRICS}
"""


def test_a_sweep_killed_hard_redoes_only_the_unfinished_runs(
    write_spec: Write, tmp_path: Path
) -> None:
    spec = write_spec(SPEC)
    out = tmp_path / "out"
    first = sweep_process(str(spec), "--out", str(out), "--workers", "2", cwd=tmp_path)
    wait_for_records(out / "points", 3, first)
    workers = psutil.Process(first.pid).children(recursive=True)
    first.send_signal(signal.SIGKILL)
    first.communicate()
    # its worker processes notice and exit (none left running on a shared machine)
    _, alive = psutil.wait_procs(workers, timeout=10)
    assert not alive, alive
    # A kill between a record's temporary file and its rename can leave `.NAME.PID.tmp`;
    # the records themselves are whole, each one.
    records = sorted((out / "points").glob("*.json"))
    assert all(json.loads(p.read_text())["run_id"] == p.stem for p in records)
    before = {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in records}
    assert 3 <= len(before) < 24, len(before)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "incomplete"  # written as it started: never looks finished

    second = sweep_process(str(spec), "--out", str(out), "--workers", "2", cwd=tmp_path)
    stdout, stderr = second.communicate(timeout=120)
    assert second.returncode == 0, stderr
    assert f"{len(before)} of 24 runs were already recorded" in stdout
    assert f"ran {24 - len(before)}: 24 complete, 0 failed, 0 pending of 24" in stdout
    after = {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in (out / "points").iterdir()}
    assert not any(name.endswith(".tmp") for name in after)  # the resumed sweep cleaned up
    assert len(after) == 24
    assert all(after[name] == value for name, value in before.items())  # not run again
    with open(out / "results.csv", encoding="utf-8") as stream:
        rows = list(csv.DictReader(stream))
    assert [int(r["index"]) for r in rows] == list(range(24))
    assert all(r["status"] == "complete" and r["peak_normal_force_N"] for r in rows)


def test_ctrl_c_stops_cleanly_and_the_same_command_finishes(
    write_spec: Write, tmp_path: Path
) -> None:
    spec = write_spec(SPEC)
    out = tmp_path / "out"
    first = sweep_process(str(spec), "--out", str(out), "--workers", "2", cwd=tmp_path)
    wait_for_records(out / "points", 2, first)
    first.send_signal(signal.SIGINT)
    stdout, stderr = first.communicate(timeout=60)
    assert first.returncode == 1, (stdout, stderr)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["pending"] > 0
    assert summary["interrupted_by"] == "SIGINT"
    assert stderr.splitlines()[-1] == (
        f"sweep interrupted by SIGINT; {summary['pending']} of 24 runs pending; "
        "run the same command again to finish them"
    )
    second = sweep_process(str(spec), "--out", str(out), "--workers", "1", cwd=tmp_path)
    stdout, stderr = second.communicate(timeout=120)
    assert second.returncode == 0, stderr
    assert f"{summary['complete']} of 24 runs were already recorded" in stdout
    assert json.loads((out / "summary.json").read_text())["status"] == "complete"


def test_bad_spec_is_exit_2_with_its_location(write_spec: Write, tmp_path: Path) -> None:
    spec = write_spec(SPEC.replace("contact.friction.coefficient", "contact.friction.coef"))
    process = sweep_process(str(spec), "--out", str(tmp_path / "out"), cwd=tmp_path)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 2
    assert f"error: {spec}:5:11: contact.friction.coef: unknown key 'coef'" in stderr
    assert not (tmp_path / "out").exists()  # nothing ran, nothing was created
