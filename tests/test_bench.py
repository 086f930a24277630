"""`fcctl bench`: the structure of its report, the start-up section included (not its timings:
those are the benchmark's figures, never test assertions)."""

from __future__ import annotations

import re

import pytest

from fcctl.bench import (
    HELP_LIMIT_S,
    SIMULATE_LIMIT_RATIO,
    VALIDATE_LIMIT_S,
    BenchResult,
    StartupTime,
    run_benchmarks,
)

#: The lines before the start-up section, in order (kept as they were).
HEADS = (
    "12 s point-surface experiment, median of 1 runs:",
    "  simulation ",
    "  log writing ",
    "  total per run ",
    "  controller cycle ",
    "same-process baselines:",
    "  python engine ",
    "  bare Pinocchio loop ",
)
STARTUP_LINE = re.compile(
    r"  (fcctl [a-z-]+)\s+(\d+\.\d{3}) s   limit\s+(\d+\.\d{3}) s   (met|NOT met)(.*)$"
)


@pytest.fixture(scope="module")
def result() -> BenchResult:
    """One run of each part and one start-up of each command (~5 s)."""
    return run_benchmarks(1, startup_runs=1)


def test_the_report_keeps_its_lines_and_ends_with_the_start_up_section(result) -> None:
    lines = result.lines()
    for line, head in zip(lines, HEADS, strict=False):
        assert line.startswith(head)
    section = lines[len(HEADS) :]
    assert re.fullmatch(
        r"start-up, whole processes \(\S+ -m fcctl \.\.\., median of 1 each\):", section[0]
    )
    commands = [STARTUP_LINE.match(line) for line in section[1:4]]
    assert all(commands), section
    assert [m.group(1) for m in commands if m] == [
        "fcctl --help",
        "fcctl validate",
        "fcctl simulate",
    ]
    assert not any("--help" in line for line in lines[: len(HEADS)])  # folded into the section
    assert len(section) in (4, 5)  # a note on the bytecode cache, when there is one


def test_each_start_up_has_its_limit_and_the_verdict_follows_from_them(result) -> None:
    help_, validate, simulate = result.startup
    assert (help_.limit_s, validate.limit_s) == (HELP_LIMIT_S, VALIDATE_LIMIT_S)
    assert simulate.limit_s == pytest.approx(SIMULATE_LIMIT_RATIO * result.total_s)
    for entry, line in zip(result.startup, result.lines()[len(HEADS) + 1 :], strict=False):
        match = STARTUP_LINE.match(line)
        assert match is not None
        median, limit = float(match.group(2)), float(match.group(3))
        assert (median, limit) == (round(entry.median_s, 3), round(entry.limit_s, 3))
        assert match.group(4) == ("met" if entry.median_s <= entry.limit_s else "NOT met")
        assert entry.runs == 1 and entry.median_s > 0.0
    simulate_line = result.lines()[len(HEADS) + 3]
    ratio = re.search(r"\((\d+\.\d\d) × the total per run; limit 1\.30 ×\)$", simulate_line)
    assert ratio is not None
    assert float(ratio.group(1)) == round(simulate.median_s / result.total_s, 2)


def test_a_start_up_is_met_at_its_limit_and_not_above() -> None:
    assert StartupTime("fcctl --help", 0.2, 0.2, 7).met
    assert not StartupTime("fcctl --help", 0.2001, 0.2, 7).met
    assert StartupTime("fcctl --help", 0.2001, 0.2, 7).line().endswith("NOT met")
