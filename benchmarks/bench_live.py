"""What `fcctl simulate --live` costs the loop: the 12 s stage of the shipped point-surface
config, in one process, interleaved, without an observer (the baseline), with an observer
that does nothing (the hook's own cost: the bulk conversions in pieces and one call per
piece), and with the live observer unpaced on a server no client is connected to (encoding
every piece with the log's encoders and handing its messages to the SDK). Prints the median
of each over REPEATS runs (after one untimed warm-up of each) and its ratio to the baseline.

Run: ``python benchmarks/bench_live.py``.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

from fcctl.config import load_experiment
from fcctl.config.record import record_groups
from fcctl.experiment.live import PIECE_S, LiveRun
from fcctl.experiment.runner import StageObserver, run_stage
from fcctl.logs.live import LiveServer, log_topics
from fcctl.signals import StageRecord

REPEATS = 7


class _Nothing:
    """An observer that only receives the calls."""

    def __init__(self, cycles: int) -> None:
        self.cycles = cycles

    def recorded(self, record: StageRecord, n_c: int, n_p: int) -> None:
        pass

    def finished(self, record: StageRecord) -> None:
        pass


def main() -> None:
    config = load_experiment(None, []).config
    cycles = round(PIECE_S / config.interface.period)
    server = LiveServer("127.0.0.1", 0, "bench", log_topics(record_groups(config)))
    live = LiveRun(server, 1e9, ["none"] * (REPEATS + 1))  # a speed no machine keeps up with
    observers: dict[str, Callable[[], StageObserver | None]] = {
        "no observer": lambda: None,
        "an observer doing nothing": lambda: _Nothing(cycles),
        "--live, unpaced, no client": lambda: live(config),
    }
    times: dict[str, list[float]] = {name: [] for name in observers}
    try:
        for make in observers.values():
            run_stage(config, observer=make())
        for _ in range(REPEATS):
            for name, make in observers.items():
                observer = make()
                start = time.perf_counter()
                run_stage(config, observer=observer)
                times[name].append(time.perf_counter() - start)
    finally:
        server.close()
    base = statistics.median(times["no observer"])
    simulated = config.task.duration
    for name, values in times.items():
        median = statistics.median(values)
        extra = (median - base) / simulated * 1e3
        print(
            f"{name:28s} {median:.3f} s  x{median / base:.2f}  "
            f"(+{extra:.0f} ms per simulated second; {simulated:g} s stage, n={len(values)})"
        )


if __name__ == "__main__":
    main()
