"""Files written whole: the temporaries a hard kill leaves behind are removed, a live
writer's are not."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from fcctl.files import remove_stale_temporaries, replacing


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
