"""Loading has limits and never hangs: hostile YAML is refused fast, Ctrl-C works meanwhile,
empty documents and strict numbers."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fcctl.config import load_experiment
from fcctl.errors import ConfigError
from fcctl.schema import bounds
from fcctl.schema.bounds import YamlLimits
from fcctl.schema.loader import parse_yaml, read_yaml
from tests.bad_input.inputs import BASE, laughs

REPO = Path(__file__).resolve().parents[2]


def _problem(text: str, tmp_path: Path) -> str:
    path = tmp_path / "bad.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_experiment(path)
    (problem,) = info.value.problems
    return str(problem)


@pytest.mark.parametrize(
    "where",
    [
        "lol: {}\n",  # an unknown key
        "task:\n  note: {}\n",  # an unknown key of a section
        "interface:\n  packets:\n    lost: {}\n",  # a list field
        "task:\n  moves: {}\n",  # a list of moves
    ],
)
def test_a_billion_laughs_is_refused_within_a_second_at_its_alias(
    where: str, tmp_path: Path
) -> None:
    """9 levels of 9 aliases stand for 9⁹ ≈ 4·10⁸ values (the text is under 400 bytes)."""
    text = BASE + where.format(laughs(indent="      "))
    start = time.perf_counter()
    problem = _problem(text, tmp_path)
    assert time.perf_counter() - start < 1.0
    assert "expands the document to more than 50000 values" in problem
    line = int(problem.split(":")[1])
    assert "*l" in text.splitlines()[line - 1]  # at an alias, on its line


def test_a_billion_laughs_in_the_base_is_located_in_the_base(tmp_path: Path) -> None:
    (tmp_path / "base.yaml").write_text(f"{BASE}lol: {laughs()}\n")
    problem = _problem("extends: base.yaml\n", tmp_path)
    assert problem.startswith(f"{tmp_path / 'base.yaml'}:")


def test_the_limits_can_be_changed(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """A document of ~70 values passes the default limits and fails at 50."""
    text = (REPO / "configs/examples/free_space.yaml").read_text()
    assert parse_yaml(text, "f.yaml").data["name"] == "free_space"
    monkeypatch.setattr(bounds, "LIMITS", YamlLimits(nodes=20))
    with pytest.raises(ConfigError, match="holds more than 20 values"):
        parse_yaml(text, "f.yaml")
    monkeypatch.setattr(bounds, "LIMITS", YamlLimits(file_bytes=100))
    with pytest.raises(ConfigError, match="longer than 100 bytes"):
        parse_yaml(text, "f.yaml")


def test_aliases_that_stay_small_are_fine(tmp_path: Path) -> None:
    path = tmp_path / "ok.yaml"
    path.write_text(f"{BASE}tool:\n  center_of_mass: &c [0.2, 0.0, 0.1]\n  tcp_offset: *c\n")
    config = load_experiment(path).config
    assert config.tool.tcp_offset == config.tool.center_of_mass == (0.2, 0.0, 0.1)


def test_a_recursive_alias_is_refused(tmp_path: Path) -> None:
    assert "stands inside the value it names" in _problem(f"{BASE}a: &a {{b: *a}}\n", tmp_path)


def test_deep_nesting_is_refused_before_the_parser_recurses(tmp_path: Path) -> None:
    problem = _problem(f"{BASE}a: {'[' * 5000}{']' * 5000}\n", tmp_path)
    assert "nested deeper than 50 levels" in problem


def test_a_fifo_is_read_no_further_than_the_limit(tmp_path: Path) -> None:
    """A pipe that never ends (`fcctl validate <(yes)`) is refused once past the limit."""
    fifo = tmp_path / "endless.yaml"
    os.mkfifo(fifo)
    writer = subprocess.Popen(
        [
            sys.executable,
            "-c",
            f"import sys\nwith open({str(fifo)!r}, 'w') as f:\n"
            "    while True: f.write('# ' + 'x' * 1000 + '\\n')\n",
        ],
        stderr=subprocess.DEVNULL,
    )
    try:
        with pytest.raises(ConfigError, match="larger than 1 MiB"):
            read_yaml(fifo)
    finally:
        writer.kill()
        writer.wait()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "1:1: the file is empty; expected a mapping"),
        ("# comment\n\n   # another\n", "1:1: the file is empty (only comments)"),
        ("---\n...\n", "1:1: the file is empty"),
        ("null\n", "1:1: the document is null"),
        ("# list\n- a\n- b\n", "2:1: the document is a list"),
        ("  42\n", "1:3: the document is a single value (42)"),
        ("a: 1\n---\nb: 2\n", "2:1: YAML syntax: a second document starts here"),
    ],
)
def test_an_empty_or_non_mapping_document_is_one_located_problem(
    text: str, message: str, tmp_path: Path
) -> None:
    assert _problem(text, tmp_path).startswith(f"{tmp_path / 'bad.yaml'}:{message}")


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("tool.mass=true", "tool.mass: Input should be a valid number, not a boolean (got True)"),
        (
            "tool.mass='60'",
            "tool.mass: Input should be a valid number, not text: write it without quotes",
        ),
        ("seed=false", "seed: Input should be a valid integer, not a boolean (got False)"),
        (
            "interface.packets.lost=[1, true]",
            "interface.packets.lost.1: Input should be a valid integer",
        ),
        (
            "controller.direct.phase_margin=true",
            "phase_margin: Input should be a valid number, not a boolean",
        ),
        (
            "sensor.bias=[0, 0, 0, 0, yes, 0]",
            "sensor.bias.4: Input should be a valid number, not text",
        ),
    ],
)
def test_a_number_is_given_as_a_number(override: str, message: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_experiment(None, [override])
    (problem,) = info.value.problems
    assert str(problem).startswith(f"--set {override}: ")
    assert message in str(problem)


def test_integral_floats_still_count_as_integers() -> None:
    """A sweep's range gives 2.0 for a count; that is 2."""
    assert (
        load_experiment(None, ["interface.latency_cycles=2.0"]).config.interface.latency_cycles == 2
    )


def _slow_chain(tmp_path: Path, files: int) -> Path:
    """A chain of `files` configs, each extending the next, each of ~40 000 values: seconds
    of parsing, every file within the limits."""
    values = "[" + ", ".join(["0.5"] * 40_000) + "]"
    for k in range(files):
        base = f"c{k + 1}.yaml" if k + 1 < files else "paper/point_surface"
        (tmp_path / f"c{k}.yaml").write_text(f"extends: {base}\nnote{k}: {values}\n")
    return tmp_path / "c0.yaml"


def _validate_in_background(config: Path) -> subprocess.Popen[str]:
    """`fcctl validate CONFIG` started in a real process of this checkout."""
    return subprocess.Popen(
        [sys.executable, "-m", "fcctl", "validate", str(config)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        cwd=config.parent,
    )


def test_ctrl_c_while_loading_ends_the_command_with_one_line(tmp_path: Path) -> None:
    """SIGINT to `fcctl validate` in the middle of parsing: the CLI's convention for a
    command stopped outside a run (exit 1, `interrupted by SIGINT`), at once, no traceback."""
    process = _validate_in_background(_slow_chain(tmp_path, 12))
    time.sleep(2.0)  # start-up (~0.5 s), then inside the parser of the chain's files
    assert process.poll() is None, "the load ended before the signal: make the chain longer"
    sent = time.perf_counter()
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=30)
    assert time.perf_counter() - sent < 2.0
    assert process.returncode == 1
    assert stderr == "interrupted by SIGINT\n"
    assert stdout == ""


def test_ctrl_c_while_waiting_for_a_pipe_ends_the_command(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)  # no writer: open() waits
    process = _validate_in_background(fifo)
    time.sleep(1.5)
    assert process.poll() is None
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=30)
    assert (process.returncode, stderr) == (1, "interrupted by SIGINT\n")
