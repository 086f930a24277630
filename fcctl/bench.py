"""Benchmarks of the main job: the 12 s point-surface experiment (medians, never timed tests).

Printed figures: simulation and log-writing time per run, the controller cycle, the start-up
of `fcctl --help`, and two same-process baselines: the same run with `plant.engine: python`
(the Python reference of the compiled kernels, which the ratio says how much slower it is),
and the bare Pinocchio loop (forward dynamics and integration of the same 12-DOF plant model
in Python, no controller, no contact, no recording), the floor a Python loop around Pinocchio
cannot go below.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np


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
    help_s: float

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
            f"fcctl --help          {self.help_s:8.3f} s   (median of {self.runs} start-ups)",
        ]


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


def _help_time() -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "fcctl", "--help"], check=True, capture_output=True)
    return time.perf_counter() - start


def run_benchmarks(runs: int = 5) -> BenchResult:
    """Run the paper's point-surface experiment `runs` times and measure each part."""
    from fcctl.config import load_experiment
    from fcctl.experiment.runner import run_stage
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
            write_stage(record, Path(tmp), f"run{k}")
            logs.append(time.perf_counter() - start)
            messages = 6 * len(record.controller_time) + 3 * len(record.plant_time)
    python = load_experiment(None, ["plant.engine=python"]).config
    python_engine = []
    for _ in range(runs):
        start = time.perf_counter()
        run_stage(python)
        python_engine.append(time.perf_counter() - start)
    steps = round(config.task.duration / config.plant.step)
    baseline = statistics.median(_baseline_loop(steps) for _ in range(runs))
    help_s = statistics.median(_help_time() for _ in range(runs))
    return BenchResult(
        runs=runs,
        simulation_s=statistics.median(simulation),
        logs_s=statistics.median(logs),
        total_s=statistics.median(s + w for s, w in zip(simulation, logs, strict=True)),
        controller_cycle_us=1e6 * float(np.median(np.concatenate(cycles))),
        messages=messages,
        baseline_loop_s=baseline,
        python_engine_s=statistics.median(python_engine),
        help_s=help_s,
    )
