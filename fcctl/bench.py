"""Benchmarks of the main job: the 12 s point-surface experiment (medians, never timed tests).

Printed figures: simulation and log-writing time per run, the controller cycle, two
same-process baselines: the same run with `plant.engine: python` (the Python reference of the
compiled kernels, which the ratio says how much slower it is), and the bare Pinocchio loop
(forward dynamics and integration of the same 12-DOF plant model in Python, no controller, no
contact, no recording), the floor a Python loop around Pinocchio cannot go below; and the
start-up: whole `fcctl --help`, `fcctl validate` and `fcctl simulate` processes against their
limits, the last as a multiple of the same run in this process.
"""

from __future__ import annotations

import importlib.util
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: Start-ups per command; the limits below are for their median.
STARTUP_RUNS = 7
#: Whole-process limits [s] of `fcctl --help` and `fcctl validate` (the default config).
HELP_LIMIT_S = 0.2
VALIDATE_LIMIT_S = 0.3
#: A whole `fcctl simulate` process of the 12 s experiment, at most this multiple of the
#: in-process simulation + log writing of the same run (`BenchResult.total_s`).
SIMULATE_LIMIT_RATIO = 1.3
SIMULATE_COMMAND = "fcctl simulate"


@dataclass(frozen=True)
class StartupTime:
    """A whole `fcctl` process: median wall time [s] of `runs` start-ups, and its limit [s]."""

    command: str
    median_s: float
    limit_s: float
    runs: int

    @property
    def met(self) -> bool:
        return self.median_s <= self.limit_s

    def line(self) -> str:
        verdict = "met" if self.met else "NOT met"
        return (
            f"  {self.command:19s} {self.median_s:8.3f} s   limit {self.limit_s:6.3f} s   {verdict}"
        )


@dataclass(frozen=True)
class BenchResult:
    """Medians over the runs [s], and the cycle time [µs]."""

    runs: int
    simulation_s: float
    logs_s: float
    total_s: float
    controller_cycle_us: float
    messages: int
    baseline_loop_s: float
    python_engine_s: float
    #: `fcctl --help`, `fcctl validate`, `fcctl simulate` (see `startup_times`).
    startup: tuple[StartupTime, ...]
    #: What made the start-ups slower than after an install, if anything (`bytecode_note`).
    startup_note: str | None = None

    def lines(self) -> list[str]:
        return [
            f"12 s point-surface experiment, median of {self.runs} runs:",
            f"  simulation          {self.simulation_s:8.3f} s",
            f"  log writing         {self.logs_s:8.3f} s   ({self.messages} messages, "
            f"{self.messages / self.logs_s / 1e3:.0f} k/s)",
            f"  total per run       {self.total_s:8.3f} s",
            f"  controller cycle    {self.controller_cycle_us:8.1f} µs (median over all cycles)",
            "same-process baselines:",
            f"  python engine       {self.python_engine_s:8.3f} s   (the same run with "
            f"plant.engine: python; {self.python_engine_s / self.simulation_s:.1f}× the "
            "compiled one)",
            f"  bare Pinocchio loop {self.baseline_loop_s:8.3f} s   (aba + integrate in a Python "
            "loop, nothing else)",
            *self.startup_lines(),
        ]

    def startup_lines(self) -> list[str]:
        """The start-up section: one line per command, the limit and whether it is met."""
        runs = self.startup[0].runs if self.startup else 0
        lines = [
            f"start-up, whole processes ({Path(sys.executable).name} -m fcctl ..., median of "
            f"{runs} each):"
        ]
        for entry in self.startup:
            line = entry.line()
            if entry.command == SIMULATE_COMMAND:
                ratio = entry.median_s / self.total_s
                line += f"   ({ratio:.2f} × the total per run; limit {SIMULATE_LIMIT_RATIO:.2f} ×)"
            lines.append(line)
        if self.startup_note:
            lines.append(f"  ({self.startup_note})")
        return lines


def _baseline_loop(steps: int) -> float:
    """Wall time of `steps` bare aba + integrate calls on the plant model."""
    import pinocchio as pin

    from fcctl.config import load_experiment
    from fcctl.experiment.world import SimulatedWorld

    plant = SimulatedWorld(load_experiment(None).config).plant
    model, data = plant.model, plant.data
    q, v, tau = plant.q.copy(), np.zeros(model.nv), np.zeros(model.nv)
    h = 1e-3
    start = time.perf_counter()
    for _ in range(steps):
        a = pin.aba(model, data, q, v, tau)
        v += h * a
        q = pin.integrate(model, q, v * h)
    return time.perf_counter() - start


def checkout_environment() -> dict[str, str]:
    """This process's environment with the checkout of the fcctl it runs first on the path,
    so that a child process runs the same fcctl."""
    root = str(Path(__file__).resolve().parent.parent)
    path = os.environ.get("PYTHONPATH")
    return {**os.environ, "PYTHONPATH": root if not path else f"{root}{os.pathsep}{path}"}


def python_process_time(args: Sequence[str], cwd: Path) -> float:
    """Wall time [s] of one whole `python ARGS` process (`checkout_environment`), output
    captured, from the directory `cwd`."""
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, *args],
        check=True,
        capture_output=True,
        cwd=cwd,
        env=checkout_environment(),
    )
    return time.perf_counter() - start


def startup_times(in_process_s: float, runs: int = STARTUP_RUNS) -> tuple[StartupTime, ...]:
    """Median wall time of `runs` whole processes each of `fcctl --help`, `fcctl validate`
    (the default config) and `fcctl simulate --out DIR` (the default 12 s experiment, a fresh
    DIR each time); the simulate limit is `SIMULATE_LIMIT_RATIO` × `in_process_s`, the same
    run's simulation + log writing in this process [s]."""
    commands = (
        ("fcctl --help", ("--help",), HELP_LIMIT_S),
        ("fcctl validate", ("validate",), VALIDATE_LIMIT_S),
        (SIMULATE_COMMAND, ("simulate", "--out", "RUN"), SIMULATE_LIMIT_RATIO * in_process_s),
    )
    times: list[StartupTime] = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for name, args, limit in commands:
            medians = []
            for k in range(runs):
                run_args = [f"run{k}" if a == "RUN" else a for a in args]
                medians.append(python_process_time(["-m", "fcctl", *run_args], work))
            times.append(StartupTime(name, statistics.median(medians), limit, runs))
    return tuple(times)


def bytecode_note() -> str | None:
    """Why start-up here is slower than after an install, when it is: Python writes no
    bytecode cache (PYTHONDONTWRITEBYTECODE) and fcctl has none, so every process compiles
    fcctl's modules from source again (~0.02 s of `fcctl validate`, ~0.05 s of `fcctl
    simulate`)."""
    cached = Path(importlib.util.cache_from_source(__file__)).is_file()  # this module's
    if cached or not sys.dont_write_bytecode:
        return None
    return "no bytecode cache here: PYTHONDONTWRITEBYTECODE, each process compiles fcctl anew"


def run_benchmarks(runs: int = 5, startup_runs: int = STARTUP_RUNS) -> BenchResult:
    """Run the paper's point-surface experiment `runs` times and measure each part, then the
    start-up of whole processes, `startup_runs` of each command."""
    from fcctl.config import load_experiment
    from fcctl.experiment.runner import run_stage
    from fcctl.experiment.scene import stage_scene
    from fcctl.logs import write_stage

    config = load_experiment(None).config
    simulation, logs, cycles = [], [], []
    messages = 0
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(runs):
            start = time.perf_counter()
            outcome = run_stage(config)
            simulation.append(time.perf_counter() - start)
            cycles.append(outcome.controller_seconds)
            record = outcome.record
            start = time.perf_counter()
            scene = stage_scene(config, record)
            write_stage(record, Path(tmp), f"run{k}", scene=scene)
            logs.append(time.perf_counter() - start)
            # 5 controller-rate and 3 plant-rate topics, /tf, /tf_static, /robot_description
            n_c, n_p = len(record.controller_time), len(record.plant_time)
            messages = 5 * n_c + 3 * n_p + len(scene.times) + 2
    python = load_experiment(None, ["plant.engine=python"]).config
    python_engine = []
    for _ in range(runs):
        start = time.perf_counter()
        run_stage(python)
        python_engine.append(time.perf_counter() - start)
    steps = round(config.task.duration / config.plant.step)
    baseline = statistics.median(_baseline_loop(steps) for _ in range(runs))
    total = statistics.median(s + w for s, w in zip(simulation, logs, strict=True))
    return BenchResult(
        runs=runs,
        simulation_s=statistics.median(simulation),
        logs_s=statistics.median(logs),
        total_s=total,
        controller_cycle_us=1e6 * float(np.median(np.concatenate(cycles))),
        messages=messages,
        baseline_loop_s=baseline,
        python_engine_s=statistics.median(python_engine),
        startup=startup_times(total, startup_runs),
        startup_note=bytecode_note(),
    )
