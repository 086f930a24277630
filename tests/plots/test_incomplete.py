"""A run killed hard (SIGKILL), then plotted and recovered, as a user would meet it.

Each test kills a real `fcctl simulate` process at a chosen moment (bounded polling of what it
has written so far), then runs `fcctl plot` and `fcctl recover` as processes: the plot names
the unfinished stage and exits 1, draws what there is with --allow-incomplete and says so in
every figure, and the killed stage's half-written log is recovered into `<stage>.killed/`,
which rosbags and ``mcap`` read like any other stage log.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from mcap.reader import make_reader
from PIL import Image
from rosbags.rosbag2 import Reader, ReaderError

from fcctl.plots import run_figures
from fcctl.plots.run import read_run

REPO = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(REPO), "COLUMNS": "200"}
#: A stage's log (12 s of the paper's experiment) is some 3.8 MB, its chunks (1 MiB of messages
#: each) some 0.4 MB compressed: killed at 1.5 MB, its writer has written three whole chunks
#: and has five to go.
KILL_AT_BYTES = 1_500_000


def fcctl(*argv: str | Path, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "fcctl", *map(str, argv)],
        cwd=cwd,
        env=ENV,
        capture_output=True,
        text=True,
        timeout=120,
        stdin=subprocess.DEVNULL,
    )


def kill_when(argv: list[str], cwd: Path, ready: Callable[[], bool], timeout: float = 60) -> bool:
    """Start `fcctl argv`, SIGKILL it as soon as `ready()`; False if it ended first."""
    process = subprocess.Popen(
        [sys.executable, "-m", "fcctl", *argv],
        cwd=cwd,
        env=ENV,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        stdin=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + timeout
    try:
        while process.poll() is None and time.monotonic() < deadline:
            if ready():
                process.send_signal(signal.SIGKILL)
                process.wait(timeout=10)
                return True
            time.sleep(0.001)
        return False
    finally:
        if process.poll() is None:
            process.kill()
            process.wait(timeout=10)


def partial_mcap(run: Path) -> Path | None:
    found = sorted(run.glob("*.partial/*/*.mcap"))
    return found[0] if found else None


def summary(run: Path) -> dict:
    return json.loads((run / "summary.json").read_text())


@pytest.fixture(scope="module")
def complete(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The same run, not killed: the same config and seed give the same log, byte for byte."""
    base = tmp_path_factory.mktemp("complete")
    done = fcctl("simulate", "-o", "run", "-q", cwd=base)
    assert done.returncode == 0, done.stderr
    return base / "run"


@pytest.fixture(scope="module")
def killed_writing(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int]:
    """A run killed while it wrote its stage's log, and the size the log had reached."""
    base = tmp_path_factory.mktemp("killed_writing")
    for attempt in range(3):  # chunks are written over some 0.05 s: the 1 ms poll catches it
        run = base / f"run{attempt}"

        def ready() -> bool:
            log = partial_mcap(run)  # noqa: B023 (the run of this attempt)
            return log is not None and log.stat().st_size > KILL_AT_BYTES

        if kill_when(["simulate", "-o", run.name, "-q"], base, ready):
            log = partial_mcap(run)
            assert log is not None
            return run, log.stat().st_size
    pytest.fail("the run ended every time before its log reached the kill size")


def test_a_run_killed_while_writing_a_log_is_left_saying_running(
    killed_writing: tuple[Path, int],
) -> None:
    run, _ = killed_writing
    assert summary(run)["status"] == "running"
    assert summary(run)["planned_stages"] == ["none"]
    assert not (run / "none").exists()
    log = partial_mcap(run)
    assert log is not None
    with pytest.raises((ReaderError, FileNotFoundError)):  # no bag to rosbags: no metadata
        Reader(log.parent).open()


def test_plot_names_the_killed_stage_and_exits_1_unless_allowed(
    killed_writing: tuple[Path, int], tmp_path: Path
) -> None:
    run = shutil.copytree(killed_writing[0], tmp_path / "run")
    refused = fcctl("plot", run, cwd=tmp_path)
    assert refused.returncode == 1, refused.stderr
    assert "Traceback" not in refused.stderr
    assert "incomplete run: stage none killed, logged up to t = " in refused.stderr
    assert "--allow-incomplete" in refused.stderr
    assert not list(run.glob("*.png"))
    # plot recovered the log on its way (it touches the run first)
    assert f"recovered {run}: stage none killed while its log was written" in refused.stderr
    assert (run / "none.killed" / "metadata.yaml").is_file()
    assert not list(run.glob("*.partial"))

    drawn = fcctl("plot", run, "--allow-incomplete", cwd=tmp_path)
    assert drawn.returncode == 0, drawn.stderr
    assert "note: " in drawn.stderr and "stage none killed, logged up to t = " in drawn.stderr
    png = run / "fig09_x.png"
    assert f"wrote {png}" in drawn.stdout
    description = Image.open(png).text["Description"]
    assert description.startswith("incomplete: stage none killed, logged up to t = ")
    for _, figure in run_figures(read_run(run)):
        notes = [t.get_text() for t in figure.texts if t.get_gid() == "incomplete"]
        assert notes == [description]


def test_recover_writes_a_killed_log_both_readers_open_up_to_near_the_kill(
    killed_writing: tuple[Path, int], complete: Path, tmp_path: Path
) -> None:
    run, size_at_kill = killed_writing
    run = shutil.copytree(run, tmp_path / "run")
    done = fcctl("recover", run, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "stage none killed while its log was written" in done.stdout
    bag = run / "none.killed"
    with Reader(bag) as reader:
        kept = [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]
        assert {c.topic for c in reader.connections} >= {"/fcctl/controller/state", "/tf"}
    with Reader(complete / "none") as reader:
        original = [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]
    # Where the same log, not killed, has its chunks: those wholly within the bytes written
    # at the kill are recovered, up to the last instant every topic had reached.
    with open(complete / "none" / "none.mcap", "rb") as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes  # type: ignore[union-attr]
    whole = [c for c in chunks if c.chunk_start_offset + c.chunk_length <= size_at_kill]
    assert len(whole) >= 2
    cut = whole[-1].message_end_time
    assert kept == [m for m in original if m[1] < cut]  # byte for byte
    with open(bag / "none.killed.mcap", "rb") as stream:
        assert sum(1 for _ in make_reader(stream).iter_messages()) == len(kept)

    entry = summary(run)["stages"]["none"]
    assert summary(run)["status"] == "killed"
    assert entry["status"] == "killed" and entry["log"] == "none.killed"
    assert entry["simulated_time_s"] == kept[-1][1] / 1e9
    again = fcctl("recover", run, cwd=tmp_path)  # nothing left to do
    assert (again.returncode, "nothing to recover" in again.stdout) == (0, True)


def test_a_run_killed_during_a_simulation_names_that_stage_and_those_not_run(
    tmp_path: Path,
) -> None:
    run = tmp_path / "run"
    argv = ["simulate", "-o", "run", "-q", "--stage", "all", "--set", "task.duration=3"]

    def none_recorded() -> bool:
        try:
            return "none" in summary(run)["stages"]
        except (OSError, ValueError, KeyError):
            return False

    for _ in range(3):  # killed in stage 4.2's simulation: after none is recorded, before 4.2
        shutil.rmtree(run, ignore_errors=True)
        if (
            kill_when(argv, tmp_path, none_recorded)
            and partial_mcap(run) is None
            and not (run / "4.2").exists()
        ):
            break
    else:
        pytest.fail("could not kill the run during stage 4.2's simulation")
    refused = fcctl("plot", run, cwd=tmp_path)
    assert refused.returncode == 1, refused.stderr
    assert "stage 4.2 killed, nothing of it logged; stages 4.3, 4.4 not run" in refused.stderr
    assert summary(run)["stages"]["4.2"]["log"] is None
    drawn = fcctl("plot", run, "--allow-incomplete", cwd=tmp_path)
    assert drawn.returncode == 0, drawn.stderr
    logs = read_run(run)
    assert [log.stage for log in logs.stages] == ["none"]
    assert "stage 4.2 killed" in Image.open(run / "fig09_x.png").text["Description"]


def test_a_run_in_progress_is_not_recovered_nor_replaced(complete: Path, tmp_path: Path) -> None:
    run = shutil.copytree(complete, tmp_path / "run")
    (run / "summary.json").write_text(json.dumps({**summary(run), "status": "running"}))
    holder = subprocess.Popen(  # a process writing the run: it holds the directory
        [
            sys.executable,
            "-c",
            "import sys, time\nfrom fcctl.files import holding\n"
            "with holding(sys.argv[1]):\n    print('held', flush=True)\n    time.sleep(60)",
            str(run),
        ],
        env=ENV,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline() == "held\n"
        busy = fcctl("recover", run, cwd=tmp_path)
        assert busy.returncode == 2 and "being written by" in busy.stderr
        plotted = fcctl("plot", run, cwd=tmp_path)
        assert plotted.returncode == 1 and "the run is still in progress" in plotted.stderr
        replaced = fcctl("simulate", "-o", run, "--overwrite", cwd=tmp_path)
        assert replaced.returncode == 2, replaced.stderr
        assert "--out: is being written by another fcctl process" in replaced.stderr
        assert summary(run)["status"] == "running"
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait(timeout=10)
    # Killed: the kernel dropped its hold, and the run is recovered (every stage was done).
    done = fcctl("recover", run, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "summary.json now says complete" in done.stdout
    assert summary(run)["status"] == "complete"
