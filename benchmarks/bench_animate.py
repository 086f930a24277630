"""Benchmark of `fcctl animate`: a 12 s stage of the paper's point-surface run, as GIF and MP4.

Simulates the run once (stage 4.4, 12 s) into a temporary directory, then times, as medians of
3 runs after one untimed warm-up: reading the run and choosing the stage (`choose_stage`), the
geometry of every frame (`stage_geometry`), and rendering and writing all frames
(`write_animation`) as a GIF and, where ffmpeg is available, as an MP4; the whole
`animate_run` too. The goal (issue 12): a 12 s stage at 15 fps in a few seconds.

Run: ``python benchmarks/bench_animate.py [--fps 15]``.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

from fcctl.config import load_experiment
from fcctl.experiment.run_dir import simulate
from fcctl.plots import animate

REPEATS = 3


def median_time(action: Callable[[], object]) -> float:
    action()  # warm-up: imports, caches
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        action()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fps", type=float, default=animate.DEFAULT_FPS)
    fps = parser.parse_args().fps
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "run"
        simulate(load_experiment(None, ["task.duration=12.0"]), run, ["4.4"])
        chosen = animate.choose_stage(run, "4.4", allow_incomplete=False)
        config = animate.run_config(run)
        geometry = animate.stage_geometry(chosen.record, config, fps=fps, factor=100.0)
        frames = len(geometry.times)
        print(f"stage 4.4, {geometry.times[-1]:.2f} s, {frames} frames at {fps:g} fps")
        gif, mp4 = Path(tmp) / "a.gif", Path(tmp) / "a.mp4"
        rows: list[tuple[str, Callable[[], object]]] = [
            ("read the run, choose the stage", partial(animate.choose_stage, run, "4.4",
                                                       allow_incomplete=False)),
            ("geometry of every frame", partial(animate.stage_geometry, chosen.record, config,
                                                fps=fps, factor=100.0)),
            ("render + write GIF", partial(animate.write_animation, geometry, "x", gif, fps)),
        ]  # fmt: skip
        if animate.ffmpeg() is not None:
            rows.append(
                ("render + write MP4", partial(animate.write_animation, geometry, "x", mp4, fps))
            )
        else:
            print("(no ffmpeg: MP4 not timed)")
        whole = partial(animate.animate_run, run, Path(tmp) / "b.gif", stage="4.4", fps=fps)
        rows.append(("animate_run, GIF (all of it)", whole))
        for label, action in rows:
            seconds = median_time(action)
            print(f"{label:34s} {seconds:7.3f} s median")
        print(f"GIF size: {gif.stat().st_size / 1e6:.2f} MB")


if __name__ == "__main__":
    main()
