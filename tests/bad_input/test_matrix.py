"""The matrix itself: enough cases, every category tried, unique ids."""

from __future__ import annotations

from collections import Counter

from tests.bad_input.harness import CATEGORIES, REPO
from tests.bad_input.table import all_cases, table


def test_case_ids_are_unique() -> None:
    cases, _ = all_cases()
    repeated = [name for name, count in Counter(c.id for c in cases).items() if count > 1]
    assert not repeated


def test_known_gaps_name_cases() -> None:
    cases, gaps = all_cases()
    assert set(gaps) <= {case.id for case in cases}


def test_the_matrix_tries_at_least_100_cases_in_every_category() -> None:
    cases, _ = all_cases()
    assert len(cases) >= 100
    tried = Counter(case.category for case in cases)
    assert {name for name in CATEGORIES if tried[name] < 5} == set()


def test_every_command_that_reads_or_writes_user_files_is_tried() -> None:
    cases, _ = all_cases()
    commands = {case.argv[0] for case in cases if case.argv}
    assert {
        "validate",
        "simulate",
        "design-sensor",
        "sweep",
        "compare",
        "plot",
        "recover",
        "init",
    } <= commands


def test_docs_reliability_shows_the_table_of_these_cases() -> None:
    text = (REPO / "docs" / "reliability.md").read_text(encoding="utf-8")
    assert table() in text, "regenerate with `python -m tests.bad_input.table`"
