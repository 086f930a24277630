"""Benchmarks of the §2 features (medians; never timed tests).

1. The §2.2 least-squares of eq. (1)-(3), six DOFs: the banded back-substitution with the
   factor computed once (what the controller does every cycle) against a dense solve of the
   normal equations per cycle, and against numpy's lstsq of the stacked equations.
2. The controller cycle (median over a run) of the §2 configurations against the paper's.

    python benchmarks/bench_controller_variants.py
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import numpy as np

from fcctl.config import load_experiment
from fcctl.control.impedance import ImpedanceAdaptation, normal_equations
from fcctl.experiment.run_dir import measure_stage

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def _median_us(call, repeat: int = 2000) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return 1e6 * statistics.median(times)


def _dense_normal_matrix(n: int) -> np.ndarray:
    band, _ = normal_equations(1.0, 0.1, 0.01, n, 0.01)
    size = n + 1
    N = np.zeros((size, size))
    for offset in range(3):
        i = np.arange(size - offset)
        N[i, i + offset] = band[2 - offset, offset:]
        N[i + offset, i] = band[2 - offset, offset:]
    return N


def bench_impedance() -> list[str]:
    lines = ["§2.2 least squares, 6 DOFs, one cycle (median):"]
    rng = np.random.default_rng(0)
    for n in (50, 200, 1000):
        adaptation = ImpedanceAdaptation(np.ones(6), np.full(6, 0.1), np.full(6, 0.01), n, 0.01)
        explicit, past = rng.normal(size=(6, n + 1)), rng.normal(size=6)
        banded = _median_us(lambda a=adaptation, e=explicit, p=past: a.solve(e, p), 500)
        N = _dense_normal_matrix(n)
        rhs = rng.normal(size=(n + 1, 6))
        dense = _median_us(lambda A=N, b=rhs: np.linalg.solve(A, b), 50 if n == 1000 else 200)
        lines.append(
            f"  n_imp = {n:4d}: banded {banded:8.1f} µs   dense normal equations {dense:9.1f} µs"
            f"   ({dense / banded:5.1f}×)"
        )
    return lines


def bench_cycles() -> list[str]:
    lines = ["controller cycle, median over a run:"]
    runs = (
        (
            "paper point-surface (stationary reference)",
            CONFIGS / "paper" / "point_surface.yaml",
            [],
        ),
        ("§2 pressing, direct control", CONFIGS / "section2" / "direct.yaml", []),
        ("§2 conveyor (moving reference, tracking)", CONFIGS / "section2" / "conveyor.yaml", []),
        (
            "§2 contour step with impedance (n_imp = 50)",
            CONFIGS / "section2" / "contour_step.yaml",
            ["controller.impedance.enabled=true", "controller.impedance.damping=[0,0,0.1,0,0,0]"],
        ),
    )
    for label, path, overrides in runs:
        config = load_experiment(path, overrides).config
        _, metrics = measure_stage(config)
        lines.append(f"  {label:48s} {metrics['timing']['controller_cycle_median_us']:7.1f} µs")
    return lines


if __name__ == "__main__":
    print("\n".join([*bench_impedance(), *bench_cycles()]))
