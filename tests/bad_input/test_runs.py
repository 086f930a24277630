"""Bad-input cases: runs that diverge, exhaust memory or turn non-finite, and outcomes that did
not happen (no contact, contact lost, a hold never reached, a force that misses, a desired force
that pulls away).

A failed run exits 1 with one `run failed: t = … s: …` line and leaves its run directory
(`config.yaml`, `summary.json` saying `failed`, the stage's `.failed/` log); a completed run
with a flagged outcome exits 0 and says so on stdout. Each case is short: a fraction of a second
to a few seconds of simulated time, one stage.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from tests.bad_input.harness import Case, params, run_case

#: The point-surface experiment, shortened; a case adds its own --set options.
SIMULATE = ("simulate", "paper/point_surface", "--out", "run")
#: What a run leaves: its directory (a failed stage's log is `<stage>.failed/`).
RUN = ("run/*",)
#: A run that failed: one line, when and what.
FAILED = r"(?m)^run failed: t = \d+\.\d{4} s: "
#: Nothing on stderr (a completed run says everything on stdout).
QUIET = r"\A\Z"
#: A config that diverges at once: a 2 kHz position loop at a 1 kHz servo step.
DIVERGING = ("robot.servo.bandwidth=2000",)


def _sets(*sets: str) -> tuple[str, ...]:
    return tuple(arg for s in sets for arg in ("--set", s))


def _diverges(
    id: str,
    *sets: str,
    quantity: str,
    duration: str = "0.5",
    options: tuple[str, ...] = (),
    stdout: str = r"stage none: failed \(t = ",
    leaves: tuple[str, ...] = RUN,
) -> Case:
    return Case(
        id=id,
        category="runs",
        argv=(*SIMULATE, *options, *_sets(f"task.duration={duration}", *sets)),
        exit_code=1,
        message=FAILED + quantity,
        leaves=leaves,
        stdout=stdout,
    )


def _completes(id: str, *sets: str, stdout: str, config: str = "paper/point_surface") -> Case:
    return Case(
        id=id,
        category="runs",
        argv=("simulate", config, "--out", "run", *_sets(*sets)),
        exit_code=0,
        message=QUIET,
        leaves=RUN,
        stdout=stdout,
    )


PULL = "controller.desired_wrench=[0, 0, -100, 0, 0, 0]"
#: The options that change what a run writes and prints: name, options, what else to expect.
OPTION_VARIANTS: list[tuple[str, tuple[str, ...], dict[str, Any]]] = [
    (
        "first-of-all-stages",
        ("--stage", "all"),
        {"leaves": ("run/config.yaml", "run/summary.json", "run/none.failed/*")},
    ),
    ("json", ("--json",), {"stdout": r'(?s)\A\{.*"status": "failed".*"error": "t = '}),
    ("with-plot", ("--plot",), {"stdout": r"(?s)stage none: failed.*wrote run/fig09_x"}),
]

CASES = [
    # -- runs that diverge or turn non-finite: failed, reported, nothing lost -----------------
    _diverges("runs-servo-bandwidth-2khz", "robot.servo.bandwidth=2000", quantity="plant state"),
    _diverges(
        "runs-servo-bandwidth-100hz", "robot.servo.bandwidth=100", quantity="sensor deflection"
    ),
    _diverges("runs-tiny-tool-mass", "tool.mass=0.001", quantity="plant state"),
    _diverges("runs-absurd-tool-mass", "tool.mass=1e300", quantity="plant state"),
    _diverges(
        "runs-very-soft-sensor",
        "sensor.design=null",
        "sensor.stiffness_diagonal=[1000, 1000, 1000, 10, 10, 10]",
        quantity="sensor deflection",
    ),
    _diverges(
        "runs-soft-sensor-stiff-rotation",
        "sensor.design=null",
        "sensor.stiffness_diagonal=[1e5, 1e5, 1e5, 100, 100, 100]",
        quantity="sensor deflection",
    ),
    _diverges("runs-no-drive-inertia", "robot.armature=null", quantity="plant state"),
    _diverges(
        "runs-rigid-contact", "contact.stiffness=1e12", quantity="sensor deflection", duration="1"
    ),
    _diverges(
        "runs-huge-desired-force",
        "controller.desired_wrench=[0, 0, 1e7, 0, 0, 0]",
        quantity="sensor deflection",
        duration="1",
    ),
    _diverges(
        "runs-overflowing-desired-force",  # |f_d| = ∞: the metrics hold null, not Infinity
        "controller.desired_wrench=[0, 0, 1e300, 0, 0, 0]",
        quantity="joint target",
        duration="1",
    ),
    _diverges(
        "runs-python-engine-diverges",
        "plant.engine=python",
        "robot.servo.bandwidth=2000",
        quantity="plant state",
        duration="0.3",
    ),
    Case(  # 10^11 plant steps: the record cannot be allocated, at run time
        id="runs-huge-duration-out-of-memory",
        category="runs",
        argv=(*SIMULATE, *_sets("task.duration=1e8")),
        exit_code=1,
        message=FAILED + r"record: out of memory.*task\.duration",
        leaves=RUN,
        # past the validation's memory budget (config/record.py): the run itself must cope
        env={"FCCTL_MEMORY_BUDGET": "1000000T"},
    ),
    # the same failure through each option that changes what a run writes and prints
    *(
        _diverges(
            f"runs-diverges-{name}",
            *DIVERGING,
            quantity="plant state",
            duration="0.3",
            options=options,
            **expected,
        )
        for name, options, expected in OPTION_VARIANTS
    ),
    Case(
        id="runs-direct-control-diverges",
        category="runs",
        argv=(
            *("simulate", "section2/direct", "--out", "run"),
            *_sets("task.duration=0.5", "tool.mass=0.001"),
        ),
        exit_code=1,
        # the springs' pre-stress, set for the 60 kg tool, throws the 1 g one off at once
        message=FAILED + "plant state",
        leaves=RUN,
    ),
    # -- outcomes that did not happen: said so, flagged, not failed ---------------------------
    _completes(
        "runs-object-never-reached",
        "task.duration=3",
        "contact.object.offset.position=[0, 0, 0.05]",
        stdout=r"(?s)\n  no contact\n  flagged: the tool never touched the object "
        r"\(the controller declared contact at",
    ),
    _completes(
        "runs-object-drives-off-before-contact",
        "task.duration=3",
        "contact.object.velocity=[0.05, 0, 0]",
        stdout=r"\n  no contact\n  flagged: the tool never touched the object",
    ),
    _completes(
        "runs-no-object-no-flag",
        "task.duration=3",
        "contact.type=none",
        stdout=r"(?s)\A(?!.*flagged).*\n  no contact\n",
    ),
    _completes(
        "runs-contact-never-declared",
        "task.duration=3",
        "controller.contact_threshold=1e6",
        stdout=r"\n  no contact\n  flagged: the tool touched the object at 0\.\d+ s, but the "
        r"controller never declared contact",
    ),
    _completes(
        "runs-contact-declared-on-noise",
        "task.duration=3",
        "controller.contact_threshold=0.001",
        stdout=r"flagged: the controller declared contact at 0\.\d+ s, [\d.]+ s before the tool "
        r"touched the object",
    ),
    _completes(
        "runs-object-moves-away-during-hold",
        "task.duration=4",
        "contact.object.conveyor={velocity: [0.02, 0, 0], start: 2.5}",
        stdout=r"contact at 0\.\d+ s, lost at 2\.\d+ s \(off the object for [\d.]+ s\)"
        r"(?s:.*)flagged: contact lost at 2\.\d+ s",
    ),
    _completes(
        "runs-unstable-smoothing-loses-contact",
        "task.duration=3",
        "controller.filter_time_constant=1e-9",
        stdout=r"flagged: contact lost at",
    ),
    _completes(
        "runs-ends-before-the-hold",
        "task.duration=1.5",
        stdout=r"flagged: the run ended at 1\.50 s, before the hold began",
    ),
    _completes(
        "runs-form-fit-misses-the-force",
        "task.duration=4",
        config="paper/form_fit",
        stdout=r"flagged: normal force 2\d\d\.\d N, \+1\d\d\.\d % off the desired 100\.0 N "
        r"over the last 2 s \(task\.force_tolerance 20 %\)",
    ),
    _completes(
        "runs-form-fit-within-a-lenient-tolerance",
        "task.duration=4",
        "task.force_tolerance=1.5",
        config="paper/form_fit",
        stdout=r"(?s)\A(?!.*flagged).*normal force, last 2 s: 2\d\d",
    ),
    Case(
        id="runs-no-contact-json",
        category="runs",
        argv=(
            *(*SIMULATE, "--json"),
            *_sets("task.duration=3", "contact.object.offset.position=[0, 0, 0.05]"),
        ),
        exit_code=0,
        message=r"no contact",  # the human text goes to stderr with --json
        leaves=RUN,
        stdout=r'(?s)"contact_time_s": null.*"flags": \{\s*"no_contact": "the tool never',
    ),
    # -- a desired force that pulls away from the surface: refused, located -------------------
    Case(
        id="runs-pulling-force-set",
        category="runs",
        argv=(*SIMULATE, "--set", PULL),
        exit_code=2,
        message=r"--set controller\.desired_wrench=.*: controller\.desired_wrench: the desired "
        r"force \(0, 0, -100\) N pulls the tool away from the surface",
    ),
    Case(
        id="runs-pulling-force-in-file",
        category="runs",
        argv=("validate", "pull.yaml"),
        files={
            "pull.yaml": "extends: paper/point_surface\ncontroller:\n"
            "  desired_wrench: [0, 0, -100, 0, 0, 0]\n"
        },
        exit_code=2,
        message=r"pull\.yaml:3:\d+: controller\.desired_wrench: .*pulls the tool away",
    ),
    Case(
        id="runs-tangential-force-only",
        category="runs",
        argv=(
            "validate",
            "paper/point_surface",
            *_sets("controller.desired_wrench=[100, 0, 0, 0, 0, 0]"),
        ),
        exit_code=2,
        message=r"controller\.desired_wrench: the desired force \(100, 0, 0\) N does not press",
    ),
    Case(
        id="runs-pulling-force-all-stages",
        category="runs",
        argv=(*SIMULATE, "--stage", "all", "--set", PULL),
        exit_code=2,
        message=r"controller\.desired_wrench: .*pulls the tool away",
    ),
    Case(
        id="runs-pulling-force-form-fit",
        category="runs",
        argv=("simulate", "paper/form_fit", "--out", "run", "--set", PULL),
        exit_code=2,
        message=r"controller\.desired_wrench: .*pulls the tool away",
    ),
]

#: case id -> why it is not handled yet (a strict xfail).
KNOWN_GAPS: dict[str, str] = {}


@pytest.mark.parametrize("case", params(CASES, KNOWN_GAPS))
def test_case(case: Case, tmp_path: Path) -> None:
    run_case(case, tmp_path)
