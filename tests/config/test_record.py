"""The URDF read at validation, and a stage's memory estimated against the budget."""

from __future__ import annotations

import tempfile
import tracemalloc
from pathlib import Path

import pytest

from fcctl.config import load_experiment
from fcctl.config.record import WRITE_FACTOR, memory_budget, record_size
from fcctl.config.urdf import UrdfError, read_urdf
from fcctl.errors import ConfigError
from fcctl.schema import shipped_configs
from tests.bad_input.inputs import BASE, URDF


def test_the_shipped_urdf_is_the_arm_pinocchio_builds() -> None:
    import pinocchio as pin

    path = shipped_configs() / "robots/kr210_r2700.urdf"
    urdf = read_urdf(path)
    model = pin.buildModelFromUrdf(str(path))
    assert [j.name for j in urdf.movable] == list(model.names)[1:]
    assert all(model.existFrame(name) for name in urdf.frames)


@pytest.mark.parametrize(
    ("text", "message", "line"),
    [
        ("", "not XML: no element found", 1),
        ("<robot><link name='a'/>", "not XML: no element found", 1),
        ("<robot/>", "declares no <link>", None),
        (URDF.replace('name="j1" ', ""), "<joint> has no name=", 4),
        (URDF.replace('<parent link="base_link"/>', ""), "joint 'j1' has no <parent", 4),
        (URDF.replace('type="revolute"', 'type="floating"'), "joint 'j1' is floating", 4),
        (URDF.replace('"flange"/>\n</robot>', '"base_link"/>\n</robot>'), "a second link", 10),
        (URDF.replace('type="revolute"', 'type="fixed"'), "no revolute or prismatic joint", None),
        (
            URDF.replace('<link name="flange"/>', '<link name="flange"/><link name="x"/>'),
            "not one tree (roots base_link, x)",
            None,
        ),
    ],
)
def test_a_urdf_the_arm_model_could_not_use_is_refused_at_its_line(
    text: str, message: str, line: int | None, tmp_path: Path
) -> None:
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    with pytest.raises(UrdfError) as info:
        read_urdf(path)
    assert message in info.value.message
    assert info.value.line == line


def _problem(config: Path, text: str) -> str:
    """The one problem of loading the experiment `text` written to `config`."""
    config.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_experiment(config)
    (problem,) = info.value.problems
    return str(problem)


def test_urdf_problems_are_located_at_the_robot_urdf_line(tmp_path: Path) -> None:
    (tmp_path / "arm.urdf").write_text("<robot><link name='a'/></robot")
    config = tmp_path / "exp.yaml"
    problem = _problem(config, f"{BASE}robot:\n  urdf: arm.urdf\n")
    assert str(problem).startswith(f"{config}:3:9: robot.urdf: not XML: ")
    assert str(problem).endswith(f"({tmp_path / 'arm.urdf'}:1:24)")  # at </robot


def test_validate_reads_the_urdf_without_pinocchio() -> None:
    """tests/test_startup.py checks the whole command; here: the module itself."""
    import subprocess
    import sys

    code = "import sys, fcctl.config.urdf\nprint('pinocchio' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout.strip() == "False"


def test_the_budget_comes_from_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    for text, size in [("", 2 << 30), ("512M", 512 << 20), ("1.5GiB", 3 << 29), ("1000", 1000)]:
        monkeypatch.setenv("FCCTL_MEMORY_BUDGET", text)
        assert memory_budget() == size
    monkeypatch.setenv("FCCTL_MEMORY_BUDGET", "-3G")
    with pytest.raises(ConfigError, match="FCCTL_MEMORY_BUDGET: expected a memory size"):
        memory_budget()


def test_a_huge_duration_is_refused_with_the_estimate(tmp_path: Path) -> None:
    config = tmp_path / "long.yaml"
    problem = _problem(config, f"{BASE}task:\n  duration: 1.0e9\n")
    assert str(problem).startswith(f"{config}:3:13: task.duration: a stage of 1e+09 s needs")
    # 10¹² plant steps of 304 bytes alone are 276 TiB
    assert "× 1e+12 plant steps" in str(problem) and "TiB" in str(problem)


def _stage_peak(config) -> tuple[int, int]:
    """(bytes of the record, peak memory of running and logging the stage) by tracemalloc,
    which numpy's arrays report to."""
    from fcctl.experiment.runner import run_stage
    from fcctl.logs.writer import write_stage

    tracemalloc.start()
    try:
        outcome = run_stage(config)
        record = sum(a.nbytes for a in outcome.record.arrays().values())
        with tempfile.TemporaryDirectory() as tmp:
            decimation = config.logging.plant_decimation
            write_stage(outcome.record, Path(tmp), "none", plant_decimation=decimation)
        return record, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize("name", ["paper/point_surface.yaml", "section2/conveyor.yaml"])
def test_the_estimate_follows_what_a_stage_takes_per_second(name: str) -> None:
    """Run and log a stage of 6 s and of 12 s: what the longer one takes more, per byte of
    record more, is at most what the estimate counts per byte of record (`WRITE_FACTOR`),
    and at least half of it. The fixed cost is left out: the arm model, the message types,
    and the log's chunks in flight (the writer compresses one per core and holds one more,
    whatever the length; a stage of 2 s has fewer chunks than that, so it would not reach
    this cost and the difference would count it as growth). It does not grow with the run."""
    short = load_experiment(shipped_configs() / name, ["task.duration=6.0"]).config
    long = load_experiment(shipped_configs() / name, ["task.duration=12.0"]).config
    (record_short, peak_short), (record_long, peak_long) = _stage_peak(short), _stage_peak(long)
    estimated = record_size(long, 6)  # six joints
    assert record_long == pytest.approx(estimated.record_bytes, rel=0.02)
    measured = (peak_long - peak_short) / (record_long - record_short)
    assert measured <= WRITE_FACTOR <= 2 * measured, measured
