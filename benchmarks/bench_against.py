"""`fcctl bench` of this checkout against another commit, side by side in one run.

    python benchmarks/bench_against.py            # against HEAD~1
    python benchmarks/bench_against.py 7977335 --rounds 7

The other commit is checked out into a temporary directory (its compiled kernels built there
if it has them; the build is cached by the hash of its C++ source under
~/.cache/fcctl-bench). Then `python -m fcctl bench --runs 3` runs alternately in each tree, so
that both see the same machine load, and the medians over the rounds are printed with their
ratio this/other. A refactoring should keep every ratio at or below 1.15.

The §4.1 detector is timed apart, in the run (`DETECTOR`: its update wrapped with a clock,
the same in both trees): the compiled twin that older commits had is gone, and the lines
"beyond the detector" compare the rest of the run and of the controller cycle.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CACHE = Path.home() / ".cache" / "fcctl-bench"
FIGURES = {
    "simulation [s]": r"simulation\s+([\d.]+) s",
    "log writing [s]": r"log writing\s+([\d.]+) s",
    "total per run [s]": r"total per run\s+([\d.]+) s",
    "controller cycle [µs]": r"controller cycle\s+([\d.]+) µs",
    "python engine [s]": r"python engine\s+([\d.]+) s",
}
LIMIT = 1.15
DERIVED = (
    "detector per run [s]",
    "simulation beyond the detector [s]",
    "cycle beyond the detector [µs]",
)
#: The figures held to LIMIT: everything of the compiled run but the detector's return.
GATED = (
    "log writing [s]",
    "simulation beyond the detector [s]",
    "cycle beyond the detector [µs]",
)
#: Run inside each tree: simulation wall time, median controller cycle, and the detector's
#: time in the run (its update wrapped with a clock), default experiment, median of 5 runs.
DETECTOR = """
import json, statistics, time
import numpy as np
from fcctl.config import load_experiment
from fcctl.control.detection import PointSurfaceDetector
from fcctl.experiment.runner import run_stage
update, spent = PointSurfaceDetector.update, []
def timed(self, *args):
    start = time.perf_counter()
    result = update(self, *args)
    spent.append(time.perf_counter() - start)
    return result
PointSurfaceDetector.update = timed
config = load_experiment(None).config
rows = []
for _ in range(5):
    spent.clear()
    start = time.perf_counter()
    outcome = run_stage(config)
    wall = time.perf_counter() - start
    cycles = outcome.controller_seconds
    rows.append((wall, float(np.median(cycles)), sum(spent), sum(spent) / len(cycles)))
print(json.dumps([statistics.median(column) for column in zip(*rows)]))
"""


def checkout(rev: str, into: Path) -> Path:
    """The files of `rev` under `into`, with its compiled kernels built if it has any."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", "--format=tar", rev],
        check=True,
        capture_output=True,
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)
    sources = sorted((into / "fcctl").glob("*.cpp"))
    if sources:
        digest = hashlib.sha256(b"".join(p.read_bytes() for p in sources)).hexdigest()[:16]
        cached = CACHE / digest
        if not any(cached.glob("_sim*.so")):
            print(f"building the compiled kernels of {rev} (cached as {cached}) ...", flush=True)
            subprocess.run(
                [sys.executable, "setup.py", "-q", "build_ext", "--inplace"],
                cwd=into,
                check=True,
                capture_output=True,
            )
            cached.mkdir(parents=True, exist_ok=True)
            for built in (into / "fcctl").glob("_sim*.so"):
                shutil.copy2(built, cached / built.name)
        for built in cached.glob("_sim*.so"):
            shutil.copy2(built, into / "fcctl" / built.name)
    return into


def bench(tree: Path) -> dict[str, float]:
    """One `fcctl bench --runs 3` of the package in `tree`, its figures parsed."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    out = subprocess.run(
        [sys.executable, "-m", "fcctl", "bench", "--runs", "3"],
        cwd=tree,
        env=env,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    figures = {}
    for name, pattern in FIGURES.items():
        match = re.search(pattern, out)
        if match:
            figures[name] = float(match.group(1))
    return figures


def detector(tree: Path) -> dict[str, float]:
    """Simulation and cycle with and without the detector's time in the run, in `tree`."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    out = subprocess.run(
        [sys.executable, "-c", DETECTOR], cwd=tree, env=env, check=True, capture_output=True
    ).stdout
    wall, cycle, spent, per_cycle = json.loads(out)
    return {
        "detector per run [s]": spent,
        "simulation beyond the detector [s]": wall - spent,
        "cycle beyond the detector [µs]": 1e6 * (cycle - per_cycle),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rev", nargs="?", default="HEAD~1", help="the other commit")
    parser.add_argument("--rounds", type=int, default=5, help="alternating rounds (median)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="fcctl-bench-") as tmp:
        other = checkout(args.rev, Path(tmp))
        results: dict[str, list[dict[str, float]]] = {"this": [], "other": []}
        for k in range(args.rounds):
            results["this"].append({**bench(ROOT), **detector(ROOT)})
            results["other"].append({**bench(other), **detector(other)})
            print(f"round {k + 1}/{args.rounds} done", flush=True)
    print(f"fcctl bench, median of {args.rounds} alternating rounds (3 runs each):")
    print(f"  {'':24} {'this':>10} {args.rev:>10} {'ratio':>7}")
    worst = 0.0
    for name in (*FIGURES, *DERIVED):
        mine = [r[name] for r in results["this"] if name in r]
        theirs = [r[name] for r in results["other"] if name in r]
        if not mine or not theirs:
            continue
        a, b = statistics.median(mine), statistics.median(theirs)
        ratio = a / b
        if name in GATED:
            worst = max(worst, ratio)
        print(f"  {name:24} {a:10.3f} {b:10.3f} {ratio:7.2f}")
    verdict = "within" if worst <= LIMIT else "ABOVE"
    print(f"worst ratio beyond the detector's return: {worst:.2f} ({verdict} {LIMIT})")


if __name__ == "__main__":
    main()
