"""Property-based fuzzing of the commands that read YAML: a located error or success, no other.

Each example takes a shipped file of one kind (an experiment for simulate and validate, a
sweep, a comparison, a sensor design spec), mutates one leaf or key (wrong types, NaN, inf,
huge and empty values, deleted and renamed keys, junk text with control characters), writes it
and calls the library function the command calls on it. What a user may see is a `ConfigError`
whose every problem has a location (the file, a line of it, or the override) and prints no raw
control character; any other exception (a TypeError, an OverflowError, a RecursionError) is a
bug. A handful of examples run `fcctl validate` itself: exit 0 or 2, no traceback.

Bounded and deterministic for CI: `derandomize=True`, ~200 examples in all, no deadline.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import unicodedata
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fcctl.comparisons import load_comparison
from fcctl.config import load_experiment
from fcctl.errors import ConfigError
from fcctl.schema import dump_yaml
from fcctl.schema.copying import copy_shipped
from fcctl.schema.shipped import shipped_configs
from fcctl.sensor_design.files import design_from_file
from fcctl.sweeps import load_sweep
from tests.config.test_mutations import key_paths

REPO = Path(__file__).resolve().parents[2]

#: Values a leaf is replaced with: wrong types, non-finite and absurd numbers, empty and junk.
JUNK: tuple[Any, ...] = (
    True,
    False,
    None,
    "",
    "junk",
    "60",
    "a\x00b",
    "\x1b[31mred",
    "tab\there\nnewline",
    math.nan,
    math.inf,
    -math.inf,
    1e308,
    -1e308,
    5e-324,
    0,
    -1,
    10**30,
    [],
    {},
    [1.0] * 7,
    {"x": 1},
    "z" * 10_000,
)

#: The kinds of YAML the commands read, and the library function each command calls.
LOADERS: dict[str, Callable[[Path], Any]] = {
    "experiment": load_experiment,  # simulate, validate
    "sweep": load_sweep,  # sweep
    "comparison": load_comparison,  # compare
    "sensor design": design_from_file,  # design-sensor
}
FOLDERS = {
    "experiment": ("paper", "examples", "section2"),
    "sweep": ("sweeps",),
    "comparison": ("comparisons",),
    "sensor design": ("sensors",),
}


def shipped(kind: str) -> list[str]:
    root = shipped_configs()
    return sorted(
        p.relative_to(root).as_posix()
        for folder in FOLDERS[kind]
        for p in (root / folder).glob("*.yaml")
    )


def _plain(text: str) -> Any:
    from ruamel.yaml import YAML

    return YAML(typ="safe", pure=True).load(text)


def mutate(data: Any, path: tuple[Any, ...], how: str, junk: Any) -> Any:
    """`data` with the value at `path` replaced by `junk`, its key deleted or renamed."""
    parent = data
    for key in path[:-1]:
        parent = parent[key]
    last = path[-1]
    if how == "replace":
        parent[last] = junk
    elif isinstance(parent, dict) and how == "delete":
        del parent[last]
    elif isinstance(parent, dict):  # rename
        parent[f"{last}_renamed"] = parent.pop(last)
    else:
        parent[last] = junk
    return data


@st.composite
def mutated_file(draw: st.DrawFn, kind: str) -> tuple[str, str]:
    """(shipped name, text of one mutated copy); file references stay findable (as
    `fcctl init` copies a shipped file: references become shipped names)."""
    name = draw(st.sampled_from(shipped(kind)))
    data = _plain(_copy_text(name))
    path = draw(st.sampled_from(key_paths(data)))
    how = draw(st.sampled_from(("replace", "replace", "replace", "delete", "rename")))
    junk = draw(st.sampled_from(JUNK))
    return name, dump_yaml(mutate(data, path, how, junk))


_copies: dict[str, str] = {}


def _copy_text(name: str) -> str:
    if name not in _copies:
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            _copies[name] = copy_shipped(name, Path(tmp)).read_text(encoding="utf-8")
    return _copies[name]


def check_outcome(call: Callable[[], Any]) -> None:
    """Success, or a ConfigError whose problems are all located and print safely."""
    try:
        call()
    except ConfigError as exc:
        assert exc.problems
        for problem in exc.problems:
            assert problem.location.source, f"unlocated: {problem}"
            text = str(problem)
            assert not any(unicodedata.category(ch) == "Cc" for ch in text), repr(text)


def fuzz(examples: int) -> settings:
    return settings(
        max_examples=examples,
        deadline=None,
        derandomize=True,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
        database=None,
    )


@pytest.mark.parametrize(
    ("kind", "examples"),
    [("experiment", 70), ("sweep", 25), ("comparison", 25), ("sensor design", 25)],
)
def test_a_mutated_file_loads_or_is_refused_with_a_location(
    kind: str, examples: int, tmp_path: Path
) -> None:
    target = tmp_path / "mutated.yaml"

    @fuzz(examples)
    @given(mutated_file(kind))
    def run(case: tuple[str, str]) -> None:
        target.write_text(case[1], encoding="utf-8")
        check_outcome(lambda: LOADERS[kind](target))

    run()


def _override_value(value: Any) -> str:
    """A junk value as `--set` text (YAML flow; NaN and inf as YAML writes them)."""
    if isinstance(value, float) and not math.isfinite(value):
        return ".nan" if math.isnan(value) else (".inf" if value > 0 else "-.inf")
    return dump_yaml(value).removesuffix("\n...\n").strip() if value is not None else "null"


@fuzz(40)
@given(
    path=st.sampled_from(
        [".".join(map(str, p)) for p in key_paths(_plain(_copy_text("paper/point_surface.yaml")))]
    ),
    junk=st.sampled_from(JUNK),
)
def test_a_junk_override_is_refused_at_the_override_or_accepted(path: str, junk: Any) -> None:
    """`--set PATH=VALUE` (simulate, validate, sweep and compare take it) with junk values."""
    check_outcome(lambda: load_experiment(None, [f"{path}={_override_value(junk)}"]))


def _validate(path: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run(
        [sys.executable, "-m", "fcctl", "validate", str(path)],
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
        stdin=subprocess.DEVNULL,
    )


@fuzz(6)
@given(case=mutated_file("experiment"))
def test_fcctl_validate_on_a_mutated_file_exits_0_or_2_without_a_traceback(
    case: tuple[str, str], tmp_path_factory: pytest.TempPathFactory
) -> None:
    target = tmp_path_factory.mktemp("fuzz") / "mutated.yaml"
    target.write_text(case[1], encoding="utf-8")
    done = _validate(target)
    assert "Traceback" not in done.stdout + done.stderr, done.stderr
    assert done.returncode in (0, 2), done.stderr
    if done.returncode == 2:
        assert done.stderr.startswith("error: "), done.stderr
