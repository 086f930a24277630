"""Files written whole: the temporaries a hard kill leaves behind are removed, a live
writer's are not; a directory being written is held until its writer ends, however it ends."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

from fcctl.files import held, holding, remove_stale_temporaries, replacing


def _dead_pid() -> int:
    """The pid of a process that has ended (waited for, so not a zombie)."""
    done = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        check=True,
        capture_output=True,
        text=True,
    )
    return int(done.stdout)


def test_a_dead_writers_temporary_is_removed_a_live_ones_is_kept(tmp_path: Path) -> None:
    stale = tmp_path / f".run.json.{_dead_pid()}.tmp"
    live = tmp_path / f".other.json.{os.getpid()}.tmp"
    record = tmp_path / "run.json"
    for path in (stale, live, record):
        path.write_text("{}")
    assert remove_stale_temporaries(tmp_path) == [stale]
    assert not stale.exists() and live.exists() and record.exists()


def test_the_temporary_name_is_the_one_replacing_writes(tmp_path: Path) -> None:
    target = tmp_path / "run.json"
    with replacing(target) as tmp:
        tmp.write_text("{}")
        seen = tmp.name
    assert seen == f".run.json.{os.getpid()}.tmp"
    assert target.read_text() == "{}"


# -- a directory held by the process writing it ------------------------------------------------


def _holder(directory: Path) -> subprocess.Popen[str]:
    """Another process holding `directory`, until killed."""
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time\nfrom fcctl.files import holding\n"
            "with holding(sys.argv[1]):\n    print('held', flush=True)\n    time.sleep(60)",
            str(directory),
        ],
        env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])},
        stdout=subprocess.PIPE,
        text=True,
    )
    assert holder.stdout is not None and holder.stdout.readline() == "held\n"
    return holder


def test_a_held_directory_is_free_again_when_its_holder_is_killed(tmp_path: Path) -> None:
    assert not held(tmp_path)
    holder = _holder(tmp_path)
    try:
        assert held(tmp_path)
    finally:
        holder.send_signal(signal.SIGKILL)  # no chance to clean up: the kernel does
        holder.wait(timeout=10)
    assert not held(tmp_path)
    assert list(tmp_path.iterdir()) == []  # the hold leaves no file


def test_holding_ends_with_the_block(tmp_path: Path) -> None:
    with holding(tmp_path):
        pass
    assert not held(tmp_path)
    assert not held(tmp_path / "missing")
