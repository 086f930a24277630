"""Bad-input cases: the files a config names (extends, robot.urdf, sensor.design) and its name."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.bad_input.harness import Case, params, run_case
from tests.bad_input.inputs import BASE, URDF


def _robot(urdf: str, extra: str = "") -> str:
    """The shipped experiment on the URDF file `urdf` (line 3 of the config)."""
    return f"{BASE}robot:\n  urdf: {urdf}\n{extra}"


CASES = [
    Case(
        id="references-urdf-not-xml",
        category="references",
        argv=("validate", "exp.yaml"),
        files={"exp.yaml": _robot("arm.urdf"), "arm.urdf": "robot: {joints: 6}\n"},
        exit_code=2,
        message=r"exp\.yaml:3:9: robot\.urdf: not XML: syntax error \(.*arm\.urdf:1:1\)",
    ),
    Case(
        id="references-urdf-broken-xml",
        category="references",
        argv=("validate", "exp.yaml"),
        files={"exp.yaml": _robot("arm.urdf"), "arm.urdf": URDF.replace("</joint>", "")},
        exit_code=2,
        # at </robot>, where the unclosed <joint> shows
        message=r"exp\.yaml:3:9: robot\.urdf: not XML: mismatched tag \(.*arm\.urdf:11:3\)",
    ),
    Case(
        id="references-urdf-not-a-urdf",
        category="references",
        argv=("validate", "exp.yaml"),
        files={"exp.yaml": _robot("arm.urdf"), "arm.urdf": "<html><body>arm</body></html>\n"},
        exit_code=2,
        message=r"robot\.urdf: not a URDF: the root element is <html>, expected <robot>",
    ),
    Case(
        id="references-urdf-without-the-flange",
        category="references",
        argv=("validate", "exp.yaml"),
        files={
            "exp.yaml": _robot("arm.urdf", "  flange_frame: tool0\n"),
            "arm.urdf": URDF,
        },
        exit_code=2,
        message=r"exp\.yaml:4:17: robot\.flange_frame: no link or joint 'tool0' in arm\.urdf "
        r"\(links: base_link, flange\)",
    ),
    Case(
        id="references-urdf-fewer-joints-than-the-seed",
        category="references",
        argv=("validate", "exp.yaml"),
        files={"exp.yaml": _robot("arm.urdf"), "arm.urdf": URDF},
        exit_code=2,
        message=r"robot\.ik_seed: 6 values for the 1 joints of arm\.urdf \(j1\)",
    ),
    Case(
        id="references-urdf-joint-to-an-undeclared-link",
        category="references",
        argv=("validate", "exp.yaml"),
        files={
            "exp.yaml": _robot("arm.urdf"),
            "arm.urdf": URDF.replace('<child link="flange"/>', '<child link="flang"/>'),
        },
        exit_code=2,
        message=r"robot\.urdf: joint 'j1' names no declared link 'flang' \(.*arm\.urdf:4:1\)",
    ),
    Case(
        id="references-urdf-continuous-joint",
        category="references",
        argv=("validate", "exp.yaml"),
        files={
            "exp.yaml": _robot("arm.urdf"),
            "arm.urdf": URDF.replace('type="revolute"', 'type="continuous"'),
        },
        exit_code=2,
        message=r"robot\.urdf: joint 'j1' is continuous: fcctl's arm model takes revolute, "
        r"prismatic and fixed joints",
    ),
    Case(
        id="references-urdf-xml-entities",
        category="references",
        argv=("validate", "exp.yaml"),
        files={
            "exp.yaml": _robot("arm.urdf"),
            "arm.urdf": '<?xml version="1.0"?>\n<!DOCTYPE robot [\n  <!ENTITY lol "lol">\n'
            '  <!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">\n]>\n'
            "<robot name='x'>&lol2;</robot>\n",
        },
        exit_code=2,
        message=r"robot\.urdf: declares the XML entity 'lol': a URDF has none \(.*arm\.urdf:3:",
    ),
    Case(
        id="references-urdf-is-a-directory",
        category="references",
        argv=("validate", "exp.yaml"),
        files={"exp.yaml": _robot("robots"), "robots": None},
        exit_code=2,
        message=r"exp\.yaml:3:9: robot\.urdf: file not found: robots",
    ),
    Case(
        id="references-urdf-not-xml-simulate",
        category="references",
        argv=("simulate", "exp.yaml", "--out", "run", "--set", "task.duration=0.5"),
        files={"exp.yaml": _robot("arm.urdf"), "arm.urdf": "not a robot\n"},
        exit_code=2,
        message=r"exp\.yaml:3:9: robot\.urdf: not XML",
    ),
    Case(
        id="references-urdf-nul-in-the-name",
        category="references",
        argv=("validate", "exp.yaml"),
        files={"exp.yaml": _robot('"arm\\0.urdf"')},
        exit_code=2,
        message=r"exp\.yaml:3:9: robot\.urdf: cannot hold control characters \(\\x00\)",
    ),
    Case(
        id="references-design-tab-in-the-name",
        category="references",
        argv=("validate", "exp.yaml"),
        files={"exp.yaml": f'{BASE}sensor:\n  stiffness_diagonal: null\n  design: "a\\tb.yaml"\n'},
        exit_code=2,
        message=r"exp\.yaml:4:11: sensor\.design: cannot hold control characters \(\\t\)",
    ),
    Case(
        id="references-extends-escape-in-the-name",
        category="references",
        argv=("validate", "exp.yaml"),
        files={"exp.yaml": 'extends: "paper/point_surface\\e[2J"\n'},
        exit_code=2,
        message=r"exp\.yaml:1:10: extends: extends: cannot hold control characters \(\\x1b\)",
    ),
    Case(
        id="references-extends-name-too-long",
        category="references",
        argv=("validate", "exp.yaml"),
        files={"exp.yaml": f"extends: {'a' * 300}.yaml\n"},
        exit_code=2,
        message=r"exp\.yaml:1:10: extends: extends: a file name longer than 255 bytes",
    ),
    Case(
        id="references-config-argument-with-an-escape",
        category="references",
        argv=("validate", "exp\x1b[31m.yaml"),
        exit_code=2,
        message=r"^error: exp\\x1b\[31m\.yaml: cannot hold control characters \(\\x1b\)",
    ),
    Case(
        id="references-name-with-a-newline-simulate",
        category="references",
        argv=("simulate", "exp.yaml", "--set", "task.duration=0.5"),
        files={"exp.yaml": f'{BASE}name: "run\\nx"\n'},
        exit_code=2,
        message=r"exp\.yaml:2:7: name: cannot hold control characters \(\\n\)",
    ),
    Case(
        id="references-name-with-an-escape-set",
        category="references",
        argv=("validate", "--set", "name=\x1b]0;pwned\x07"),
        exit_code=2,
        message=r"^error: --set name=\\x1b\]0;pwned\\x07: name: YAML text cannot hold the "
        r"control character U\+001B",
    ),
]

#: case id -> why it is not handled yet (a strict xfail).
KNOWN_GAPS: dict[str, str] = {}


@pytest.mark.parametrize("case", params(CASES, KNOWN_GAPS))
def test_case(case: Case, tmp_path: Path) -> None:
    run_case(case, tmp_path)
