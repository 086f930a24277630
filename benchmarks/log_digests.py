"""Digests of the logs of every shipped experiment config, to show a refactoring changed nothing.

Runs `fcctl simulate CONFIG --stage all` (or its own stage, where that is the only one it
admits) for each config under configs/ (except sweeps,
comparisons and sensors, which are not experiments) and prints one line per log file:
`sha256  config/stage/file`. Two checkouts are compared by diffing their outputs:

    python benchmarks/log_digests.py > before.txt   # on the previous commit
    python benchmarks/log_digests.py > after.txt    # on this one
    diff before.txt after.txt                       # empty: the logs are byte-identical

summary.json is left out (it carries wall-clock timings); the MCAP files and metadata.yaml
carry everything the simulation produced.
"""

from __future__ import annotations

import argparse
import hashlib
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXPERIMENTS = ("paper", "examples", "section2")


def experiment_configs() -> list[Path]:
    return sorted(p for d in EXPERIMENTS for p in (ROOT / "configs" / d).glob("*.yaml"))


def digests(config: Path, out: Path) -> list[str]:
    run = out / config.parent.name / config.stem
    command = [sys.executable, "-m", "fcctl", "simulate", str(config), "--out", str(run)]
    # Every stage; a config that admits only its own (the direct controller) runs that one.
    if subprocess.run([*command, "--stage", "all"], check=False, capture_output=True).returncode:
        subprocess.run([*command, "--overwrite"], check=False, capture_output=True)
    lines = []
    for path in sorted(run.rglob("*")):
        if path.is_file() and path.suffix in (".mcap", ".yaml") and path.name != "config.yaml":
            digest = hashlib.sha256(path.read_bytes()).hexdigest()
            lines.append(f"{digest}  {path.relative_to(out)}")
    if not lines:
        lines.append(f"{'no logs':64}  {run.relative_to(out)}")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("configs", nargs="*", type=Path, help="default: every shipped experiment")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for config in args.configs or experiment_configs():
            for line in digests(config.resolve(), Path(tmp)):
                print(line, flush=True)


if __name__ == "__main__":
    main()
