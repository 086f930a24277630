"""Property: any mutation of a shipped config either validates or fails with located messages.

Mutations: a value of the wrong type, an out-of-range number, a deleted key, an unknown key,
anywhere in the document. Never a traceback, never an unlocated message.
"""

from __future__ import annotations

import io
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from ruamel.yaml import YAML

from fcctl.config import load_experiment
from fcctl.errors import ConfigError

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
SHIPPED = sorted(p for p in CONFIGS.rglob("*.yaml") if "sensors" not in p.parts)
LOCATED = re.compile(r"^(/|--set ).+?(:\d+:\d+)?: ")


def key_paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """The key path of every value of a plain YAML tree, containers included."""
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += key_paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += key_paths(v, (*prefix, i))
    return out


def _load(path: Path) -> Any:
    return YAML(typ="rt").load(path.read_text())


WRONG_VALUES = st.one_of(
    st.just("not a number"),
    st.just([1, 2]),
    st.just({"a": 1}),
    st.just(None),
    st.just(True),
    st.sampled_from([-1.0, 0.0, 1e300, -1e300, math.nan, math.inf, -3, 10**12, 0.5, 7]),
)


@st.composite
def mutations(draw: st.DrawFn) -> tuple[Path, str]:
    path = draw(st.sampled_from(SHIPPED))
    data = _load(path)
    keys = key_paths(data)
    target = draw(st.sampled_from(keys))
    parent = data
    for k in target[:-1]:
        parent = parent[k]
    last = target[-1]
    kind = draw(st.sampled_from(["value", "delete", "unknown"]))
    if kind == "value":
        parent[last] = draw(WRONG_VALUES)
    elif kind == "delete" and isinstance(parent, dict):
        del parent[last]
    elif kind == "unknown" and isinstance(parent, dict):
        parent["surplus_key"] = 1
    else:
        parent[last] = draw(WRONG_VALUES)
    text = io.StringIO()
    YAML(typ="rt").dump(data, text)
    return path, text.getvalue()


@pytest.fixture(scope="module")
def config_copy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of configs/, so that mutated files keep their relative paths (extends, urdf)."""
    copy = tmp_path_factory.mktemp("configs") / "configs"
    shutil.copytree(CONFIGS, copy)
    return copy


@settings(
    max_examples=250, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(case=mutations())
def test_a_mutated_config_validates_or_fails_located(case, config_copy: Path) -> None:
    shipped, text = case
    target = config_copy / shipped.relative_to(CONFIGS).with_name(f"mutated-{shipped.name}")
    target.write_text(text)
    try:
        load_experiment(target)
    except ConfigError as exc:
        assert exc.problems
        for problem in exc.problems:
            line = str(problem)
            assert LOCATED.match(line), line
            if problem.location.source == str(target):
                assert problem.location.line is not None, line


@pytest.mark.parametrize(
    "override",
    [
        "tool.inertia=[1, 1, 5, 0, 0, 0]",
        "sensor.range=7",
        "contact.type=glued",
        "interface=3",
        "task=null",
    ],
)
def test_the_cli_answers_mutations_with_exit_2_not_a_traceback(override: str) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "fcctl", "validate", "--set", override],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: --set ") and "Traceback" not in proc.stderr


def _field_paths(node: Any, prefix: str = "") -> list[str]:
    if isinstance(node, dict):
        out = []
        for k, v in node.items():
            out += _field_paths(v, f"{prefix}{k}.")
        return out + ([prefix[:-1]] if prefix else [])
    return [prefix[:-1]]


RESOLVED_PATHS = _field_paths(load_experiment(None).config.model_dump(mode="json"))
OVERRIDE_VALUES = st.sampled_from(
    [
        "oops",
        "[1, 2]",
        "{a: 1}",
        "null",
        "true",
        "-1",
        "0",
        "1e300",
        ".nan",
        "[3e-3, 1e-3]",
        "{unknown: 1}",
        "7",
    ]
)


@settings(max_examples=300, deadline=None)
@given(path=st.sampled_from(RESOLVED_PATHS), value=OVERRIDE_VALUES, extra=st.booleans())
def test_a_bad_override_validates_or_fails_located_at_the_override(path, value, extra) -> None:
    """Overrides reach every field (defaults included) and sections that only they create."""
    target = f"{path}.surplus" if extra else path
    try:
        load_experiment(None, [f"{target}={value}"])
    except ConfigError as exc:
        assert exc.problems
        for problem in exc.problems:
            assert LOCATED.match(str(problem)), str(problem)
