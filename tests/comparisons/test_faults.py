"""fcctl compare under faults: a worker process that dies is not a failed run; a comparison
interrupted or killed hard keeps what finished, and the same command runs only the rest."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fcctl.comparisons import load_comparison, run_comparison
from fcctl.errors import ConfigError
from tests.sweeps.cluster import killing_local_workers

from .test_compare import SPEC as SMALL

REPO = Path(__file__).resolve().parents[2]
# The small comparison of test_compare at 3 axis values: 6 runs of about 0.2 s, no logs.
SPEC = SMALL.replace("values: [0.005, 0.01]", "values: [0.005, 0.01, 0.02]").replace(
    "keep: runs", "keep: metrics"
)


def _statuses(out: Path) -> list[str]:
    summary = json.loads((out / "summary.json").read_text())
    return [r["status"] for r in summary["results"]]


def test_a_worker_process_that_keeps_dying_leaves_its_runs_pending_not_failed(
    tmp_path: Path,
) -> None:
    (tmp_path / "spec.yaml").write_text(SPEC)
    comparison = load_comparison(tmp_path / "spec.yaml")
    out = tmp_path / "out"
    finished: list[str] = []
    with killing_local_workers(lambda: bool(finished)):  # after the first run
        result = run_comparison(
            comparison, out, workers=2, on_run=lambda run, outcome: finished.append(run.run_id)
        )
    assert result.lost is not None and "also when it ran alone" in result.lost
    assert result.failed == 0 and 1 <= len(finished) < 6
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["interrupted_by"] == result.lost
    statuses = _statuses(out)
    assert sorted(set(statuses)) == ["complete", "pending"], statuses
    assert result.pending == statuses.count("pending")
    done = {r["run_id"]: r for r in summary["results"] if r["status"] == "complete"}

    ran: list[str] = []
    again = run_comparison(
        comparison, out, workers=2, on_run=lambda run, outcome: ran.append(run.run_id)
    )
    assert sorted(ran) == sorted(r.run_id for r in comparison.runs if r.run_id not in done)
    assert again.skipped == len(done) and again.lost is None
    final = json.loads((out / "summary.json").read_text())
    assert final["status"] == "complete" and _statuses(out) == ["complete"] * 6
    for entry in final["results"]:  # the runs of the first invocation kept their numbers
        if entry["run_id"] in done:
            assert entry["metrics"] == done[entry["run_id"]]["metrics"]


@pytest.mark.parametrize(
    ("signum", "status"),
    [(signal.SIGKILL, "running"), (signal.SIGINT, "interrupted")],
    ids=["killed-hard", "ctrl-c"],
)
def test_a_stopped_comparison_never_looks_finished_and_the_same_command_finishes_it(
    tmp_path: Path, signum: int, status: str
) -> None:
    (tmp_path / "spec.yaml").write_text(SPEC)
    out = tmp_path / "out"
    argv = [sys.executable, "-m", "fcctl", "compare", "spec.yaml", "--out", "out", "--workers"]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    first = subprocess.Popen(
        [*argv, "2"],
        cwd=tmp_path,
        env=env,
        text=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and first.poll() is None:
        if (out / "summary.json").is_file() and "complete" in _statuses(out):
            break
        time.sleep(0.01)
    first.send_signal(signum)
    _, stderr = first.communicate(timeout=60)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == status  # never `complete` with runs not done
    kept = [r for r in summary["results"] if r["status"] == "complete"]
    assert 1 <= len(kept) < 6 and "failed" not in _statuses(out)
    if signum == signal.SIGINT:
        assert first.returncode == 1 and summary["interrupted_by"] == "SIGINT"
        assert stderr.splitlines()[-1] == (
            f"comparison interrupted by SIGINT; {6 - len(kept)} of 6 runs pending; "
            "run the same command again to finish them"
        )

    second = subprocess.run(
        [*argv, "1"], cwd=tmp_path, env=env, text=True, capture_output=True, timeout=120
    )
    assert second.returncode == 0, second.stderr
    assert f"{len(kept)} of 6 runs were already recorded" in second.stdout
    assert second.stderr.count(": complete") == 6 - len(kept)  # a line per run it ran
    assert _statuses(out) == ["complete"] * 6

    (tmp_path / "other.yaml").write_text(SPEC.replace("0.02]", "0.03]"))
    with pytest.raises(ConfigError, match=r"holds a different comparison \(it differs in the spec"):
        run_comparison(load_comparison(tmp_path / "other.yaml"), out, workers=1)


def test_resuming_refuses_a_directory_whose_runs_configs_changed(tmp_path: Path) -> None:
    (tmp_path / "base.yaml").write_text("extends: section2/pressing\ntask: {duration: 0.3}\n")
    (tmp_path / "spec.yaml").write_text(
        "name: edited\nbase: base.yaml\nvariants: [{name: a}]\nmetrics: [peak_normal_force_N]\n"
    )
    out = tmp_path / "out"
    run_comparison(load_comparison(tmp_path / "spec.yaml"), out, workers=1)
    # the spec is the same text, but a run would now be another experiment
    (tmp_path / "base.yaml").write_text("extends: section2/pressing\ntask: {duration: 0.4}\n")
    with pytest.raises(ConfigError, match=r"it differs in the experiment configs of its runs"):
        run_comparison(load_comparison(tmp_path / "spec.yaml"), out, workers=1)
