"""Shared fixtures: the shipped configs."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
CONFIGS = REPO / "configs"


@pytest.fixture
def point_surface_path() -> Path:
    return CONFIGS / "paper" / "point_surface.yaml"
