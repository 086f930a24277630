"""Bad-input cases: YAML that does not parse, is empty, or is hostile."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.bad_input.harness import Case, params, run_case

CASES = [
    Case(
        id="yaml-syntax-error",
        category="yaml",
        argv=("validate", "bad.yaml"),
        files={"bad.yaml": "extends: paper/point_surface\ntool: {mass: 3\n"},
        exit_code=2,
        message=r"bad\.yaml:\d+:\d+",
    ),
    Case(
        id="yaml-tab-indent",
        category="yaml",
        argv=("validate", "bad.yaml"),
        files={"bad.yaml": "extends: paper/point_surface\ntool:\n\tmass: 3\n"},
        exit_code=2,
        message=r"bad\.yaml:3:\d+",
    ),
]

#: case id -> why it is not handled yet (a strict xfail).
KNOWN_GAPS: dict[str, str] = {}


@pytest.mark.parametrize("case", params(CASES, KNOWN_GAPS))
def test_case(case: Case, tmp_path: Path) -> None:
    run_case(case, tmp_path)
