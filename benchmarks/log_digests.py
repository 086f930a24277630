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

With ``--content`` an MCAP file's line digests what it holds instead of its bytes, as the
`mcap` package's reader (not fcctl's) hands it out: every schema, every channel with its
metadata, every message's channel, log time, publish time and payload, and the file's
metadata records, the messages in log-time order (equal times in the order the file holds
them). Two logs with the same content but another container layout (chunk size,
compression, index, the order of the records inside a chunk) then have the same line: that is
the check for a change of how logs are written that must not change what they say.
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


def content_digest(path: Path) -> str:
    """sha256 of what the MCAP file holds, independent of its container layout."""
    from mcap.reader import make_reader

    digest = hashlib.sha256()
    with path.open("rb") as stream:
        reader = make_reader(stream)
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            assert schema is not None
            for part in (
                channel.topic,
                channel.message_encoding,
                sorted(channel.metadata.items()),
                schema.name,
                schema.encoding,
                schema.data,
                message.log_time,
                message.publish_time,
                message.data,
            ):
                digest.update(repr(part).encode())
        for metadata in reader.iter_metadata():
            digest.update(repr((metadata.name, sorted(metadata.metadata.items()))).encode())
    return digest.hexdigest()


def digests(config: Path, out: Path, content: bool = False) -> list[str]:
    run = out / config.parent.name / config.stem
    command = [sys.executable, "-m", "fcctl", "simulate", str(config), "--out", str(run)]
    # Every stage; a config that admits only its own (the direct controller) runs that one.
    if subprocess.run([*command, "--stage", "all"], check=False, capture_output=True).returncode:
        subprocess.run([*command, "--overwrite"], check=False, capture_output=True)
    lines = []
    for path in sorted(run.rglob("*")):
        if path.is_file() and path.suffix in (".mcap", ".yaml") and path.name != "config.yaml":
            if content and path.suffix == ".mcap":
                digest = content_digest(path)
            else:
                digest = hashlib.sha256(path.read_bytes()).hexdigest()
            lines.append(f"{digest}  {path.relative_to(out)}")
    if not lines:
        lines.append(f"{'no logs':64}  {run.relative_to(out)}")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("configs", nargs="*", type=Path, help="default: every shipped experiment")
    parser.add_argument(
        "--content", action="store_true", help="digest what each MCAP file holds, not its bytes"
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for config in args.configs or experiment_configs():
            for line in digests(config.resolve(), Path(tmp), args.content):
                print(line, flush=True)


if __name__ == "__main__":
    main()
