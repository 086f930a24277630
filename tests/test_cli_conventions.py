"""The conventions every command follows: --version, shell completion, -q/-v, --json (the
result on stdout, the human text on stderr), and progress displays on a terminal only."""

from __future__ import annotations

import json
import os
import pty
import re
import select
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from ruamel.yaml import YAML
from typer.testing import CliRunner

from fcctl.cli import app
from fcctl.config import load_experiment
from fcctl.schema.shipped import shipped_configs

runner = CliRunner()
yaml = YAML(typ="safe", pure=True)  # YAML 1.2, as fcctl writes it (1e-05 is a float)
SHORT = ["--set", "task.duration=1.5"]  # contact is made at about 0.6 s
COMMANDS = [c.name or c.callback.__name__ for c in app.registered_commands]
JSON_COMMANDS = ["simulate", "validate", "design-sensor", "sweep", "compare", "robot-sim", "drive"]


def _flat(text: str) -> str:
    return " ".join(text.replace("│", " ").split())  # rich draws a wrapped box


def test_version_names_fcctl_the_plant_engine_pinocchio_and_numpy() -> None:
    import numpy
    import pinocchio

    from fcctl import __version__

    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0
    lines = result.stdout.splitlines()
    assert lines[0] == f"fcctl {__version__}"
    assert re.fullmatch(r"plant engine: (compiled|python) \(.+\)", lines[1])
    assert lines[2] == f"pinocchio {pinocchio.__version__}, numpy {numpy.__version__}"


def test_shell_completion_is_offered_and_completes_commands() -> None:
    assert "--install-completion" in _flat(runner.invoke(app, ["--help"]).output)
    env = {**os.environ, "_FCCTL_COMPLETE": "complete_bash", "COMP_WORDS": "fcctl si"}
    env["COMP_CWORD"] = "1"
    done = subprocess.run(
        [sys.executable, "-c", "from fcctl.cli import main; main()"],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert "simulate" in done.stdout.split(), (done.stdout, done.stderr)


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_takes_quiet_and_verbose(command: str) -> None:
    text = _flat(runner.invoke(app, [command, "--help"]).output)
    assert "--quiet -q" in text and "--verbose -v" in text
    assert ("--json" in text) is (command in JSON_COMMANDS or command == "configs")


def test_quiet_and_verbose_together_are_refused(tmp_path: Path) -> None:
    result = runner.invoke(app, ["validate", "-q", "-v"])
    assert result.exit_code == 2
    assert "give either --quiet or --verbose, not both" in result.output


def test_simulate_quiet_prints_nothing_and_verbose_says_what_it_read(tmp_path: Path) -> None:
    quiet = runner.invoke(app, ["simulate", *SHORT, "-q", "--out", str(tmp_path / "q")])
    assert quiet.exit_code == 0
    assert quiet.stdout == "" and quiet.stderr == ""
    assert json.loads((tmp_path / "q" / "summary.json").read_text())["status"] == "complete"
    loud = runner.invoke(app, ["simulate", *SHORT, "-v", "--out", str(tmp_path / "v")])
    assert loud.exit_code == 0
    source = load_experiment().source
    assert f"read {source}; stages none; writing {tmp_path / 'v'}" in loud.stderr
    assert re.search(r"stage none: \d+\.\d\d s wall clock, controller cycle", loud.stderr)
    assert "stage none: complete" in loud.stdout  # the result itself stays on stdout


def test_simulate_json_is_the_summary_and_the_text_goes_to_stderr(tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = runner.invoke(
        app, ["simulate", *SHORT, "--stage", "4.4", "--json", "--plot", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    document = json.loads(result.stdout)  # stdout is the JSON document alone
    summary = json.loads((out / "summary.json").read_text())
    assert document["directory"] == str(out)
    assert {k: v for k, v in document.items() if k not in ("directory", "figures")} == summary
    assert document["status"] == "complete" and list(document["stages"]) == ["4.4"]
    assert all(Path(f).is_file() for f in document["figures"]) and document["figures"]
    assert "stage 4.4: complete" in result.stderr and f"run directory: {out}" in result.stderr


def test_validate_json_is_the_resolved_config() -> None:
    result = runner.invoke(app, ["validate", "paper/form_fit", "--json"])
    assert result.exit_code == 0
    document = json.loads(result.stdout)
    loaded = load_experiment(shipped_configs() / "paper" / "form_fit.yaml")
    assert document["status"] == "valid"
    assert document["config"] == loaded.config.model_dump(mode="json")
    assert yaml.load(result.stderr) == document["config"]  # the YAML, on stderr


def test_design_sensor_json_is_the_written_design(tmp_path: Path) -> None:
    result = runner.invoke(
        app, ["design-sensor", "sensors/large_scale_2x3", "--json", "-o", str(tmp_path)]
    )
    assert result.exit_code == 0, result.output
    document = json.loads(result.stdout)
    written = yaml.load((tmp_path / "sensor.yaml").read_text())
    assert document["design"] == written
    assert document["sensor_file"] == str(tmp_path / "sensor.yaml")
    assert Path(document["figure"]).is_file()
    np.testing.assert_array_equal(
        np.array(document["design"]["stiffness_matrix"]).T, document["design"]["stiffness_matrix"]
    )


def test_sweep_json_counts_the_runs(tmp_path: Path) -> None:
    spec = tmp_path / "spec.yaml"
    spec.write_text(
        "name: tiny\nbase: paper/point_surface.yaml\noverrides: {task.duration: 1.5}\n"
        "stages: [none, '4.4']\n"
        "axes: [{path: contact.friction.coefficient, values: [0.1, 0.3]}]\n"
        "metrics: [force_error_rms_N]\n"
    )
    out = tmp_path / "sweep"
    result = runner.invoke(app, ["sweep", str(spec), "--json", "--workers", "1", "-o", str(out)])
    assert result.exit_code == 0, result.output
    document = json.loads(result.stdout)
    assert document["status"] == "complete"
    assert (document["total"], document["complete"], document["pending"]) == (4, 4, 0)
    assert document["tables"] == [str(out / "results.csv"), str(out / "results.parquet")]
    assert "ran 4: 4 complete, 0 failed, 0 pending of 4" in result.stderr


def test_compare_json_is_the_comparison_summary(tmp_path: Path) -> None:
    spec = tmp_path / "spec.yaml"
    spec.write_text(
        "name: two\nbase: configs/section2/pressing.yaml\noverrides: {task.duration: 1.2}\n"
        "variants: [{name: predictive}, {name: direct, overrides: {controller.type: direct}}]\n"
        "metrics: [peak_normal_force_N]\ncontrasts: [{name: c, a: predictive, b: direct}]\n"
    )
    out = tmp_path / "cmp"
    result = runner.invoke(app, ["compare", str(spec), "--json", "--workers", "1", "-o", str(out)])
    assert result.exit_code == 0, result.output
    document = json.loads(result.stdout)
    summary = json.loads((out / "summary.json").read_text())
    assert {k: v for k, v in document.items() if k not in ("directory", "figures")} == summary
    assert "contrast c: predictive better" in result.stderr
    assert "  000-predictive: complete" in result.stderr  # one line per run without a terminal


@pytest.mark.parametrize(
    "args",
    [
        ["validate", "--set", "tool.mass=-1"],
        ["simulate", "--set", "tool.mass=-1", "--out", "RUN"],
    ],
)
def test_json_errors_are_a_document_too(args: list[str], tmp_path: Path) -> None:
    args = [str(tmp_path / "run") if a == "RUN" else a for a in args]
    result = runner.invoke(app, [*args, "--json"])
    assert result.exit_code == 2
    document = json.loads(result.stdout)
    assert document["status"] == "error" and document["exit_code"] == 2
    assert document["errors"] == [
        "--set tool.mass=-1: tool.mass: Input should be greater than 0 (got -1)"
    ]
    assert "error: --set tool.mass=-1: tool.mass: Input should be greater than 0" in (result.stderr)
    assert not (tmp_path / "run").exists()


def _on_a_terminal(args: list[str], cwd: Path) -> tuple[int, str, str]:
    """Run `fcctl ARGS` with stderr on a pseudo-terminal; (exit code, stdout, the terminal's
    text without escape sequences). Bounded: gives up after 120 s."""
    master, slave = pty.openpty()
    process = subprocess.Popen(
        [sys.executable, "-m", "fcctl", *args],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=slave,
        env={**os.environ, "COLUMNS": "120"},
    )
    os.close(slave)
    seen = b""
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        ready, _, _ = select.select([master], [], [], 0.2)
        if ready:
            try:
                chunk = os.read(master, 65536)
            except OSError:  # the terminal closed with the process
                break
            if not chunk:
                break
            seen += chunk
        elif process.poll() is not None:
            break
    os.close(master)
    stdout = process.communicate(timeout=60)[0].decode()
    text = re.sub(rb"\x1b\[[0-9;?]*[A-Za-z]", b"", seen).decode(errors="replace")
    return process.returncode, stdout, text


def test_simulate_and_plot_show_progress_on_a_terminal_only(tmp_path: Path) -> None:
    args = ["simulate", *SHORT, "--stage", "all", "--plot", "--out", "run"]
    code, stdout, terminal = _on_a_terminal(args, tmp_path)
    assert code == 0, terminal
    for stage in ("none", "4.2", "4.3", "4.4"):
        assert f"stage {stage}" in terminal
    assert "1.5 / 1.5 s" in terminal and "× real time" in terminal
    # The bar counts the figures; which names it shows on the way depends on when the two
    # figure writers finish against its refresh (under load it may skip one).
    assert "plot run" in terminal and "3 figures" in terminal
    assert "━" not in stdout  # the results stay plain
    piped = subprocess.run(
        [sys.executable, "-m", "fcctl", *args[:-1], "piped"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert piped.returncode == 0 and "━" not in piped.stderr and "real time" not in piped.stderr


def test_compare_shows_its_runs_on_a_terminal(tmp_path: Path) -> None:
    spec = tmp_path / "spec.yaml"
    spec.write_text(
        "name: two\nbase: section2/pressing\noverrides: {task.duration: 1.2}\n"
        "variants: [{name: a}, {name: b, overrides: {controller.type: direct}}]\n"
        "metrics: [peak_normal_force_N]\n"
    )
    code, _, terminal = _on_a_terminal(
        ["compare", "spec.yaml", "--workers", "1", "-o", "cmp"], tmp_path
    )
    assert code == 0, terminal
    assert "comparison two" in terminal and "2 / 2 runs" in terminal
