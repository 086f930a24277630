"""The §4.1 detector's share of the controller cycle: its update, timed on a real run's inputs.

    python benchmarks/bench_detector.py

Runs the paper's point-surface experiment (stage 4.4) once, records the inputs of every
detector update, then replays them through a fresh detector and times each update (median of
7 replays). The detector exists once, in Python; its compiled twin is gone, and this is what
its return to Python costs per cycle in contact, to set beside `fcctl bench`'s controller
cycle (the median over all cycles, contact or not).
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from fcctl.config import load_experiment
from fcctl.control.detection import PointSurfaceDetector
from fcctl.experiment.runner import run_stage


def main() -> None:
    config = load_experiment(None, ["controller.stage=4.4"]).config
    calls: list[tuple[np.ndarray, ...]] = []
    made: list[PointSurfaceDetector] = []
    original_init = PointSurfaceDetector.__init__
    original_update = PointSurfaceDetector.update

    def init(self: PointSurfaceDetector, *args: object, **kwargs: object) -> None:
        original_init(self, *args, **kwargs)  # type: ignore[arg-type]
        made.append(self)
        self._arguments = (args, kwargs)  # type: ignore[attr-defined]

    def update(self: PointSurfaceDetector, *args: np.ndarray):  # type: ignore[no-untyped-def]
        calls.append(tuple(np.array(a, copy=True) for a in args))
        return original_update(self, *args)

    PointSurfaceDetector.__init__ = init  # type: ignore[method-assign]
    PointSurfaceDetector.update = update  # type: ignore[method-assign]
    try:
        outcome = run_stage(config)
    finally:
        PointSurfaceDetector.__init__ = original_init  # type: ignore[method-assign]
        PointSurfaceDetector.update = original_update  # type: ignore[method-assign]
    args, kwargs = made[0]._arguments  # type: ignore[attr-defined]
    per_call = []
    for _ in range(7):
        detector = PointSurfaceDetector(*args, **kwargs)  # type: ignore[arg-type]
        start = time.perf_counter()
        for call in calls:
            detector.update(*call)
        per_call.append((time.perf_counter() - start) / len(calls))
    cycle = 1e6 * float(np.median(outcome.controller_seconds))
    in_contact = len(calls) / len(outcome.controller_seconds)
    detector_us = 1e6 * statistics.median(per_call)
    print("12 s point-surface experiment, stage 4.4:")
    print(f"  detector updates        {len(calls):6d}  ({100 * in_contact:.0f} % of the cycles)")
    print(f"  detector update         {detector_us:8.1f} µs  (median of 7 replays, per call)")
    print(f"  controller cycle        {cycle:8.1f} µs  (median over all cycles of the run)")


if __name__ == "__main__":
    main()
