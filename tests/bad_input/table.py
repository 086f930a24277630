"""Print the category / tried / handled table of docs/reliability.md from the matrix's cases.

    python -m tests.bad_input.table

"tried" counts the cases of a category; "handled" the ones that are not marked as a known gap
(`KNOWN_GAPS` of a case module: id -> why). A known gap runs as a strict xfail, so that it
shows up in the table until it is fixed, and fails the suite once it is.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections import Counter

import tests.bad_input as package
from tests.bad_input.harness import CATEGORIES, Case


def all_cases() -> tuple[list[Case], dict[str, str]]:
    cases: list[Case] = []
    gaps: dict[str, str] = {}
    for info in pkgutil.iter_modules(package.__path__):
        if not info.name.startswith("test_"):
            continue
        module = importlib.import_module(f"tests.bad_input.{info.name}")
        cases.extend(getattr(module, "CASES", []))
        gaps.update(getattr(module, "KNOWN_GAPS", {}))
    return cases, gaps


def table() -> str:
    cases, gaps = all_cases()
    tried = Counter(case.category for case in cases)
    handled = Counter(case.category for case in cases if case.id not in gaps)
    lines = ["| category | what is tried | tried | handled |", "|---|---|---:|---:|"]
    for name, what in CATEGORIES.items():
        lines.append(f"| {name} | {what} | {tried[name]} | {handled[name]} |")
    lines.append(f"| **all** | | **{sum(tried.values())}** | **{sum(handled.values())}** |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(table())
