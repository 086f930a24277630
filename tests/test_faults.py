"""SIGINT and SIGTERM at every phase of `fcctl simulate`, and what each leaves on disk.

Each case is a real `fcctl` process that raises a real signal at one phase: a wrapper around the
function that starts the phase calls `signal.raise_signal` and then the function itself, so the
signal reaches the handler that is installed at that moment (the run's stop flag, or the
command's Ctrl-C/SIGTERM handler), exactly as a user's Ctrl-C or a job scheduler's SIGTERM
would, but at a phase the test chooses rather than at a moment it has to guess.

What a phase leaves on disk is what docs/reliability.md documents: nothing that looks complete
is incomplete, and nothing complete is lost.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from tests.conftest import REPO

#: Installs the phase's wrapper, then runs the CLI with the remaining arguments.
DRIVER = textwrap.dedent(
    """
    import importlib, signal, sys

    phase, signame, *argv = sys.argv[1:]
    sig = getattr(signal, signame)

    def on_call(module, name, nth):
        mod = importlib.import_module(module)
        original = getattr(mod, name)
        calls = 0
        def wrapper(*args, **kwargs):
            nonlocal calls
            calls += 1
            if calls == nth:
                signal.raise_signal(sig)
            return original(*args, **kwargs)
        setattr(mod, name, wrapper)

    def mid_stage(nth_stage, cycle):
        mod = importlib.import_module("fcctl.experiment.run_dir")
        original = mod.run_stage
        stages = 0
        def wrapper(config, *, should_stop=None, **kwargs):
            nonlocal stages
            stages += 1
            if stages != nth_stage:
                return original(config, should_stop=should_stop, **kwargs)
            polls = 0
            def stop():
                nonlocal polls
                polls += 1
                if polls == cycle:
                    signal.raise_signal(sig)
                return should_stop()
            return original(config, should_stop=stop, **kwargs)
        mod.run_stage = wrapper

    if phase == "loading":
        on_call("fcctl.config", "load_experiment", 1)
    elif phase == "stage-start":
        on_call("fcctl.experiment.run_dir", "run_stage", 1)
    elif phase == "mid-first-stage":
        mid_stage(1, 30)
    elif phase == "mid-second-stage":
        mid_stage(2, 30)
    elif phase == "log-writing":
        on_call("fcctl.logs", "write_stage", 1)
    elif phase == "between-stages":
        on_call("fcctl.experiment.run_dir", "write_json", 2)
    elif phase == "plotting":
        on_call("fcctl.directories", "plot_directory", 1)
    elif phase == "mid-figure":  # half of the third file is written, then the signal
        import io
        import matplotlib.figure
        original_savefig = matplotlib.figure.Figure.savefig
        saved = 0
        def savefig(self, fname, *args, **kwargs):
            global saved
            saved += 1
            if saved == 3:
                whole = io.BytesIO()
                original_savefig(self, whole, *args, **kwargs)
                with open(fname, "wb") as stream:
                    stream.write(whole.getvalue()[: len(whole.getvalue()) // 2])
                signal.raise_signal(sig)
            return original_savefig(self, fname, *args, **kwargs)
        matplotlib.figure.Figure.savefig = savefig
    else:
        raise SystemExit(f"unknown phase {phase}")

    sys.argv = ["fcctl", *argv]
    from fcctl.cli import main
    main()
    """
)

STAGES = ["none", "4.2", "4.3", "4.4"]


def _run(phase: str, signame: str, out: Path) -> subprocess.CompletedProcess[str]:
    argv = [
        "simulate",
        "paper/point_surface",
        "--stage",
        "all",
        "--set",
        "task.duration=1.0",
        "--plot",
        "--out",
        str(out),
    ]
    return subprocess.run(
        [sys.executable, "-c", DRIVER, phase, signame, *argv],
        env={**os.environ, "PYTHONPATH": str(REPO)},
        capture_output=True,
        text=True,
        timeout=300,
        stdin=subprocess.DEVNULL,
    )


def _summary(out: Path) -> dict:
    return json.loads((out / "summary.json").read_text())


def _entries(out: Path) -> set[str]:
    return {path.name for path in out.iterdir()}


def _no_temporaries(out: Path) -> None:
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp")]


SIGNALS = ["SIGINT", "SIGTERM"]


def _ends_interrupted(done: subprocess.CompletedProcess[str], signame: str) -> None:
    """Exit 1, and the last line says which signal ended the command; no traceback."""
    assert done.returncode == 1, done.stderr
    assert done.stderr.strip().splitlines()[-1] == f"interrupted by {signame}"
    assert "Traceback" not in done.stderr


@pytest.mark.parametrize("signame", SIGNALS)
def test_while_loading_nothing_is_created(signame: str, tmp_path: Path) -> None:
    out = tmp_path / "run"
    _ends_interrupted(_run("loading", signame, out), signame)
    assert not out.exists()


@pytest.mark.parametrize("signame", SIGNALS)
@pytest.mark.parametrize(
    ("phase", "stopped", "done_before"),
    [
        ("stage-start", "none", []),
        ("mid-first-stage", "none", []),
        ("mid-second-stage", "4.2", ["none"]),
        # a signal while a stage's log is written lets the write finish: that stage is
        # complete, the next one stops at its first cycle
        ("log-writing", "4.2", ["none"]),
        ("between-stages", "4.2", ["none"]),
    ],
)
def test_during_the_run_the_stopped_stage_is_marked_and_the_finished_kept(
    signame: str, phase: str, stopped: str, done_before: list[str], tmp_path: Path
) -> None:
    out = tmp_path / "run"
    done = _run(phase, signame, out)
    assert done.returncode == 1, done.stderr
    assert "Traceback" not in done.stderr
    assert f"interrupted by {signame}" in done.stderr
    summary = _summary(out)
    assert summary["status"] == "interrupted"
    assert list(summary["stages"]) == [*done_before, stopped]
    for stage in done_before:
        assert summary["stages"][stage]["log"] == stage
        assert (out / stage / "metadata.yaml").is_file()
    assert summary["stages"][stopped]["log"] == f"{stopped}.interrupted"
    later = STAGES[STAGES.index(stopped) + 1 :]
    entries = _entries(out)
    assert f"{stopped}.interrupted" in entries and stopped not in entries
    assert not entries & set(later)
    _no_temporaries(out)


@pytest.mark.parametrize("signame", SIGNALS)
def test_while_plotting_the_complete_run_stays_complete(signame: str, tmp_path: Path) -> None:
    out = tmp_path / "run"
    _ends_interrupted(_run("plotting", signame, out), signame)
    assert _summary(out)["status"] == "complete"
    assert set(STAGES) <= _entries(out)
    assert not list(out.glob("*.png"))  # stopped before the first figure
    _no_temporaries(out)


@pytest.mark.parametrize("signame", SIGNALS)
def test_while_a_figure_is_written_the_written_ones_stay_and_no_half_file(
    signame: str, tmp_path: Path
) -> None:
    """The signal comes half-way through the third file one of the two figure writers writes
    (fcctl.plots.files.save_figures: this process and a forked one, each a share of the
    figures): the figures finished by then stay, each as PNG and PDF, the one being written is
    in neither form, and nothing half-written is left."""
    out = tmp_path / "run"
    _ends_interrupted(_run("mid-figure", signame, out), signame)
    assert _summary(out)["status"] == "complete"
    figures = sorted(p.name for p in out.glob("*.p[nd][gf]"))
    stems = {Path(f).stem for f in figures}
    assert len(figures) == 2 * len(stems) and 1 <= len(stems) < 3  # whole pairs, not all three
    for path in out.glob("*.p[nd][gf]"):  # each whole: PNG and PDF end as their formats end
        data = path.read_bytes()
        assert data.endswith(b"%%EOF\n") if path.suffix == ".pdf" else b"IEND" in data[-12:]
    _no_temporaries(out)
