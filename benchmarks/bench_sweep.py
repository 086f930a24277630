"""Sweep throughput: runs per second of the 12 s point-surface experiment, metrics only.

    python benchmarks/bench_sweep.py [--points 8] [--repeat 3]

Prints medians over `--repeat` sweeps of `--points` runs (a friction axis, stage none) with 1
and 2 local worker processes, each including the pool's start-up, and as a same-process
baseline the time of a single run (`measure_stage`, no pool, no records). A benchmark, never a
test: run it on an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

SPEC = """name: bench
base: {base}
axes:
  - path: contact.friction.coefficient
    range: {{start: 0.02, stop: 0.3, num: {points}}}
metrics: [desired_beta_drift_mrad, desired_x_drift_mm, normal_force_final_error]
keep: metrics
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=8)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()

    from fcctl.config import DEFAULT_EXPERIMENT, load_experiment
    from fcctl.experiment.run_dir import measure_stage
    from fcctl.schema.loader import shipped_configs
    from fcctl.sweeps import LocalExecutor, load_sweep, run_sweep

    config = load_experiment(None).config
    measure_stage(config)  # warm: imports, URDF cache of the OS
    single = []
    for _ in range(args.repeat):
        start = time.perf_counter()
        measure_stage(config)
        single.append(time.perf_counter() - start)
    baseline = statistics.median(single)

    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "bench.yaml"
        base = shipped_configs() / DEFAULT_EXPERIMENT
        spec.write_text(SPEC.format(base=base, points=args.points), encoding="utf-8")
        loads = []
        for _ in range(args.repeat):
            start = time.perf_counter()
            sweep = load_sweep(spec)
            loads.append(time.perf_counter() - start)
        print(
            f"sweep of {len(sweep.runs)} runs of the 12 s point-surface experiment, metrics only, "
            f"median of {args.repeat} sweeps ({os.cpu_count()} cores)"
        )
        print(f"  same-process single run   {baseline:7.3f} s  = {1 / baseline:6.2f} runs/s")
        print(
            f"  loading the spec          {statistics.median(loads):7.3f} s  (every run's config "
            "built and validated; not in the times below)"
        )
        for workers in (1, 2):
            times, per_run = [], []
            for k in range(args.repeat):
                start = time.perf_counter()
                result = run_sweep(
                    sweep, Path(tmp) / f"w{workers}-{k}", executor=LocalExecutor(workers)
                )
                times.append(time.perf_counter() - start)
                assert result.complete == len(sweep.runs), result
                from fcctl.sweeps import read_records

                per_run += [r["wall_s"] for r in read_records(result.directory).values()]
            wall = statistics.median(times)
            rate = len(sweep.runs) / wall
            print(
                f"  {workers} worker{'s' if workers > 1 else ' '}                 {wall:7.3f} s  "
                f"= {rate:6.2f} runs/s  ({rate * baseline:4.2f}× the single-run rate; "
                f"median run in a worker {statistics.median(per_run):.3f} s)"
            )
        print("  target: 10 runs/s on 2 cores")


if __name__ == "__main__":
    main()
