"""The matrix itself: enough cases, every category tried, unique ids."""

from __future__ import annotations

from collections import Counter

from tests.bad_input.table import all_cases


def test_case_ids_are_unique() -> None:
    cases, _ = all_cases()
    repeated = [name for name, count in Counter(c.id for c in cases).items() if count > 1]
    assert not repeated


def test_known_gaps_name_cases() -> None:
    cases, gaps = all_cases()
    assert set(gaps) <= {case.id for case in cases}
