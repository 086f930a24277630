"""The checks across sections (`fcctl.config.checks`), run by `ExperimentConfig` itself."""

from __future__ import annotations

import subprocess
import sys

import pytest
from pydantic import ValidationError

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


def test_the_config_package_imports_nothing_above_it() -> None:
    """fcctl.config depends on fcctl.schema and fcctl.errors only (no control)."""
    code = (
        "import sys, fcctl.config, fcctl.config.models\n"
        "print(' '.join(sorted(m for m in sys.modules if m.startswith('fcctl'))))"
    )
    modules = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.split()
    above = [m for m in modules if m not in ("fcctl", "fcctl.errors", "fcctl.config")]
    assert all(m.startswith(("fcctl.config.", "fcctl.schema")) for m in above), above
