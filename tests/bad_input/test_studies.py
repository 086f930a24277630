"""Bad-input cases: sweep and compare specs (values, seeds, sizes, references), schedulers.

Each is refused before anything runs (exit 2, located at the spec's line and column or at the
option), and leaves no directory behind. The faults of a running study (a lost scheduler, a
killed worker) need a cluster and a kill: they are in tests/sweeps/test_faults.py and
tests/comparisons/test_faults.py.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.bad_input.harness import Case, params, run_case

#: A one-run sweep of the shipped point-surface experiment, short; cases add or change keys.
SWEEP = """name: s
base: paper/point_surface
overrides: {task.duration: 0.5}
metrics: [peak_normal_force_N]
"""
#: A sweep over one axis, with its values to replace.
AXIS = (
    SWEEP
    + """axes:
  - path: contact.friction.coefficient
    values: VALUES
"""
)
#: A comparison of two variants of the shipped pressing experiment.
COMPARE = """name: c
base: section2/pressing
overrides: {task.duration: 0.5}
variants:
  - name: a
  - name: b
    overrides: {tool.mass: 1.0}
metrics: [peak_normal_force_N]
"""
#: The located error of the spec file at a line, and a path and message after it.
AT = r"^error: s\.yaml:{line}:\d+: {rest}"
#: The rest of a message that is the only line on stderr (nothing printed after it).
ONE_LINE = r"[^\n]*\n\Z"


def _sweep(
    id: str, spec: str, message: str, *argv: str, files: dict[str, str | None] | None = None
) -> Case:
    return Case(
        id=f"sweep-{id}",
        category="studies",
        argv=("sweep", "s.yaml", "--out", "o", *argv),
        files={"s.yaml": spec, **(files or {})},
        exit_code=2,
        message=message,
    )


def _compare(id: str, spec: str, message: str, files: dict[str, str | None] | None = None) -> Case:
    return Case(
        id=f"compare-{id}",
        category="studies",
        argv=("compare", "s.yaml", "--out", "o"),
        files={"s.yaml": spec, **(files or {})},
        exit_code=2,
        message=message,
    )


NOT_FINITE = "NaN and infinity are not values a run can take"

CASES = [
    # values no run can take: NaN and infinity anywhere a study sets a value
    _sweep(
        "axis-nan",
        AXIS.replace("VALUES", "[0.1, .nan]"),
        AT.format(line=7, rest=r"axes\.0\.values\.1: " + NOT_FINITE),
    ),
    _sweep(
        "axis-inf",
        AXIS.replace("VALUES", "[.inf]"),
        AT.format(line=7, rest=r"axes\.0\.values\.0: " + NOT_FINITE),
    ),
    _sweep(
        "axis-minus-inf-in-a-list",
        SWEEP + "axes:\n  - path: tool.tcp_offset\n    values: [[0.0, 0.0, -.inf]]\n",
        AT.format(line=7, rest=r"axes\.0\.values\.0: NaN .* \(it holds -inf\)"),
    ),
    _sweep(
        "override-nan",
        SWEEP.replace("{task.duration: 0.5}", "{task.duration: 0.5, tool.mass: .nan}"),
        AT.format(line=3, rest=r"overrides\.tool\.mass: " + NOT_FINITE),
    ),
    _sweep(
        "range-inf",
        SWEEP
        + "axes:\n  - path: contact.friction.coefficient\n"
        + "    range: {start: 0.1, stop: .inf, num: 3}\n",
        AT.format(line=7, rest=r"axes\.0\.range\.stop: .*finite"),
    ),
    _sweep(
        "random-nan",
        SWEEP
        + "axes:\n  - path: contact.friction.coefficient\n"
        + "    random: {low: .nan, high: 0.3, count: 3, seed: 1}\n",
        AT.format(line=7, rest=r"axes\.0\.random\.low: .*finite"),
    ),
    # sizes: a seed count or a grid that would exhaust memory before anything runs
    _sweep(
        "seeds-huge",
        SWEEP + "seeds: 1000000000\n",
        AT.format(line=5, rest=r"seeds: 1000000000 runs .* more than max_runs \(10000\)"),
    ),
    _sweep(
        "grid-huge",
        SWEEP
        + "axes:\n"
        + "  - {path: contact.friction.coefficient, range: {start: 0.1, stop: 0.2, num: 100000}}\n"
        + "  - {path: tool.mass, range: {start: 0.5, stop: 1.0, num: 100000}}\n",
        AT.format(line=5, rest=r"axes: 10000000000 runs \(10000000000 points"),
    ),
    _sweep(
        "max-runs-exceeded-by-stages",
        SWEEP + "stages: [none, 4.2, 4.3, 4.4]\nmax_runs: 3\n",
        AT.format(line=5, rest=r"stages: 4 runs \(1 point × 1 seed × 4 stages\)"),
    ),
    _sweep(
        "max-runs-above-its-ceiling",
        SWEEP + "max_runs: 100000000\n",
        AT.format(line=5, rest=r"max_runs: .*1000000"),
    ),
    # seeds of the wrong kind
    _sweep("seeds-zero", SWEEP + "seeds: 0\n", AT.format(line=5, rest="seeds")),
    _sweep("seeds-negative", SWEEP + "seeds: [3, -1]\n", AT.format(line=5, rest="seeds")),
    _sweep("seeds-text", SWEEP + "seeds: three\n", AT.format(line=5, rest="seeds")),
    _sweep("seeds-float", SWEEP + "seeds: 2.5\n", AT.format(line=5, rest="seeds")),
    _sweep("seeds-repeated", SWEEP + "seeds: [1, 1]\n", r"seed 1 appears more than once"),
    # axes: empty, of the wrong type, unknown or repeated
    _sweep("axis-values-empty", AXIS.replace("VALUES", "[]"), AT.format(line=7, rest="axes")),
    _sweep(
        "axis-values-not-a-list",
        AXIS.replace("VALUES", "0.3"),
        AT.format(line=7, rest=r"axes\.0\.values"),
    ),
    _sweep(
        "axis-value-repeats",
        AXIS.replace("VALUES", "[0.1, 0.1]"),
        r"value 0\.1 repeats",
    ),
    _sweep(
        "axis-value-of-the-wrong-type",
        AXIS.replace("VALUES", "[0.1, lots]"),
        AT.format(line=7, rest=r"contact\.friction\.coefficient: .*\(from "),
    ),
    _sweep(
        "axis-value-out-of-range",
        AXIS.replace("VALUES", "[0.1, -2.0]"),
        AT.format(line=7, rest=r"contact\.friction\.coefficient: .*\(from "),
    ),
    _sweep(
        "unknown-parameter",
        SWEEP + "axes:\n  - path: contact.friction.coef\n    values: [0.1]\n",
        AT.format(line=6, rest=r"contact\.friction\.coef: unknown key 'coef'"),
    ),
    _sweep(
        "unknown-spec-key",
        SWEEP + "axis:\n  - path: tool.mass\n    values: [1.0]\n",
        AT.format(line=5, rest="axis"),
    ),
    _sweep(
        "unknown-metric",
        SWEEP.replace("peak_normal_force_N", "peak_force"),
        AT.format(line=4, rest=r"metrics\.0: unknown metric 'peak_force'"),
    ),
    _sweep(
        "zip-of-unequal-axes",
        SWEEP
        + "combine: zip\naxes:\n  - {path: tool.mass, values: [1.0, 2.0]}\n"
        + "  - {path: contact.friction.coefficient, values: [0.1]}\n",
        r"zip needs axes of equal length",
    ),
    # the base experiment
    _sweep(
        "base-missing",
        SWEEP.replace("paper/point_surface", "nowhere.yaml"),
        AT.format(line=2, rest=r"base: file not found: .*nowhere\.yaml"),
    ),
    _sweep(
        "base-invalid",
        SWEEP.replace("paper/point_surface", "bad.yaml"),
        r"^error: \S*bad\.yaml:2:\d+: tool\.mass: Input should be greater than 0",
        files={"bad.yaml": "extends: paper/point_surface\ntool: {mass: -1.0}\n"},
    ),
    _sweep(
        "base-is-a-sweep",
        SWEEP.replace("paper/point_surface", "sweeps/drift_vs_friction"),
        r"^error: .*drift_vs_friction\.yaml:\d+:\d+: ",
    ),
    # the Dask scheduler: found out before anything is written, in one line
    _sweep(
        "scheduler-nothing-listening",
        SWEEP,
        r"^error: --scheduler tcp://127\.0\.0\.1:1: nothing is listening there" + ONE_LINE,
        "--scheduler",
        "tcp://127.0.0.1:1",
    ),
    _sweep(
        "scheduler-unresolvable",
        SWEEP,
        r"^error: --scheduler tcp://no-such-host\.invalid:8786: (cannot resolve|resolving) the host"
        + ONE_LINE,
        "--scheduler",
        "tcp://no-such-host.invalid:8786",
    ),
    _sweep(
        "scheduler-malformed",
        SWEEP,
        r"^error: --scheduler garbage://x: unsupported scheme 'garbage'" + ONE_LINE,
        "--scheduler",
        "garbage://x",
    ),
    _sweep(
        "scheduler-port-out-of-range",
        SWEEP,
        r"^error: --scheduler 127\.0\.0\.1:70000: the port must be a number from 1 to 65535"
        + ONE_LINE,
        "--scheduler",
        "127.0.0.1:70000",
    ),
    _sweep(
        "scheduler-and-workers",
        SWEEP,
        r"give either --workers .* or --scheduler",
        "--scheduler",
        "tcp://127.0.0.1:1",
        "--workers",
        "2",
    ),
    _sweep(
        "scheduler-timeout-zero",
        SWEEP,
        r"--scheduler-timeout",
        "--scheduler",
        "tcp://127.0.0.1:1",
        "--scheduler-timeout",
        "0",
    ),
    # the directory holds another study
    _sweep(
        "resume-with-another-spec",
        SWEEP,
        r"o/sweep\.yaml: this directory holds a different sweep \(it differs in",
        files={"o/sweep.yaml": "name: other\nmetrics: [peak_normal_force_N]\n", "o/points": None},
    ),
    Case(
        id="sweep-retry-failed-with-nothing-failed",
        category="studies",
        argv=("sweep", "s.yaml", "--out", "o", "--retry-failed", "--workers", "1"),
        files={"s.yaml": SWEEP},
        exit_code=0,
        message=r"--retry-failed: no run was recorded as failed; nothing to retry",
        stdout=r"ran 1: 1 complete, 0 failed, 0 pending of 1",
        leaves=("o/*", "o/points/*"),
    ),
    # comparisons
    _compare(
        "axis-nan",
        COMPARE + "axis: {path: interface.period, values: [0.005, .nan]}\n",
        AT.format(line=9, rest=r"axis\.values\.1: " + NOT_FINITE),
    ),
    _compare(
        "variant-override-inf",
        COMPARE.replace("tool.mass: 1.0", "tool.mass: .inf"),
        AT.format(line=7, rest=r"variants\.1\.overrides\.tool\.mass: " + NOT_FINITE),
    ),
    _compare(
        "time-series-at-nan",
        COMPARE + "axis: {path: interface.period, values: [0.005]}\n"
        "figures: {time_series_at: .nan}\n",
        AT.format(line=10, rest=r"figures\.time_series_at: " + NOT_FINITE),
    ),
    _compare(
        "more-runs-than-max-runs",
        COMPARE + "axis: {path: interface.period, values: [0.004, 0.005, 0.01]}\nmax_runs: 5\n",
        AT.format(line=9, rest=r"axis\.values: 6 runs \(variants × axis values\)"),
    ),
    _compare(
        "axis-value-out-of-range",
        COMPARE + "axis: {path: interface.period, values: [0.005, -1.0]}\n",
        AT.format(line=9, rest=r"interface\.period: .*\(variant a, interface\.period = -1\.0\)"),
    ),
    _compare(
        "contrast-of-an-unknown-variant",
        COMPARE + "contrasts: [{name: x, a: a, b: z}]\n",
        r"no variant named 'z'",
    ),
    _compare(
        "variant-names-repeat",
        COMPARE.replace("name: b", "name: a"),
        r"variant name 'a' appears more than once",
    ),
    _compare(
        "base-missing",
        COMPARE.replace("section2/pressing", "nowhere.yaml"),
        AT.format(line=2, rest=r"base: file not found"),
    ),
    _compare(
        "resume-with-another-spec",
        COMPARE,
        r"o/compare\.yaml: this directory holds a different comparison \(it differs in the spec",
        files={"o/compare.yaml": "name: other\n"},
    ),
]

#: case id -> why it is not handled yet (a strict xfail).
KNOWN_GAPS: dict[str, str] = {}


@pytest.mark.parametrize("case", params(CASES, KNOWN_GAPS))
def test_case(case: Case, tmp_path: Path) -> None:
    run_case(case, tmp_path)
