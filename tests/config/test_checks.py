"""The checks across sections (`fcctl.config.checks`), run by `ExperimentConfig` itself."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest
from pydantic import ValidationError

import fcctl
from fcctl.config import load_experiment
from fcctl.config.checks import CROSS_FIELD_CHECKS, cross_field_problems
from fcctl.config.models import ExperimentConfig
from fcctl.schema import CROSS_SECTION_ERROR


def test_every_check_says_what_it_checks_and_why() -> None:
    for check in CROSS_FIELD_CHECKS:
        assert check.__doc__ and len(check.__doc__.split()) >= 8, check.__name__


def test_a_consistent_config_has_no_problems() -> None:
    assert cross_field_problems(load_experiment(None).config) == []


def test_the_model_itself_reports_every_problem_with_its_field() -> None:
    data = load_experiment(None).config.model_dump(mode="json")
    data["interface"]["latency_cycles"] = 9
    data["controller"]["tare"]["duration"] = 100.0
    with pytest.raises(ValidationError) as info:
        ExperimentConfig.model_validate(data)
    (error,) = info.value.errors(include_url=False)
    assert error["type"] == CROSS_SECTION_ERROR
    assert [path for path, _ in error["ctx"]["problems"]] == [
        "interface.latency_cycles",
        "controller.tare.duration",
    ]
    assert "interface.latency_cycles: (9) must be shorter" in error["msg"]


#: The config layers, each with the fcctl packages it may import (itself included), from the
#: bottom up: the shared field types and YAML loading, the sensor design of paper §5 (its spec
#: is a config format), the experiment configs (which may name a design file, and size a run's
#: record from the signal table, `fcctl.signals` with the status values it imports). Each
#: may write its files through `fcctl.files` (atomic writes; it imports no fcctl module).
CONFIG_LAYERS = {
    "fcctl.schema": ("fcctl.errors", "fcctl.files", "fcctl.schema"),
    "fcctl.sensor_design": ("fcctl.errors", "fcctl.files", "fcctl.schema", "fcctl.sensor_design"),
    "fcctl.config": (
        "fcctl.errors",
        "fcctl.files",
        "fcctl.signals",
        "fcctl.status",
        "fcctl.schema",
        "fcctl.sensor_design",
        "fcctl.config",
    ),
}


def _loaded_modules(*imported: str) -> list[str]:
    """The fcctl modules a fresh interpreter holds after importing `imported`."""
    code = (
        f"import sys, {', '.join(imported)}\n"
        "print(' '.join(sorted(m for m in sys.modules if m.startswith('fcctl'))))"
    )
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.split()


def _within(module: str, packages: tuple[str, ...]) -> bool:
    return any(module == p or module.startswith(p + ".") for p in packages)


def test_the_config_package_imports_nothing_above_it() -> None:
    """fcctl.config depends on fcctl.schema, fcctl.sensor_design (a design file an experiment
    names), fcctl.signals (the size of a run's record), fcctl.files and fcctl.errors only: no
    control, and not the design's figure or report."""
    modules = _loaded_modules("fcctl.config", "fcctl.config.models")
    above = [m for m in modules if m not in ("fcctl", "fcctl.errors", "fcctl.config")]
    allowed = ("fcctl.config.", "fcctl.schema", "fcctl.sensor_design", "fcctl.signals")
    allowed += ("fcctl.status", "fcctl.files")
    assert all(m.startswith(allowed) for m in above), above
    assert "fcctl.sensor_design.figure" not in modules
    assert "fcctl.sensor_design.report" not in modules


@pytest.mark.parametrize("package", ["fcctl.schema", "fcctl.sensor_design"])
def test_the_layers_below_the_config_load_nothing_above_them(package: str) -> None:
    modules = _loaded_modules(package)
    above = [m for m in modules if m != "fcctl" and not _within(m, CONFIG_LAYERS[package])]
    assert above == []


def _fcctl_imports(path: Path) -> list[tuple[int, str]]:
    """(line, module) of every import of an fcctl module in a file, function-level and
    TYPE_CHECKING imports included; `from fcctl import x` counts as `fcctl.x`."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{path}:{node.lineno}: relative import"
            if node.module == "fcctl":
                found += [(node.lineno, f"fcctl.{alias.name}") for alias in node.names]
            elif node.module is not None:
                found.append((node.lineno, node.module))
    return [(line, name) for line, name in found if name.split(".")[0] == "fcctl"]


@pytest.mark.parametrize("package", sorted(CONFIG_LAYERS))
def test_every_import_statement_of_a_config_layer_points_down(package: str) -> None:
    """Statically, so that an import inside a function cannot close a cycle unnoticed."""
    root = Path(fcctl.__file__).parent / package.removeprefix("fcctl.")
    wrong = [
        f"{path.relative_to(root.parent)}:{line}: {name}"
        for path in sorted(root.rglob("*.py"))
        for line, name in _fcctl_imports(path)
        if not _within(name, CONFIG_LAYERS[package])
    ]
    assert wrong == []
