"""Sweep specs written into a temporary directory, on the shipped point-surface experiment."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from tests.conftest import CONFIGS

REPO = Path(__file__).resolve().parents[2]

#: Short runs: contact starts at about 0.5 s, so 1 s gives a peak force and a final pose.
SHORT = "task.duration: 1.0"
METRICS = "[peak_normal_force_N, desired_x_mm_end]"


@pytest.fixture
def write_spec(tmp_path: Path) -> Callable[[str], Path]:
    """Write a spec (YAML text, `BASE` replaced by the shipped experiment) and return its path."""

    def write(text: str, name: str = "spec.yaml") -> Path:
        path = tmp_path / name
        base = CONFIGS / "paper" / "point_surface.yaml"
        path.write_text(text.replace("BASE", str(base)), encoding="utf-8")
        return path

    return write


def sweep_process(*args: str, cwd: Path) -> subprocess.Popen[str]:
    """`fcctl sweep ARGS` as a process of this checkout, its output captured."""
    return subprocess.Popen(
        [sys.executable, "-m", "fcctl", "sweep", *args],
        cwd=cwd,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        text=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        stdin=subprocess.DEVNULL,
    )


def wait_for_records(points: Path, count: int, process: subprocess.Popen[str]) -> None:
    """Until `count` runs are recorded under `points` (at most 120 s, or the process ends)."""
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and process.poll() is None:
        if points.is_dir() and len(list(points.glob("*.json"))) >= count:
            return
        time.sleep(0.005)
    raise AssertionError(f"fewer than {count} runs were recorded: {process.communicate()}")
