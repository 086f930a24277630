"""Bad-input cases: wrong types, booleans and text where a number is expected, NaN and inf."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.bad_input.harness import Case, params, run_case
from tests.bad_input.inputs import BASE, SWEEP

BOOLEAN = r"Input should be a valid number, not a boolean \(got True\)"

CASES = [
    Case(
        id="types-boolean-mass",
        category="types",
        argv=("validate", "bool.yaml"),
        files={"bool.yaml": f"{BASE}tool:\n  mass: true\n"},
        exit_code=2,
        message=rf"bool\.yaml:3:9: tool\.mass: {BOOLEAN}",
    ),
    Case(
        id="types-boolean-mass-set",
        category="types",
        argv=("validate", "--set", "tool.mass=true"),
        exit_code=2,
        message=rf"--set tool\.mass=true: tool\.mass: {BOOLEAN}",
    ),
    Case(
        id="types-boolean-duration-simulate",
        category="types",
        argv=("simulate", "--set", "task.duration=yes", "--out", "run"),
        exit_code=2,
        message=r"--set task\.duration=yes: task\.duration: Input should be a valid number, not "
        r"text",
    ),
    Case(
        id="types-boolean-in-a-vector",
        category="types",
        argv=("validate", "vector.yaml"),
        files={"vector.yaml": f"{BASE}tool:\n  center_of_mass: [0.0, false, 0.1]\n"},
        exit_code=2,
        message=r"vector\.yaml:3:25: tool\.center_of_mass\.1: Input should be a valid number, "
        r"not a boolean",
    ),
    Case(
        id="types-boolean-seed",
        category="types",
        argv=("validate", "seed.yaml"),
        files={"seed.yaml": f"{BASE}seed: true\n"},
        exit_code=2,
        message=r"seed\.yaml:2:7: seed: Input should be a valid integer, not a boolean",
    ),
    Case(
        id="types-boolean-count-design-sensor",
        category="types",
        argv=("design-sensor", "spec.yaml", "--out", "out"),
        files={"spec.yaml": "extends: sensors/large_scale_2x3\nmeasurement_units: {count: true}\n"},
        exit_code=2,
        message=r"spec\.yaml:2:28: measurement_units\.count: Input should be a valid integer, "
        r"not a boolean",
    ),
    Case(
        id="types-boolean-in-a-named-sensor-design",
        category="types",
        argv=("validate", "exp.yaml"),
        files={
            "exp.yaml": f"{BASE}sensor:\n  stiffness_diagonal: null\n  design: spec.yaml\n",
            "spec.yaml": "extends: sensors/large_scale_2x3\nmeasurement_units: {count: true}\n",
        },
        exit_code=2,
        message=r"spec\.yaml:2:28: measurement_units\.count: Input should be a valid integer",
    ),
    Case(
        id="types-quoted-number",
        category="types",
        argv=("validate", "quoted.yaml"),
        files={"quoted.yaml": f'{BASE}tool:\n  mass: "60"\n'},
        exit_code=2,
        message=r"quoted\.yaml:3:9: tool\.mass: Input should be a valid number, not text: "
        r"write it without quotes",
    ),
    Case(
        id="types-text-for-a-count-set",
        category="types",
        argv=("validate", "--set", "interface.latency_cycles='2'"),
        exit_code=2,
        message=r"interface\.latency_cycles: Input should be a valid integer, not text: write "
        r"it without quotes",
    ),
    Case(
        id="types-nan-mass",
        category="types",
        argv=("validate", "nan.yaml"),
        files={"nan.yaml": f"{BASE}tool:\n  mass: .nan\n"},
        exit_code=2,
        message=r"nan\.yaml:3:9: tool\.mass: Input should be .*\(got nan\)",
    ),
    Case(
        id="types-inf-step-set",
        category="types",
        argv=("validate", "--set", "plant.step=.inf"),
        exit_code=2,
        message=r"--set plant\.step=\.inf: plant\.step: Input should be a finite number",
    ),
    Case(
        id="types-list-for-a-number",
        category="types",
        argv=("validate", "list.yaml"),
        files={"list.yaml": f"{BASE}tool:\n  mass: [60.0]\n"},
        exit_code=2,
        message=r"list\.yaml:3:\d+: tool\.mass: Input should be a valid number",
    ),
    Case(
        id="types-boolean-override-in-a-sweep-spec",
        category="types",
        argv=("sweep", "sweep.yaml", "--out", "out"),
        files={"sweep.yaml": SWEEP.replace("{task.duration: 0.5}", "{tool.mass: true}")},
        exit_code=2,
        message=r"sweep\.yaml:3:\d+: tool\.mass: Input should be a valid number, not a boolean",
    ),
    Case(
        id="types-boolean-set-on-a-sweep",
        category="types",
        argv=("sweep", "sweep.yaml", "--out", "out", "--set", "sensor.latency=true"),
        files={"sweep.yaml": SWEEP},
        exit_code=2,
        message=r"sensor\.latency: Input should be a valid number, not a boolean",
    ),
]

#: case id -> why it is not handled yet (a strict xfail).
KNOWN_GAPS: dict[str, str] = {}


@pytest.mark.parametrize("case", params(CASES, KNOWN_GAPS))
def test_case(case: Case, tmp_path: Path) -> None:
    run_case(case, tmp_path)
