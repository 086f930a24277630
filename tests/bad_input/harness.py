"""The bad-input matrix: each case is one fcctl command run as a user would run it.

A case names the command line, the files it starts from, and what a careful user expects: the
exit code, a message on stderr, no traceback anywhere, and no file left behind that the case
does not expect (a half-written run directory, a stray temporary). Every case runs in a fresh
directory, in a real `python -m fcctl` process, so that what is checked is what a shell sees.

`CATEGORIES` are the rows of the table in docs/reliability.md; `python -m tests.bad_input.table`
prints that table from the cases.
"""

from __future__ import annotations

import fnmatch
import os
import re
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

#: category -> what its cases try (the rows of docs/reliability.md).
CATEGORIES: dict[str, str] = {
    "yaml": "YAML that does not parse, is empty, or is hostile (aliases, size, control characters)",
    "types": "wrong types: booleans as numbers, strings, lists, null, NaN and inf",
    "values": "out-of-range and inconsistent values (negative, zero, huge, pulling away)",
    "references": "files a config names: extends, robot.urdf, sensor.design, a study's base",
    "paths": "--out and run names: files, unwritable places, names that leave runs/",
    "runs": "runs that diverge, exhaust memory or cannot write; outcomes that did not happen",
    "studies": "sweep and compare specs: values, seeds, schedulers, infrastructure loss",
    "logs": "runs that are incomplete or killed: plot, recovery",
    "cli": "command-line options: unknown, conflicting, out of range",
}

#: Placeholder in argv and file texts for the case's directory.
TMP = "{tmp}"


@dataclass(frozen=True)
class Case:
    """One row of the matrix.

    `files` are written into the case's directory before the command runs (a value of None
    makes a directory); `setup`, if given, runs after them with that directory. `leaves` are
    glob patterns (relative to the directory) of what the command may leave behind; anything
    else it creates is a stray file and fails the case. `message` is a regular expression
    searched in stderr.
    """

    id: str
    category: str
    argv: tuple[str, ...]
    exit_code: int
    message: str
    files: dict[str, str | None] = field(default_factory=dict)
    leaves: tuple[str, ...] = ()
    setup: Callable[[Path], None] | None = None
    stdout: str | None = None
    timeout: float = 120.0
    env: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.category not in CATEGORIES:
            raise ValueError(f"{self.id}: unknown category {self.category!r}")


@dataclass
class Outcome:
    returncode: int
    stdout: str
    stderr: str
    created: list[str]


def _tree(directory: Path) -> set[str]:
    return {
        str(path.relative_to(directory))
        for path in directory.rglob("*")
        if not path.is_dir() or not any(path.iterdir())
    }


def run_case(case: Case, directory: Path) -> Outcome:
    """Run the case in `directory` and check it; the outcome for further checks."""
    for name, text in case.files.items():
        path = directory / name
        if text is None:
            path.mkdir(parents=True, exist_ok=True)
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text.replace(TMP, str(directory)))
    if case.setup is not None:
        case.setup(directory)
    before = _tree(directory)
    env = {**os.environ, "PYTHONPATH": str(REPO), "COLUMNS": "200", **case.env}
    env.pop("FORCE_COLOR", None)
    argv = [arg.replace(TMP, str(directory)) for arg in case.argv]
    done = subprocess.run(
        [sys.executable, "-m", "fcctl", *argv],
        cwd=directory,
        env=env,
        capture_output=True,
        text=True,
        timeout=case.timeout,
        stdin=subprocess.DEVNULL,
    )
    created = sorted(_tree(directory) - before)
    outcome = Outcome(done.returncode, done.stdout, done.stderr, created)
    shown = f"$ fcctl {' '.join(argv)}\n--- stdout\n{done.stdout}\n--- stderr\n{done.stderr}"
    assert "Traceback" not in done.stderr + done.stdout, f"a traceback\n{shown}"
    assert done.returncode == case.exit_code, f"exit {done.returncode}\n{shown}"
    assert re.search(case.message, done.stderr), f"no /{case.message}/ on stderr\n{shown}"
    if case.stdout is not None:
        assert re.search(case.stdout, done.stdout), f"no /{case.stdout}/ on stdout\n{shown}"
    stray = [
        name
        for name in created
        if not any(fnmatch.fnmatch(name, pattern) for pattern in case.leaves)
    ]
    assert not stray, f"stray files {stray}\n{shown}"
    return outcome


def params(cases: list[Case], known_gaps: dict[str, str] | None = None) -> list:
    """The cases as pytest parameters; a known gap (id -> why) is a strict xfail."""
    import pytest

    gaps = known_gaps or {}
    return [
        pytest.param(
            case,
            id=case.id,
            marks=[pytest.mark.xfail(reason=gaps[case.id], strict=True)] if case.id in gaps else [],
        )
        for case in cases
    ]
