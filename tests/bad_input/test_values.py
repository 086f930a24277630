"""Bad-input cases: values out of range or beyond what the machine can hold."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.bad_input.harness import Case, params, run_case
from tests.bad_input.inputs import BASE, COMPARE, SWEEP

#: What a run refused for its memory says, with the estimate.
MEMORY = r"task\.duration: a stage of .* s needs about [\d.e+]+ [KMGT]iB of memory .*beyond the"
MEMORY += " budget"

CASES = [
    Case(
        id="values-huge-duration",
        category="values",
        argv=("validate", "long.yaml"),
        files={"long.yaml": f"{BASE}task:\n  duration: 1.0e9\n"},
        exit_code=2,
        message=rf"long\.yaml:3:13: {MEMORY} of 2 GiB",
    ),
    Case(
        id="values-huge-duration-simulate",
        category="values",
        argv=("simulate", "--set", "task.duration=1e9", "--out", "run"),
        exit_code=2,
        message=rf"--set task\.duration=1e9: {MEMORY}",
    ),
    Case(
        id="values-tiny-plant-step",
        category="values",
        argv=("validate", "--set", "plant.step=1e-300"),
        exit_code=2,
        message=r"plant\.step: must be .*|task\.duration: .*needs about",
    ),
    Case(
        id="values-budget-from-the-environment",
        category="values",
        argv=("validate", "--set", "task.duration=60"),
        env={"FCCTL_MEMORY_BUDGET": "10M"},
        exit_code=2,
        message=rf"{MEMORY} of 10 MiB: shorten the task, or raise FCCTL_MEMORY_BUDGET",
    ),
    Case(
        id="values-budget-raised-in-the-environment",
        category="values",
        argv=("validate", "--set", "task.duration=20000", "-q"),
        env={"FCCTL_MEMORY_BUDGET": "1T"},
        exit_code=0,
        message=r"^$",
    ),
    Case(
        id="values-budget-not-a-size",
        category="values",
        argv=("validate",),
        env={"FCCTL_MEMORY_BUDGET": "lots"},
        exit_code=2,
        message=r"^error: FCCTL_MEMORY_BUDGET: expected a memory size such as 4G, 512M",
    ),
    Case(
        id="values-huge-duration-in-a-sweep",
        category="values",
        argv=("sweep", "sweep.yaml", "--out", "out"),
        files={"sweep.yaml": SWEEP.replace("{task.duration: 0.5}", "{task.duration: 1.0e9}")},
        exit_code=2,
        message=rf"sweep\.yaml:3:\d+: {MEMORY}",
    ),
    Case(
        id="values-huge-duration-in-a-comparison",
        category="values",
        argv=("compare", "compare.yaml", "--out", "out"),
        files={"compare.yaml": COMPARE.replace("{task.duration: 0.5}", "{task.duration: 1.0e9}")},
        exit_code=2,
        message=rf"compare\.yaml:3:\d+: {MEMORY}",
    ),
]

#: case id -> why it is not handled yet (a strict xfail).
KNOWN_GAPS: dict[str, str] = {}


@pytest.mark.parametrize("case", params(CASES, KNOWN_GAPS))
def test_case(case: Case, tmp_path: Path) -> None:
    run_case(case, tmp_path)
