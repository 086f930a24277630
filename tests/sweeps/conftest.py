"""Sweep specs written into a temporary directory, on the shipped point-surface experiment."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from tests.conftest import CONFIGS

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
