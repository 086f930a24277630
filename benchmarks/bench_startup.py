"""Where a whole fcctl process's start-up goes: each command against the imports it cannot avoid.

For `fcctl --help`, `fcctl validate` and `fcctl simulate --out DIR` (the default 12 s
experiment) prints the median wall time of N whole processes (`python -m fcctl`, this
checkout), and next to each the floor: a process that only imports the third-party packages
the command needs (typer and rich for the help; numpy, pydantic, ruamel.yaml for the config;
Pinocchio, rosbags with its ROS 2 Humble store and scipy's LAPACK module for the run, the last
loaded by fcctl.linalg, the one fcctl module in it). Everything is interleaved round by round,
so that the machine's load moves all figures alike. In each round also the same run in a
process of its own, timed inside it after a warm-up run (simulation + log writing, as
`fcctl bench` times it), and at the end what the floor means for `fcctl simulate`'s limit of
1.3 × that.

Run: ``python benchmarks/bench_startup.py [--runs 7]``.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # this checkout's fcctl, which its processes run too

from fcctl.bench import checkout_environment, python_process_time  # noqa: E402

#: The third-party imports each command needs, as a `python -c` program.
HELP_FLOOR = "import typer, typer.rich_utils"
CONFIG_FLOOR = "import typer, typer._adapters, numpy, pydantic.main, pydantic.types, ruamel.yaml"
RUN_FLOOR = (
    f"{CONFIG_FLOOR}, pinocchio, rosbags.rosbag2, scipy; "
    "from rosbags.typesys import Stores, get_typestore; get_typestore(Stores.ROS2_HUMBLE); "
    "from fcctl.linalg import _flapack; _flapack()"  # scipy's LAPACK module alone
)
#: Each command's name, its arguments, and the program of its third-party imports alone.
COMMANDS = (
    ("fcctl --help", ["--help"], HELP_FLOOR),
    ("fcctl validate", ["validate"], CONFIG_FLOOR),
    ("fcctl simulate", ["simulate", "--out", "RUN"], RUN_FLOOR),
)


def process_times(runs: int) -> dict[str, list[float]]:
    """Wall time [s] of `python -c pass`, of each command and of its imports alone (keyed
    "NAME imports"), and the in-process run + logs ("in-process run", see `IN_PROCESS`),
    `runs` rounds, interleaved."""
    programs = [("python -c pass", ["-c", "pass"])]
    for name, args, floor in COMMANDS:
        programs += [(name, ["-m", "fcctl", *args]), (f"{name} imports", ["-c", floor])]
    env = checkout_environment()
    times: dict[str, list[float]] = {name: [] for name, _ in programs}
    times["in-process run"] = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(runs):
            for name, args in programs:
                argv = [f"run{k}" if a == "RUN" else a for a in args]
                times[name].append(python_process_time(argv, Path(tmp)))
            done = subprocess.run(
                [sys.executable, "-c", IN_PROCESS],
                check=True,
                capture_output=True,
                text=True,
                cwd=tmp,
                env=env,
            )
            times["in-process run"].append(float(done.stdout))
    return times


#: In a process of its own: the run + logs once to warm up (imports, the typestore), then
#: timed as `fcctl bench` times it; prints the time [s].
IN_PROCESS = """
import tempfile, time
from pathlib import Path
from fcctl.config import load_experiment
from fcctl.experiment.runner import run_stage
from fcctl.logs import write_stage
config = load_experiment(None).config
with tempfile.TemporaryDirectory() as tmp:
    for k in range(2):
        start = time.perf_counter()
        write_stage(run_stage(config).record, Path(tmp), f"run{k}")
        elapsed = time.perf_counter() - start
print(elapsed)
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7, help="rounds; medians are printed")
    args = parser.parse_args()
    times = {name: statistics.median(v) for name, v in process_times(args.runs).items()}
    total = times["in-process run"]
    print(f"whole processes, median of {args.runs} interleaved rounds [s]:")
    print(f"  {'python -c pass':26s} {times['python -c pass']:7.3f}")
    for name, _, _ in COMMANDS:
        whole, floor = times[name], times[f"{name} imports"]
        print(f"  {name:26s} {whole:7.3f}   its third-party imports alone {floor:6.3f}")
    simulate, floor = times["fcctl simulate"], times["fcctl simulate imports"]
    print(
        f"  {'the same run in-process':26s} {total:7.3f}   (simulation + logs, after a warm-up run)"
    )
    print(
        f"fcctl simulate: {simulate / total:.2f} × that, {simulate - floor - total:.3f} s beyond "
        f"its imports and the run; the imports alone make {(total + floor) / total:.2f} × "
        f"(the limit, 1.30 ×, is {1.3 * total:.3f} s in all)"
    )


if __name__ == "__main__":
    main()
