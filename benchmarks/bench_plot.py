"""Benchmark of `fcctl plot` on the README's main run, against the previous rendering path.

Simulates the main run once into a temporary directory (the shipped point-surface config, all
four stages of 12 s: `fcctl simulate --stage all`), then measures:

- the whole `fcctl plot RUN` process (``python -m fcctl plot RUN -q``), what a user waits
  for: median of `--runs` (7) processes;
- the imports of that process, in fresh interpreters: the modules the command loads, and the
  same plus `fcctl.experiment.run_dir`, which the plot path imported before (the config
  models, Pinocchio, the runner), interleaved round by round;
- in this process, after one untimed warm-up: `read_run` (the four stage logs) and, per
  figure, building it, laying it out, writing the PNG and the PDF as `save_figure` does, and
  the same figures written the previous way (``savefig(bbox_inches="tight")`` for each
  format, which lays the figure out and measures it again for every file), with the ratio.

The 1.5 s goal of issue 12 counts on a reader three times as fast as today's (being done in
fcctl/logs): the last line estimates the process with such a reader, from the measured
`read_run`.

With ``--against CHECKOUT`` the whole process of another checkout (e.g. main's worktree) is
timed as well, alternating process by process with this one's, and their ratio printed.

Run: ``python benchmarks/bench_plot.py [--runs N] [--against CHECKOUT]``.
"""

from __future__ import annotations

import argparse
import io
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from fcctl.config import STAGES, load_experiment
from fcctl.experiment.run_dir import simulate
from fcctl.plots import run_figures
from fcctl.plots.files import FORMATS, PAD_INCHES, PNG_DPI, laid_out
from fcctl.plots.run import read_run

ROOT = Path(__file__).resolve().parent.parent
#: The modules a `fcctl plot` process of a run loads (its command line and what it draws with).
PLOT_IMPORTS = (
    "fcctl.cli",
    "fcctl.directories",
    "fcctl.plots",
    "fcctl.plots.run",
    "fcctl.logs.reader",
    "fcctl.experiment.metrics",
    "matplotlib.figure",
    "matplotlib.backends.backend_agg",
    "matplotlib.backends.backend_pdf",
)
#: What the plot path imported before as well: the run directory's module, which brings the
#: simulation (config models, Pinocchio, the runner).
BEFORE_IMPORTS = (*PLOT_IMPORTS, "fcctl.experiment.run_dir")


def environment(checkout: Path = ROOT) -> dict[str, str]:
    """The fcctl of `checkout` first on the path of a child process."""
    path = os.environ.get("PYTHONPATH", "")
    return {**os.environ, "PYTHONPATH": f"{checkout}{os.pathsep}{path}" if path else str(checkout)}


def process_seconds(arguments: list[str], checkout: Path = ROOT) -> float:
    """Wall time of one child Python process running `checkout`'s fcctl [s]; it must succeed."""
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, *arguments],
        check=True,
        env=environment(checkout),
        stdout=subprocess.DEVNULL,
        cwd=checkout,
    )
    return time.perf_counter() - start


def import_seconds(modules: tuple[str, ...]) -> float:
    """Time to import `modules` in a fresh interpreter [s], measured inside it."""
    code = (
        "import time, importlib; t = time.perf_counter()\n"
        f"for m in {modules!r}: importlib.import_module(m)\n"
        "print(time.perf_counter() - t)"
    )
    done = subprocess.run(
        [sys.executable, "-c", code],
        check=True,
        env=environment(),
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    return float(done.stdout)


def timed(action: Callable[[], Any]) -> tuple[float, Any]:
    start = time.perf_counter()
    result = action()
    return time.perf_counter() - start, result


def render_now(figure: Any) -> dict[str, float]:
    """One figure written as `save_figure` writes it (into memory): times per step [s]."""
    start = time.perf_counter()
    with laid_out(figure) as bbox:
        times = {"layout": time.perf_counter() - start}
        for fmt in FORMATS:
            times[fmt], _ = timed(
                lambda fmt=fmt: figure.savefig(
                    io.BytesIO(), format=fmt, dpi=PNG_DPI, bbox_inches=bbox
                )
            )
    return times


def render_before(figure: Any) -> dict[str, float]:
    """One figure written the previous way: savefig with bbox_inches="tight" per format."""
    return {
        fmt: timed(
            lambda fmt=fmt: figure.savefig(
                io.BytesIO(), format=fmt, dpi=PNG_DPI, bbox_inches="tight", pad_inches=PAD_INCHES
            )
        )[0]
        for fmt in FORMATS
    }


def one_round(run_dir: Path) -> tuple[dict[str, float], dict[str, float]]:
    """read_run, and each figure built and written as now and as before: times [s]."""
    read, run = timed(lambda: read_run(run_dir))
    built, figures = timed(lambda: run_figures(run))
    now = {"read_run": read, "build": built}
    for stem, figure in figures:
        for step, seconds in render_now(figure).items():
            now[f"{stem} {step}"] = seconds
    before = {}
    for stem, figure in run_figures(run):
        for fmt, seconds in render_before(figure).items():
            before[f"{stem} {fmt}"] = seconds
    return now, before


def in_process(run_dir: Path, rounds: int) -> dict[str, float]:
    """Medians of `one_round` over `rounds` rounds, after one warm-up round (fonts, caches),
    keyed "now ..." and "before ..."."""
    one_round(run_dir)
    samples: dict[str, list[float]] = {}
    for _ in range(rounds):
        now, before = one_round(run_dir)
        for prefix, times in (("now", now), ("before", before)):
            for key, value in times.items():
                samples.setdefault(f"{prefix} {key}", []).append(value)
    return {key: statistics.median(values) for key, values in samples.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7, help="processes and rounds (7)")
    parser.add_argument(
        "--against",
        type=Path,
        help="another checkout (e.g. main's): its whole fcctl plot process is timed too, "
        "alternating with this one's",
    )
    arguments = parser.parse_args()
    runs, against = arguments.runs, arguments.against
    with tempfile.TemporaryDirectory(prefix="bench_plot_") as tmp:
        run_dir = Path(tmp) / "run"
        result = simulate(load_experiment(None), run_dir, list(STAGES))
        if result.summary["status"] != "complete":
            raise SystemExit(f"the main run did not complete: {result.error}")
        command = ["-m", "fcctl", "plot", str(run_dir), "-q"]
        process_seconds(command)  # warm-up: the OS file cache, nothing else
        ours, theirs = [], []
        for _ in range(runs):
            ours.append(process_seconds(command))
            if against is not None:
                theirs.append(process_seconds(command, against))
        whole = statistics.median(ours)
        pairs = [
            (import_seconds(PLOT_IMPORTS), import_seconds(BEFORE_IMPORTS)) for _ in range(runs)
        ]
        imports = statistics.median(p[0] for p in pairs)
        before_imports = statistics.median(p[1] for p in pairs)
        median = in_process(run_dir, runs)

    print("fcctl plot of the main run (point_surface, 4 stages of 12 s):")
    print(f"  whole process          {whole:6.3f} s   (python -m fcctl plot RUN, median of {runs})")
    if theirs:
        other = statistics.median(theirs)
        print(f"  {against!s:22s} {other:6.3f} s   (alternating; ratio {other / whole:.2f})")
    print(f"  its imports            {imports:6.3f} s   (fresh interpreter, median of {runs})")
    print(
        f"  with run_dir as before {before_imports:6.3f} s   "
        f"({before_imports - imports:+.3f} s: the simulation's modules it no longer loads)"
    )
    print(f"in this process, median of {runs} rounds after a warm-up [s]:")
    print(f"  read_run (4 stage logs)            {median['now read_run']:.3f}")
    print(f"  build the figures                  {median['now build']:.3f}")
    stems = sorted({key.split()[1] for key in median if key.endswith(" png")})
    total_now = total_before = 0.0
    for stem in stems:
        now = [median.get(f"now {stem} {step}", 0.0) for step in ("layout", *FORMATS)]
        before = [median[f"before {stem} {fmt}"] for fmt in FORMATS]
        total_now += sum(now)
        total_before += sum(before)
        print(
            f"  {stem:24s} layout {now[0]:.3f}  png {now[1]:.3f}  pdf {now[2]:.3f}"
            f"   before: png {before[0]:.3f}  pdf {before[1]:.3f}"
        )
    print(
        f"  writing the figures                {total_now:.3f}   before {total_before:.3f}"
        f"   ratio before / now {total_before / total_now:.2f}"
    )
    read = median["now read_run"]
    print(
        f"estimate with a reader 3x as fast: {whole - read + read / 3:.3f} s "
        f"(the whole process, read_run {read:.3f} s -> {read / 3:.3f} s)"
    )


if __name__ == "__main__":
    main()
