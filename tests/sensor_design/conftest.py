"""The shipped §5 design spec, and variants of it written to a temporary file."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from tests.conftest import CONFIGS

SHIPPED_SPEC = CONFIGS / "sensors" / "large_scale_2x3.yaml"

Variant = Callable[..., tuple[Path, str]]


@pytest.fixture
def spec_variant(tmp_path: Path) -> Variant:
    """Write the shipped spec with `old → new` replacements; returns (path, text)."""

    def write(*replacements: tuple[str, str]) -> tuple[Path, str]:
        text = SHIPPED_SPEC.read_text(encoding="utf-8")
        for old, new in replacements:
            assert text.count(old) == 1, old
            text = text.replace(old, new)
        path = tmp_path / "spec.yaml"
        path.write_text(text, encoding="utf-8")
        return path, text

    return write


def line_of(text: str, fragment: str) -> int:
    """1-based line number of the line that contains `fragment`."""
    return next(i for i, line in enumerate(text.splitlines(), 1) if fragment in line)
