"""The Python API (docs/api.md): real runs, round trips through the real MCAP reader.

A run in memory and the same run written and read back are the same `Run`: equal metrics,
equal signal arrays. Bad input is a located `ConfigError` naming the key; a failed or
interrupted stage raises with the run up to then, and a directory keeps that status.
"""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pydantic import ValidationError

import fcctl
from fcctl.config import STAGES, load_experiment
from fcctl.directories import plot_directory
from fcctl.errors import ConfigError, RunInterrupted, SimulationError
from fcctl.sensor_design import write_sensor_design
from tests.conftest import CONFIGS, REPO

POINT_SURFACE = CONFIGS / "paper" / "point_surface.yaml"
#: 3 s of the 12 s experiment: contact, the ramp and a second of holding.
SHORT = {"task.duration": 3.0}
#: Without the drives' reflected inertia the wrist servo diverges within the first cycles
#: (tests/experiment/test_run_dir.py).
DIVERGING = {"robot.armature": None}
#: What differs between two runs of the same config: wall time, where the log went.
NOT_RESULTS = ("timing", "log")


def results(metrics: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in metrics.items() if k not in NOT_RESULTS}


def assert_same_signals(a: fcctl.StageRun, b: fcctl.StageRun) -> None:
    assert list(a.signals) == list(b.signals)
    for name, series in a.signals.items():
        other = b.signals[name]
        np.testing.assert_array_equal(series.values, other.values, err_msg=name, strict=True)
        np.testing.assert_array_equal(series.time, other.time, err_msg=name, strict=True)
        assert (series.unit, series.frame, series.columns()) == (
            other.unit,
            other.frame,
            other.columns(),
        )


# -- the package --------------------------------------------------------------------------


def test_import_fcctl_stays_light() -> None:
    """`import fcctl` imports none of the heavy libraries; the API loads on first use."""
    code = (
        "import json, sys, fcctl\n"
        "heavy = ['numpy', 'pydantic', 'pinocchio', 'matplotlib', 'ruamel', 'rosbags', 'typer']\n"
        "before = sorted(m for m in heavy if m in sys.modules)\n"
        "from fcctl import simulate\n"
        "import fcctl.api\n"
        "print(json.dumps([before, simulate is fcctl.api.simulate, 'simulate' in dir(fcctl)]))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, check=True
    ).stdout
    assert json.loads(out) == [[], True, True]


def test_every_exported_name_resolves() -> None:
    for name in fcctl.__all__:
        assert getattr(fcctl, name) is not None, name
    assert set(fcctl.api.__all__) - {"ConfigLike", "Overrides", "StageLike"} <= set(fcctl.__all__)
    with pytest.raises(AttributeError, match="no attribute 'simulat'"):
        fcctl.simulat  # noqa: B018


# -- configs ------------------------------------------------------------------------------


def test_a_config_by_name_by_path_and_as_object_is_the_same() -> None:
    by_path = fcctl.load_config(POINT_SURFACE)
    assert fcctl.load_config("paper/point_surface") == by_path
    assert fcctl.load_config(str(POINT_SURFACE)) == by_path
    assert fcctl.load_config() == by_path  # the paper's point-surface experiment
    assert fcctl.load_config(by_path) is by_path
    with pytest.raises(TypeError, match="config must be"):
        fcctl.load_config(3.0)  # type: ignore[arg-type]


def test_overrides_as_values_equal_the_dotted_strings_of_the_command_line() -> None:
    stiff = CONFIGS / "section2" / "stiff_sensor.yaml"
    values = {"controller.stage": "4.2", "tool.mass": 3.0, "sensor.stiffness_diagonal.0": 1e5}
    texts = ["controller.stage=4.2", "tool.mass=3.0", "sensor.stiffness_diagonal.0=1e5"]
    expected = load_experiment(stiff, texts).config
    assert fcctl.load_config(stiff, values) == expected
    # a config object with the same overrides: written out, changed, validated again
    assert fcctl.load_config(fcctl.load_config(stiff), values) == expected


@pytest.mark.parametrize("as_object", [False, True])
def test_a_bad_override_is_a_located_config_error_naming_its_key(as_object: bool) -> None:
    config = fcctl.load_config(POINT_SURFACE) if as_object else POINT_SURFACE
    for overrides, expected in (
        ({"tool.mass": -1}, "overrides['tool.mass']: tool.mass: Input should be greater than 0"),
        ({"tool.mas": 3.0}, "overrides['tool.mas']: tool.mas: unknown key"),
        ({"seed": "x"}, "overrides['seed']: seed: Input should be a valid integer"),
    ):
        with pytest.raises(ConfigError) as info:
            fcctl.load_config(config, overrides)
        (problem,) = info.value.problems
        assert str(problem).startswith(expected), str(problem)


def test_a_config_changed_with_model_copy_is_validated() -> None:
    """The issue's case: `tool.mass = -1` through `model_copy` was accepted and the run
    failed at t = 0.01 s."""
    config = fcctl.load_config(POINT_SURFACE)
    with pytest.raises(ValidationError, match="greater than 0"):
        config.model_copy(update={"tool": config.tool.model_copy(update={"mass": -1})})
    with pytest.raises(ValidationError, match="frozen"):
        config.tool.mass = 3.0  # type: ignore[misc]


# -- runs ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> tuple[fcctl.Run, Path]:
    out = tmp_path_factory.mktemp("api") / "run"
    return fcctl.simulate(POINT_SURFACE, stage="4.4", overrides=SHORT, out=out), out


def test_a_run_in_memory_equals_the_written_run_read_back(
    written: tuple[fcctl.Run, Path],
) -> None:
    memory = fcctl.simulate(POINT_SURFACE, stage="4.4", overrides=SHORT)
    run, out = written
    back = fcctl.load_run(out)
    assert memory.directory is None and run.directory == back.directory == out
    assert memory.status == run.status == back.status == "complete"
    assert memory.config == run.config == back.config
    assert memory.config.controller.stage == "none"  # the run's config; each stage sets its own
    assert list(memory.stages) == list(back.stages) == list(back) == ["4.4"]
    assert "4.4" in back and "none" not in back and len(back) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert back.metrics == summary["stages"] == run.metrics
    assert results(memory.metrics["4.4"]) == results(back.metrics["4.4"])
    assert memory.metrics["4.4"]["log"] is None and back.metrics["4.4"]["log"] == "4.4"
    assert back["4.4"].log == out / "4.4" and memory["4.4"].log is None
    assert_same_signals(memory["4.4"], back["4.4"])
    assert_same_signals(run["4.4"], back["4.4"])


def test_a_signal_is_a_named_array_with_its_time(written: tuple[fcctl.Run, Path]) -> None:
    stage = fcctl.load_run(written[1])["4.4"]
    pose = stage.signal("desired_pose")
    assert pose.values.shape == (300, 7) and pose.time.shape == (300,)  # 3 s at T0 = 10 ms
    np.testing.assert_allclose(pose.time, np.arange(300) * 0.01, rtol=0, atol=1e-12)
    assert (pose.unit, pose.frame, pose.rate) == ("m", "world", "controller")
    assert pose.columns()[0] == "desired_pose.x [m]" and pose.columns()[6] == "desired_pose.qw"
    np.testing.assert_array_equal(np.asarray(pose), stage.record.desired_pose)
    wrench = stage.signal("contact_wrench_tcp")
    assert wrench.rate == "plant" and len(wrench) == len(stage.signals.plant_time) == 3000
    assert wrench.columns()[2] == "contact_wrench_tcp.fz [N]"
    assert wrench.columns()[5] == "contact_wrench_tcp.mz [N m]"
    joints = stage.signal("joint_position").columns()
    assert joints == [f"joint_position.a{k} [rad]" for k in range(1, 7)]
    assert "deflection" not in stage.signals  # not logged (the record in memory has it)
    with pytest.raises(KeyError, match="no signal 'nope' in this stage; it has: reference_pose"):
        stage.signal("nope")


def test_figures_are_those_fcctl_plot_writes(
    written: tuple[fcctl.Run, Path], tmp_path: Path
) -> None:
    run, out = written
    figures = run.figures()
    assert list(figures) == ["fig09_x", "fig10_beta", "fig09_10_delta_force"]
    assert all(len(figure.axes[0].lines) >= 1 for figure in figures.values())
    saved = fcctl.load_run(out).save_figures(tmp_path / "figures")
    plotted = plot_directory(out)
    assert [p.name for p in saved] == [p.name for p in plotted]
    assert all(p.stat().st_size > 0 for p in saved)
    with pytest.raises(ValueError, match="a run in memory has no directory"):
        fcctl.Run(run.config, run.status, run.stages).save_figures()


def test_stage_all_runs_the_four_stages_each_validated_first(tmp_path: Path) -> None:
    run = fcctl.simulate(POINT_SURFACE, stage="all", overrides={"task.duration": 0.5})
    assert list(run.stages) == list(STAGES) and run.status == "complete"
    assert [run[s].record.stage for s in STAGES] == list(STAGES)
    assert [m["status"] for m in run.metrics.values()] == ["complete"] * 4
    # the §4 stages need the rotational deflections: with a sensor that reads only
    # translations, "all" stops before anything runs, at the first stage that cannot be
    out = tmp_path / "run"
    with pytest.raises(ConfigError) as info:
        fcctl.simulate(
            POINT_SURFACE,
            stage="all",
            overrides={"sensor.measured_axes": ["x", "y", "z"]},
            out=out,
        )
    (problem,) = info.value.problems
    assert str(problem).startswith("stage='4.2': controller.stage: stage 4.2 needs")
    assert not out.exists()


def test_a_bad_stage_is_a_located_config_error() -> None:
    for stage, expected in (
        ("4.9", "stage='4.9': unknown stage '4.9'; stages: none, 4.2, 4.3, 4.4 or 'all'"),
        (["4.2", "4.2"], "stage=['4.2', '4.2']: stage '4.2' is listed twice"),
        ([], "stage=[]: no stage given"),
    ):
        with pytest.raises(ConfigError) as info:
            fcctl.simulate(POINT_SURFACE, stage=stage)
        assert [str(p) for p in info.value.problems] == [expected]


def test_a_failed_stage_raises_with_the_run_up_to_it() -> None:
    with pytest.raises(SimulationError) as info:
        fcctl.simulate(POINT_SURFACE, stage=["none", "4.2"], overrides=DIVERGING)
    run = info.value.run
    assert isinstance(run, fcctl.Run)
    assert run.status == "failed" and run.error == str(info.value)
    assert list(run.stages) == ["none"]  # the run stopped at the failed stage
    stage = run["none"]
    assert stage.status == "failed" and stage.message == str(info.value)
    assert stage.metrics["status"] == "failed"
    time = stage.signal("desired_pose").time
    assert len(time) > 0 and time[-1] <= info.value.time  # what was recorded is kept
    unchecked = fcctl.simulate(POINT_SURFACE, stage="none", overrides=DIVERGING, check=False)
    assert unchecked.status == "failed" and unchecked.error == str(info.value)
    assert_same_signals(unchecked["none"], stage)


def test_a_failed_run_directory_loads_as_failed(tmp_path: Path) -> None:
    out = tmp_path / "run"
    run = fcctl.simulate(
        POINT_SURFACE, stage=["none", "4.2"], overrides=DIVERGING, out=out, check=False
    )
    back = fcctl.load_run(out)
    assert run.status == back.status == "failed" and back.error == run.error
    assert list(back.stages) == ["none"] and back["none"].status == "failed"
    assert back["none"].log == out / "none.failed"
    assert back["none"].record.status == "failed"  # from the log's own metadata
    assert_same_signals(run["none"], back["none"])


def test_an_interrupted_run_raises_and_its_directory_loads_as_interrupted(
    tmp_path: Path,
) -> None:
    """SIGINT (Ctrl-C, or a notebook's interrupt) ends the loop at the next cycle."""

    def interrupt(stage: str, simulated: float, duration: float) -> None:
        if simulated > 0.5:
            signal.raise_signal(signal.SIGINT)

    out = tmp_path / "run"
    with pytest.raises(RunInterrupted, match="interrupted by SIGINT") as info:
        fcctl.simulate(POINT_SURFACE, overrides=SHORT, out=out, on_progress=interrupt)
    run = info.value.run
    assert run.status == "interrupted" and run["none"].status == "interrupted"
    back = fcctl.load_run(out)
    assert back.status == "interrupted" and back["none"].log == out / "none.interrupted"
    assert_same_signals(run["none"], back["none"])
    assert 0.5 < back["none"].signal("desired_pose").time[-1] < 3.0


def test_a_run_killed_hard_never_loads_as_complete(
    written: tuple[fcctl.Run, Path], tmp_path: Path
) -> None:
    """`summary.json` says running until the run ends: a run killed before it could say
    loads as running."""
    out = tmp_path / "run"
    (out / "4.4").mkdir(parents=True)
    for path in (written[1] / "4.4").iterdir():
        (out / "4.4" / path.name).write_bytes(path.read_bytes())
    (out / "config.yaml").write_text((written[1] / "config.yaml").read_text())
    summary = json.loads((written[1] / "summary.json").read_text())
    (out / "summary.json").write_text(json.dumps({**summary, "status": "running"}))
    back = fcctl.load_run(out)
    assert back.status == "running"
    with pytest.raises(ConfigError, match=r"not a run directory: no summary\.json"):
        fcctl.load_run(tmp_path)
    with pytest.raises(ConfigError, match="no such run directory"):
        fcctl.load_run(tmp_path / "missing")


def test_to_pandas_without_pandas_says_so(
    written: tuple[fcctl.Run, Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "pandas", None)  # as if not installed
    with pytest.raises(ModuleNotFoundError, match=r"to_pandas\(\) needs pandas"):
        written[0].to_pandas()


def test_to_pandas(written: tuple[fcctl.Run, Path]) -> None:
    pytest.importorskip("pandas")
    run = written[0]
    frame = run["4.4"].to_pandas()
    assert frame.index.name == "time [s]" and len(frame) == 300
    np.testing.assert_array_equal(
        frame["desired_pose.x [m]"].to_numpy(), run["4.4"].signal("desired_pose").values[:, 0]
    )
    plant = run["4.4"].to_pandas("plant")
    assert len(plant) == 3000 and "contact_wrench_tcp.fz [N]" in plant.columns
    assert list(run.to_pandas().index.names) == ["stage", "time [s]"]


# -- studies ------------------------------------------------------------------------------


def _design_spec() -> dict[str, Any]:
    from ruamel.yaml import YAML

    data = YAML(typ="safe").load((CONFIGS / "sensors" / "large_scale_2x3.yaml").read_text())
    assert isinstance(data, dict)
    return data


def test_a_sensor_design_from_a_file_a_name_or_data_is_the_same(tmp_path: Path) -> None:
    spec = CONFIGS / "sensors" / "large_scale_2x3.yaml"
    design = fcctl.design_sensor(spec, out=tmp_path / "api")
    by_name = fcctl.design_sensor("sensors/large_scale_2x3")
    from_data = fcctl.design_sensor(_design_spec())
    for other in (by_name, from_data):
        np.testing.assert_array_equal(other.design.stiffness_matrix, design.design.stiffness_matrix)
        assert other.table == design.table and other.directory is None
    cli = write_sensor_design(spec, tmp_path / "cli")  # what `fcctl design-sensor` writes
    assert design.sensor_file is not None and design.layout_file is not None
    assert design.sensor_file.read_text() == cli.sensor_file.read_text()
    assert design.table == cli.table and design.layout_file.stat().st_size > 0
    assert len(design.figure().axes) >= 5


def test_a_bad_sensor_design_is_located() -> None:
    data = _design_spec()
    data["springs"]["preload"] = 0.5
    with pytest.raises(ConfigError) as info:
        fcctl.design_sensor(data)
    assert [str(p) for p in info.value.problems] == [
        "spec: springs: preload (0.5 m) must be below max_compression (0.03 m)"
    ]


def _sweep_spec() -> dict[str, Any]:
    return {
        "name": "friction",
        "base": "paper/point_surface",
        "stages": ["4.4"],
        "axes": [{"path": "contact.friction.coefficient", "values": [0.1, 0.3]}],
        "metrics": ["desired_beta_drift_mrad", "peak_normal_force_N"],
    }


def test_a_sweep_returns_its_table_as_results_csv_holds_it(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    result = fcctl.sweep(_sweep_spec(), out, workers=1, overrides={"task.duration": 2.5})
    assert (result.status, result.total, result.complete, result.pending) == (
        "complete",
        2,
        2,
        0,
    )
    assert [row["contact.friction.coefficient"] for row in result.rows] == [0.1, 0.3]
    assert all(row["status"] == "complete" for row in result.rows)
    with (out / "results.csv").open() as stream:
        table = list(csv.reader(stream))
    assert table[0] == result.columns
    assert [row[1] for row in table[1:]] == [row["run_id"] for row in result.rows]
    assert fcctl.load_sweep_results(out) == result
    again = fcctl.sweep(_sweep_spec(), out, workers=1, overrides={"task.duration": 2.5})
    assert again.rows == result.rows  # resumed: nothing left to run, nothing run twice


def test_a_bad_sweep_override_names_its_key(tmp_path: Path) -> None:
    with pytest.raises(ConfigError) as info:
        fcctl.sweep(_sweep_spec(), tmp_path / "s", workers=1, overrides={"tool.mas": 1.0})
    assert str(info.value.problems[0]).startswith("overrides['tool.mas']: tool.mas: unknown key")
    assert not (tmp_path / "s").exists()


def test_a_comparison_returns_its_table(tmp_path: Path) -> None:
    spec = {
        "name": "stages",
        "base": "paper/point_surface",
        "overrides": {"task.duration": 2.5},
        "variants": [
            {"name": "none", "overrides": {"controller.stage": "none"}},
            {"name": "4.4", "overrides": {"controller.stage": "4.4"}},
        ],
        "metrics": ["desired_beta_drift_mrad"],
        "contrasts": [{"name": "compensation", "a": "4.4", "b": "none"}],
        "keep": "metrics",
    }
    out = tmp_path / "compare"
    result = fcctl.compare(spec, out, workers=1)
    assert result.status == "complete" and result.columns[:2] == ["variant", "status"]
    assert [row["variant"] for row in result.rows] == ["none", "4.4"]
    assert result.contrasts[0]["name"] == "compensation"
    assert fcctl.load_comparison_results(out) == result
    assert result.table_text().splitlines()[0].startswith("variant")
