"""Bad-input cases: YAML that does not parse, is empty, or is hostile."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.bad_input.harness import Case, params, run_case
from tests.bad_input.inputs import BASE, COMPARE, SWEEP, laughs

#: What a refused expansion says (an alias that makes the document too large).
EXPANDS = r"alias \*l\d expands the document to more than \d+ values"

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
    Case(
        id="yaml-billion-laughs-unknown-key",
        category="yaml",
        argv=("validate", "laughs.yaml"),
        files={"laughs.yaml": f"{BASE}lol: {laughs()}\n"},
        exit_code=2,
        message=rf"laughs\.yaml:6:\d+: {EXPANDS}",  # at the alias that goes beyond
        timeout=20,
    ),
    Case(
        id="yaml-billion-laughs-in-a-list-field",
        category="yaml",
        argv=("validate", "laughs.yaml"),
        files={"laughs.yaml": f"{BASE}interface:\n  packets:\n    lost: {laughs(indent='    ')}\n"},
        exit_code=2,
        message=rf"laughs\.yaml:\d+:\d+: {EXPANDS}",
        timeout=20,
    ),
    Case(
        id="yaml-billion-laughs-under-a-section",
        category="yaml",
        argv=("validate", "laughs.yaml"),
        files={"laughs.yaml": f"{BASE}task:\n  note: {laughs(indent='  ')}\n"},
        exit_code=2,
        message=rf"laughs\.yaml:\d+:\d+: {EXPANDS}",
        timeout=20,
    ),
    Case(
        id="yaml-billion-laughs-in-the-base-it-extends",
        category="yaml",
        argv=("validate", "derived.yaml"),
        files={
            "derived.yaml": "extends: base.yaml\nname: derived\n",
            "base.yaml": f"{BASE}lol: {laughs()}\n",
        },
        exit_code=2,
        message=rf"base\.yaml:\d+:\d+: {EXPANDS}",
        timeout=20,
    ),
    Case(
        id="yaml-billion-laughs-in-a-set-value",
        category="yaml",
        argv=("validate", "--set", f"task.moves={laughs().replace(chr(10), ' ')}"),
        exit_code=2,
        message=rf"--set task\.moves=.*: task\.moves: {EXPANDS}",
        timeout=20,
    ),
    Case(
        id="yaml-billion-laughs-simulate",
        category="yaml",
        argv=("simulate", "laughs.yaml", "--out", "run"),
        files={"laughs.yaml": f"{BASE}lol: {laughs()}\n"},
        exit_code=2,
        message=rf"laughs\.yaml:\d+:\d+: {EXPANDS}",
        timeout=20,
    ),
    Case(
        id="yaml-billion-laughs-sweep-values",
        category="yaml",
        argv=("sweep", "sweep.yaml", "--out", "out"),
        files={"sweep.yaml": SWEEP.replace("[0.1, 0.2]", laughs(item="0.1", indent="    "))},
        exit_code=2,
        message=rf"sweep\.yaml:\d+:\d+: {EXPANDS}",
        timeout=20,
    ),
    Case(
        id="yaml-billion-laughs-compare-variants",
        category="yaml",
        argv=("compare", "compare.yaml", "--out", "out"),
        files={"compare.yaml": f"{COMPARE}note: {laughs()}\n"},
        exit_code=2,
        message=rf"compare\.yaml:\d+:\d+: {EXPANDS}",
        timeout=20,
    ),
    Case(
        id="yaml-billion-laughs-design-sensor",
        category="yaml",
        argv=("design-sensor", "spec.yaml", "--out", "out"),
        files={"spec.yaml": f"extends: sensors/large_scale_2x3\nnote: {laughs()}\n"},
        exit_code=2,
        message=rf"spec\.yaml:\d+:\d+: {EXPANDS}",
        timeout=20,
    ),
    Case(
        id="yaml-recursive-alias",
        category="yaml",
        argv=("validate", "loop.yaml"),
        files={"loop.yaml": f"{BASE}task:\n  moves: &m [*m]\n"},
        exit_code=2,
        message=r"loop\.yaml:3:\d+: alias \*m stands inside the value it names",
    ),
    Case(
        id="yaml-nested-too-deep",
        category="yaml",
        argv=("validate", "deep.yaml"),
        files={"deep.yaml": f"{BASE}robot:\n  ik_seed: {'[' * 500}1{']' * 500}\n"},
        exit_code=2,
        message=r"deep\.yaml:3:\d+: lists and mappings nested deeper than 50 levels",
    ),
    Case(
        id="yaml-file-too-large",
        category="yaml",
        argv=("validate", "big.yaml"),
        files={"big.yaml": BASE + ("# padding\n" * 120_000)},
        exit_code=2,
        message=r"big\.yaml: larger than 1 MiB, the size limit of a config file",
    ),
    Case(
        id="yaml-many-values-within-the-size",
        category="yaml",
        argv=("validate", "many.yaml"),
        files={"many.yaml": f"{BASE}interface:\n  packets:\n    lost: [{'1,' * 60_000}1]\n"},
        exit_code=2,
        message=r"many\.yaml:4:\d+: the document holds more than 50000 values by here",
        timeout=60,
    ),
    Case(
        id="yaml-endless-device",
        category="yaml",
        argv=("validate", "/dev/zero"),
        exit_code=2,
        message=r"/dev/zero: larger than 1 MiB",
    ),
    Case(
        id="yaml-empty-file",
        category="yaml",
        argv=("validate", "empty.yaml"),
        files={"empty.yaml": ""},
        exit_code=2,
        message=r"^error: empty\.yaml:1:1: the file is empty; expected a mapping of keys to values",
    ),
    Case(
        id="yaml-comments-only-simulate",
        category="yaml",
        argv=("simulate", "comments.yaml", "--out", "run"),
        files={"comments.yaml": "# nothing here yet\n\n# still nothing\n"},
        exit_code=2,
        message=r"^error: comments\.yaml:1:1: the file is empty \(only comments\)",
    ),
    Case(
        id="yaml-empty-sweep",
        category="yaml",
        argv=("sweep", "sweep.yaml", "--out", "out"),
        files={"sweep.yaml": "# a sweep to write\n"},
        exit_code=2,
        message=r"^error: sweep\.yaml:1:1: the file is empty",
    ),
    Case(
        id="yaml-empty-compare",
        category="yaml",
        argv=("compare", "compare.yaml", "--out", "out"),
        files={"compare.yaml": "\n\n"},
        exit_code=2,
        message=r"^error: compare\.yaml:1:1: the file is empty",
    ),
    Case(
        id="yaml-empty-design-sensor",
        category="yaml",
        argv=("design-sensor", "spec.yaml", "--out", "out"),
        files={"spec.yaml": ""},
        exit_code=2,
        message=r"^error: spec\.yaml:1:1: the file is empty",
    ),
    Case(
        id="yaml-empty-base-it-extends",
        category="yaml",
        argv=("validate", "derived.yaml"),
        files={"derived.yaml": "extends: base.yaml\n", "base.yaml": "# empty\n"},
        exit_code=2,
        message=r"base\.yaml:1:1: the file is empty",
    ),
    Case(
        id="yaml-explicit-null-document",
        category="yaml",
        argv=("validate", "null.yaml"),
        files={"null.yaml": "# a config\n~\n"},
        exit_code=2,
        message=r"null\.yaml:1:1: the document is null",
    ),
    Case(
        id="yaml-top-level-list",
        category="yaml",
        argv=("validate", "list.yaml"),
        files={"list.yaml": "# a list\n- extends: paper/point_surface\n"},
        exit_code=2,
        message=r"list\.yaml:2:1: the document is a list; expected a mapping",
    ),
    Case(
        id="yaml-top-level-scalar",
        category="yaml",
        argv=("validate", "scalar.yaml"),
        files={"scalar.yaml": "paper/point_surface\n"},
        exit_code=2,
        message=r"scalar\.yaml:1:1: the document is a single value \('paper/point_surface'\)",
    ),
    Case(
        id="yaml-two-documents",
        category="yaml",
        argv=("validate", "two.yaml"),
        files={"two.yaml": f"{BASE}---\nname: second\n"},
        exit_code=2,
        message=r"two\.yaml:2:1: YAML syntax: a second document starts here",
    ),
    Case(
        id="yaml-nul-byte-in-the-text",
        category="yaml",
        argv=("validate", "nul.yaml"),
        files={"nul.yaml": f"{BASE}name: a\x00b\n"},
        exit_code=2,
        message=r"nul\.yaml:2:8: YAML text cannot hold the control character U\+0000",
    ),
    Case(
        id="yaml-not-utf8",
        category="yaml",
        argv=("validate", "latin1.yaml"),
        setup=lambda d: (d / "latin1.yaml").write_bytes(b"%sname: caf\xe9\n" % BASE.encode()),
        exit_code=2,
        message=r"latin1\.yaml:2:10: not UTF-8 text \(byte 0xe9\)",
    ),
]

#: case id -> why it is not handled yet (a strict xfail).
KNOWN_GAPS: dict[str, str] = {}


@pytest.mark.parametrize("case", params(CASES, KNOWN_GAPS))
def test_case(case: Case, tmp_path: Path) -> None:
    run_case(case, tmp_path)
