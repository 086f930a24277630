"""Bad-input cases: runs that are not complete or were killed, plotted and recovered.

Each case starts from a copy of one real run (`simulate --stage all`, 3 s: every stage log a
few chunks long) changed into what a kill, a failure or a user leaves: a stage log cut while
it was being written (``<stage>.<random>.partial/``, summary.json still ``running``), a run
killed during a stage's simulation, a failed or interrupted stage, a deleted or damaged log.
`fcctl plot` names what is missing or unfinished and exits 1 unless --allow-incomplete;
`fcctl recover` (and plot, on its way) turns a killed stage into ``<stage>.killed/``.
The kills themselves, with real processes, are in tests/plots/test_incomplete.py.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from tests.bad_input.harness import REPO, Case, params, run_case

#: The run every case starts from (`_base_run`), copied to RUN in the case's directory.
_BASE: list[Path] = []
RUN = "run"
BASE_ARGS = ("--stage", "all", "--set", "task.duration=3")
FIGURES = ("run/*.png", "run/*.pdf")
KILLED_LOG = ("run/4.4.killed/metadata.yaml", "run/4.4.killed/4.4.killed.mcap")


@pytest.fixture(scope="module", autouse=True)
def _base_run(tmp_path_factory: pytest.TempPathFactory) -> None:
    base = tmp_path_factory.mktemp("logs_base")
    done = subprocess.run(
        [sys.executable, "-m", "fcctl", "simulate", "-o", "run", "-q", *BASE_ARGS],
        cwd=base,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    _BASE[:] = [base / "run"]


def _summary(run: Path) -> dict:
    return json.loads((run / "summary.json").read_text())


def _write_summary(run: Path, summary: dict) -> None:
    (run / "summary.json").write_text(json.dumps(summary, indent=2))


def _copy(directory: Path) -> Path:
    return Path(shutil.copytree(_BASE[0], directory / RUN))


def _complete(directory: Path) -> None:
    _copy(directory)


def _killed_writing(keep: float | int) -> Callable[[Path], None]:
    """Killed while writing stage 4.4's log: the bag in its staging directory, cut after
    `keep` (a fraction of the file, or a byte count); the summary still running."""

    def setup(directory: Path) -> None:
        run = _copy(directory)
        staging = run / "4.4.k1ll3d0x.partial"
        staging.mkdir()
        (run / "4.4").rename(staging / "4.4")
        (staging / "4.4" / "metadata.yaml").unlink()  # written only when the bag is closed
        log = staging / "4.4" / "4.4.mcap"
        data = log.read_bytes()
        log.write_bytes(data[: int(len(data) * keep) if isinstance(keep, float) else keep])
        summary = _summary(run)
        del summary["stages"]["4.4"]
        _write_summary(run, {**summary, "status": "running"})

    return setup


def _killed_simulating(directory: Path) -> None:
    """Killed in stage 4.3's simulation: none and 4.2 recorded, nothing of 4.3 written."""
    run = _copy(directory)
    summary = _summary(run)
    for stage in ("4.3", "4.4"):
        shutil.rmtree(run / stage)
        del summary["stages"][stage]
    _write_summary(run, {**summary, "status": "running"})


def _killed_in_the_first_stage(directory: Path) -> None:
    run = _copy(directory)
    for stage in ("none", "4.2", "4.3", "4.4"):
        shutil.rmtree(run / stage)
    _write_summary(run, {**_summary(run), "status": "running", "stages": {}})


def _ended(status: str) -> Callable[[Path], None]:
    """Stage 4.4 failed or was interrupted at t = 1.23 s, as `fcctl simulate` records it."""

    def setup(directory: Path) -> None:
        run = _copy(directory)
        (run / "4.4").rename(run / f"4.4.{status}")
        summary = _summary(run)
        entry = summary["stages"]["4.4"]
        entry.update(status=status, simulated_time_s=1.23, log=f"4.4.{status}")
        _write_summary(run, {**summary, "status": status, "error": "t = 1.2300 s: ..."})

    return setup


def _without(stage: str) -> Callable[[Path], None]:
    def setup(directory: Path) -> None:
        shutil.rmtree(_copy(directory) / stage)

    return setup


def _damaged_log(directory: Path) -> None:
    (_copy(directory) / "4.2" / "4.2.mcap").write_bytes(b"\x89MCAP0\r\nnot a log")


def _recovered(directory: Path) -> None:
    from fcctl.directories import recover_run

    _killed_writing(0.75)(directory)
    recover_run(directory / RUN)


def _a_sweep(directory: Path) -> None:
    run = _copy(directory)
    (run / "sweep.yaml").write_text("name: s\n")


def _garbled_summary(directory: Path) -> None:
    (_copy(directory) / "summary.json").write_text('{"status": "runn')


CASES = [
    # -- killed while writing a stage's log
    Case(
        id="logs-plot-killed-while-writing",
        category="logs",
        argv=("plot", RUN),
        setup=_killed_writing(0.75),
        exit_code=1,
        message=r"recovered run: stage 4\.4 killed while its log was written; the log is "
        r"recovered up to t = [\d.]+ s(.|\n)*error: run: incomplete run: stage 4\.4 killed, "
        r"logged up to t = [\d.]+ s; nothing drawn \(pass --allow-incomplete",
        leaves=KILLED_LOG,
    ),
    Case(
        id="logs-plot-killed-while-writing-allowed",
        category="logs",
        argv=("plot", RUN, "--allow-incomplete"),
        setup=_killed_writing(0.75),
        exit_code=0,
        message=r"note: run: incomplete run: stage 4\.4 killed, logged up to t = [\d.]+ s",
        stdout=r"wrote run/fig09_x\.png",
        leaves=(*KILLED_LOG, *FIGURES),
    ),
    Case(
        id="logs-recover-killed-while-writing",
        category="logs",
        argv=("recover", RUN),
        setup=_killed_writing(0.75),
        exit_code=0,
        message=r"^\Z",
        stdout=r"run: stage 4\.4 killed while its log was written; the log is recovered up to "
        r"t = [\d.]+ s \(\d+ messages, 4\.4\.killed/\)",
        leaves=KILLED_LOG,
    ),
    Case(
        id="logs-recover-cut-before-a-whole-chunk",
        category="logs",
        argv=("recover", RUN),
        setup=_killed_writing(100),
        exit_code=0,
        message=r"^\Z",
        stdout=r"stage 4\.4 killed while its log was written, before any part of it was whole",
    ),
    Case(
        id="logs-plot-cut-before-a-whole-chunk",
        category="logs",
        argv=("plot", RUN),
        setup=_killed_writing(0),
        exit_code=1,
        message=r"incomplete run: stage 4\.4 killed, nothing of it logged",
    ),
    Case(
        id="logs-plot-recovered-already-allowed",
        category="logs",
        argv=("plot", RUN, "--allow-incomplete", "-q"),
        setup=_recovered,
        exit_code=0,
        message=r"^\Z",  # -q: the note is not an error
        leaves=FIGURES,
    ),
    # -- killed during a stage's simulation
    Case(
        id="logs-plot-killed-simulating",
        category="logs",
        argv=("plot", RUN),
        setup=_killed_simulating,
        exit_code=1,
        message=r"incomplete run: stage 4\.3 killed, nothing of it logged; stage 4\.4 not run",
    ),
    Case(
        id="logs-plot-killed-simulating-allowed",
        category="logs",
        argv=("plot", RUN, "--allow-incomplete"),
        setup=_killed_simulating,
        exit_code=0,
        message=r"note: .*stage 4\.3 killed, nothing of it logged; stage 4\.4 not run",
        leaves=FIGURES,
    ),
    Case(
        id="logs-recover-killed-simulating",
        category="logs",
        argv=("recover", RUN),
        setup=_killed_simulating,
        exit_code=0,
        message=r"^\Z",
        stdout=r"stage 4\.3 killed during its simulation; nothing of it was logged",
    ),
    Case(
        id="logs-plot-killed-in-the-first-stage",
        category="logs",
        argv=("plot", RUN, "--allow-incomplete"),
        setup=_killed_in_the_first_stage,
        exit_code=1,
        message=r"incomplete run: stage none killed, nothing of it logged; stages 4\.2, 4\.3, "
        r"4\.4 not run: no stage log to plot",
    ),
    # -- stages that ended early, or whose logs are gone
    Case(
        id="logs-plot-failed-stage",
        category="logs",
        argv=("plot", RUN),
        setup=_ended("failed"),
        exit_code=1,
        message=r"incomplete run: stage 4\.4 failed at t = 1\.23 s; nothing drawn",
    ),
    Case(
        id="logs-plot-failed-stage-allowed",
        category="logs",
        argv=("plot", RUN, "--allow-incomplete"),
        setup=_ended("failed"),
        exit_code=0,
        message=r"note: run: incomplete run: stage 4\.4 failed at t = 1\.23 s",
        leaves=FIGURES,
    ),
    Case(
        id="logs-plot-interrupted-stage",
        category="logs",
        argv=("plot", RUN),
        setup=_ended("interrupted"),
        exit_code=1,
        message=r"incomplete run: stage 4\.4 interrupted at t = 1\.23 s",
    ),
    Case(
        id="logs-plot-missing-stage-log",
        category="logs",
        argv=("plot", RUN),
        setup=_without("4.3"),
        exit_code=1,
        message=r"incomplete run: stage 4\.3: no log",
    ),
    Case(
        id="logs-plot-damaged-stage-log",
        category="logs",
        argv=("plot", RUN, "--allow-incomplete"),
        setup=_damaged_log,
        exit_code=2,
        message=r"^error: run/4\.2: cannot read the stage log",
    ),
    # -- recover on what is not a killed run
    Case(
        id="logs-recover-complete-run",
        category="logs",
        argv=("recover", RUN),
        setup=_complete,
        exit_code=0,
        message=r"^\Z",
        stdout=r"nothing to recover",
    ),
    Case(
        id="logs-recover-missing-directory",
        category="logs",
        argv=("recover", "nowhere"),
        exit_code=2,
        message=r"^error: nowhere: no such run directory\n\Z",
    ),
    Case(
        id="logs-recover-a-file",
        category="logs",
        argv=("recover", "taken"),
        files={"taken": "a file\n"},
        exit_code=2,
        message=r"^error: taken: is not a directory\n\Z",
    ),
    Case(
        id="logs-recover-not-a-run",
        category="logs",
        argv=("recover", "empty"),
        files={"empty": None},
        exit_code=2,
        message=r"^error: empty: not a run directory: no summary\.json",
    ),
    Case(
        id="logs-recover-a-sweep",
        category="logs",
        argv=("recover", RUN),
        setup=_a_sweep,
        exit_code=2,
        message=r"^error: run: is a sweep directory \(sweep\.yaml\), not a run",
    ),
    Case(
        id="logs-recover-garbled-summary",
        category="logs",
        argv=("recover", RUN),
        setup=_garbled_summary,
        exit_code=2,
        message=r"^error: run/summary\.json: cannot read the run summary",
    ),
]

#: case id -> why it is not handled yet (a strict xfail).
KNOWN_GAPS: dict[str, str] = {}


@pytest.mark.parametrize("case", params(CASES, KNOWN_GAPS))
def test_case(case: Case, tmp_path: Path) -> None:
    run_case(case, tmp_path)


def test_recovery_records_the_killed_stage_and_is_done_once(tmp_path: Path) -> None:
    from fcctl.directories import recover_run

    _killed_writing(0.75)(tmp_path)
    run = tmp_path / RUN
    (run / ".summary.json.999999999.tmp").write_text("{")  # a kill mid-rename leaves one
    recovery = recover_run(run)
    summary = _summary(run)
    assert (summary["status"], summary["error"]) == ("killed", recovery.message)
    assert summary["stages"]["4.4"] == {
        "status": "killed",
        "message": recovery.message,
        "simulated_time_s": recovery.last_time,
        "log": "4.4.killed",
    }
    assert recovery.last_time is not None and 0.0 < recovery.last_time < 3.0
    assert not list(run.glob(".*.tmp")) and not list(run.glob("*.partial"))
    assert recover_run(run).message == ""  # nothing left to do
    assert _summary(run) == summary
