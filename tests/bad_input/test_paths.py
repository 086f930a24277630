"""Bad-input cases: output directories and run names that cannot be written where they point.

Every command that writes a directory checks it before any work (`fcctl.directories.
check_output`): a file, a place inside a file, a read-only or unwritable place, a name longer
than a file system allows, a non-empty directory without --overwrite. Paths under /proc and
/sys stand for places that cannot be written even by root (these tests may run as root,
whom permission bits do not stop). An experiment's name names its run directory and figures:
it must stay one file name inside runs/.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.bad_input.harness import REPO, Case, params, run_case

#: A short single-stage simulation, should a case get as far as running one.
SHORT = ("--set", "task.duration=0.5")
SWEEP = "sweeps/drift_vs_friction"
COMPARE = "comparisons/interface_period"
SENSOR = "sensors/large_scale_2x3"
#: A place no file can be created in, even by root.
PROC = "/proc/self/fcctl-out"
SYS = "/sys/fcctl-out"
LONG = "n" * 300
#: A run of several seconds of work, should it start.
LONG_RUN = ("--set", "task.duration=120", "--stage", "all")


#: Names that are not one file name inside runs/: (case, YAML value, what is wrong); simulate
#: refuses them at validation, located at the `name` line, before anything is written.
BAD_NAMES = (
    ("leaves-runs", "../../x", "holds a path separator"),
    ("absolute", "/tmp/fcctl-x", "holds a path separator"),
    ("with-a-slash", "a/b", "holds a path separator"),
    ("with-a-backslash", "'a\\b'", "holds a path separator"),
    ("dot-dot", "'..'", r"'\.\.' is not a file name"),
    ("empty", "''", "is empty"),
    ("too-long", "n" * 230, "is 230 bytes long; at most 200 are allowed"),
)
#: Names that are no file name anywhere, refused as every file name a config gives is.
BAD_FILE_NAMES = (
    ("beyond-the-file-system", LONG, "a file name longer than 255 bytes: no file system takes it"),
    ("control-character", '"run\\x07bell"', r"cannot hold control characters \(\\x07\)"),
)


def _name_case(case: str, name_yaml: str, problem: str, *, run_name: bool = True) -> Case:
    prefix = "names the run directory and its figures, but " if run_name else ""
    return Case(
        id=f"paths-name-{case}",
        category="paths",
        argv=("simulate", "exp.yaml", *SHORT),
        files={"exp.yaml": f"extends: paper/point_surface\nname: {name_yaml}\n"},
        exit_code=2,
        message=rf"^error: exp\.yaml:2:7: name: {prefix}{problem}",
    )


#: Every command that writes a directory: its arguments before the directory, and the
#: option the messages name it by.
WRITERS = {
    "simulate": (("simulate", *SHORT, "-o"), "--out"),
    "sweep": (("sweep", SWEEP, "-o"), "--out"),
    "compare": (("compare", COMPARE, "-o"), "--out"),
    "design-sensor": (("design-sensor", SENSOR, "-o"), "--out"),
    "init": (("init", "paper/point_surface"), "DIR"),
}


def _writer_cases(command: str) -> list[Case]:
    """A file, a place inside a file, a place no file can be created in: the same one-line
    refusal from every command that writes."""
    argv, option = WRITERS[command]
    taken = {"taken": "a file\n"}
    return [
        Case(
            id=f"paths-{command}-out-is-a-file",
            category="paths",
            argv=(*argv, "taken"),
            files=taken,
            exit_code=2,
            message=rf"^error: taken: {option}: exists and is not a directory\n\Z",
        ),
        Case(
            id=f"paths-{command}-out-inside-a-file",
            category="paths",
            argv=(*argv, "taken/out"),
            files=taken,
            exit_code=2,
            message=rf"^error: taken/out: {option}: lies inside taken, which is not a "
            r"directory\n\Z",
        ),
        Case(
            id=f"paths-{command}-out-in-proc",
            category="paths",
            argv=(*argv, PROC),
            exit_code=2,
            message=rf"^error: {PROC}: {option}: cannot be written: .*/proc/self.*\n\Z",
        ),
    ]


CASES = [
    *(case for command in WRITERS for case in _writer_cases(command)),
    # -- simulate --out
    Case(
        id="paths-simulate-out-deep-inside-a-file",
        category="paths",
        argv=("simulate", "-o", "taken/a/b/c", *SHORT),
        files={"taken": "a file\n"},
        exit_code=2,
        message=r"--out: lies inside taken, which is not a directory",
    ),
    Case(
        id="paths-simulate-out-in-sys",
        category="paths",
        argv=("simulate", "-o", f"{SYS}/run", *SHORT),
        exit_code=2,
        message=r"--out: (is on a read-only file system|cannot be written)",
    ),
    Case(
        id="paths-simulate-out-not-empty",
        category="paths",
        argv=("simulate", "-o", "used", *SHORT),
        files={"used/notes.txt": "mine\n"},
        exit_code=2,
        message=r"--out: exists and is not empty; choose another --out or pass --overwrite",
    ),
    Case(
        id="paths-simulate-out-name-too-long",
        category="paths",
        argv=("simulate", "-o", f"runs/{LONG}", *SHORT),
        exit_code=2,
        message=r"--out: the name 'n+'\.\.\. is 300 bytes long; file systems allow at most 255",
    ),
    Case(
        id="paths-simulate-out-dangling-link",
        category="paths",
        argv=("simulate", "-o", "link/run", *SHORT),
        setup=lambda d: (d / "link").symlink_to(d / "nowhere"),
        leaves=(),
        exit_code=2,
        message=r"--out: lies inside link, which is not a directory",
    ),
    Case(
        id="paths-simulate-default-runs-is-a-file",
        category="paths",
        argv=("simulate", *SHORT),
        files={"runs": "not the runs directory\n"},
        exit_code=2,
        message=r"^error: runs/point_surface-\d{8}-\d{6}: --out: lies inside runs, which is not",
    ),
    # -- the experiment's name, which names runs/NAME-TIME and the figures
    *(_name_case(*row) for row in BAD_NAMES),
    *(_name_case(*row, run_name=False) for row in BAD_FILE_NAMES),
    Case(
        id="paths-name-set-on-the-command-line",
        category="paths",
        argv=("simulate", "--set", "name=../escape", *SHORT),
        exit_code=2,
        message=r"--set name=\.\./escape: name: .*path separator",
    ),
    # -- compare --out
    Case(
        id="paths-compare-out-in-sys",
        category="paths",
        argv=("compare", COMPARE, "-o", SYS),
        exit_code=2,
        message=r"--out: (is on a read-only file system|cannot be written)",
    ),
    Case(
        id="paths-compare-out-not-empty",
        category="paths",
        argv=("compare", COMPARE, "-o", "used"),
        files={"used/notes.txt": "mine\n"},
        exit_code=2,
        message=r"--out: exists and is not empty; choose another --out or pass --overwrite",
    ),
    # -- design-sensor --out
    Case(
        id="paths-design-sensor-previous-result",
        category="paths",
        argv=("design-sensor", SENSOR, "-o", "design"),
        files={"design/sensor.yaml": "# a previous design\n"},
        exit_code=2,
        message=r"^error: design: --out: exists and is not empty; choose another --out or "
        r"pass --overwrite\n\Z",
    ),
    Case(
        id="paths-design-sensor-overwrite",
        category="paths",
        argv=("design-sensor", SENSOR, "-o", "design", "--overwrite", "-q"),
        files={"design/sensor.yaml": "# a previous design\n"},
        exit_code=0,
        message=r"^\Z",
        leaves=("design/layout.png", "design/layout.pdf"),
    ),
    # -- plot: the figures go into the run directory
    Case(
        id="paths-plot-run-is-a-file",
        category="paths",
        argv=("plot", "taken"),
        files={"taken": "a file\n"},
        exit_code=2,
        message=r"^error: taken: is not a directory\n\Z",
    ),
    Case(
        id="paths-plot-run-in-proc",
        category="paths",
        argv=("plot", "/proc/self"),
        exit_code=2,
        message=r"^error: /proc/self: RUN: cannot be written",
    ),
]

#: case id -> why it is not handled yet (a strict xfail).
KNOWN_GAPS: dict[str, str] = {}


@pytest.mark.parametrize("case", params(CASES, KNOWN_GAPS))
def test_case(case: Case, tmp_path: Path) -> None:
    run_case(case, tmp_path)


def test_a_previous_design_is_left_as_it_was(tmp_path: Path) -> None:
    (tmp_path / "design").mkdir()
    previous = tmp_path / "design" / "sensor.yaml"
    previous.write_text("# a previous design\n")
    case = next(c for c in CASES if c.id == "paths-design-sensor-previous-result")
    run_case(case, tmp_path)
    assert previous.read_text() == "# a previous design\n"


def _unwritable(tmp_path: Path) -> Path:
    """A directory this process cannot create files in: without write permission, or for
    root (whom permission bits do not stop) a place no one can write."""
    directory = tmp_path / "locked"
    directory.mkdir()
    directory.chmod(0o555)
    probe = directory / "probe"
    try:
        probe.touch()
    except PermissionError:
        return directory
    probe.unlink()
    return Path("/proc/self")


def test_an_unwritable_out_is_refused_before_any_simulation(tmp_path: Path) -> None:
    """Checked before the work: a long simulation (120 s of simulated time, several seconds
    of work) does not start, and nothing is created."""
    target = _unwritable(tmp_path) / "run"
    before = sorted(tmp_path.rglob("*"))
    start = time.monotonic()
    done = subprocess.run(
        [sys.executable, "-m", "fcctl", "simulate", "-o", str(target), *LONG_RUN],
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        capture_output=True,
        text=True,
        timeout=120,
    )
    elapsed = time.monotonic() - start
    assert done.returncode == 2, done.stderr
    assert done.stderr.startswith(f"error: {target}: --out: cannot be written")
    assert done.stderr.count("\n") == 1
    assert elapsed < 10.0, elapsed  # start-up and loading only
    assert sorted(tmp_path.rglob("*")) == before
    assert not target.exists()
