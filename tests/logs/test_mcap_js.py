"""A stage log read by the JavaScript MCAP reader Foxglove uses (@mcap/core, zstd by fzstd).

tests/logs/js/ holds the package.json (with its lock file) and read_mcap.mjs; the packages are
installed with npm into a cache directory the first time (``$XDG_CACHE_HOME`` or ~/.cache,
``fcctl-tests/mcap-js-<hash of the lock file>``). Skipped only where node or npm is missing.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest
from mcap.reader import make_reader

from fcctl.logs import write_stage

from .conftest import random_record

JS = Path(__file__).parent / "js"
FILES = ("package.json", "package-lock.json", "read_mcap.mjs")


def _installed() -> Path:
    """The cache directory with the reader and its packages, installed if absent."""
    node, npm = shutil.which("node"), shutil.which("npm")
    if node is None or npm is None:
        pytest.skip("node and npm are needed to run @mcap/core (not found on PATH)")
    lock = hashlib.sha256((JS / "package-lock.json").read_bytes()).hexdigest()[:16]
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    cache = root / "fcctl-tests" / f"mcap-js-{lock}"
    if not (cache / "node_modules" / "@mcap" / "core").is_dir():
        cache.mkdir(parents=True, exist_ok=True)
        for name in FILES[:2]:
            shutil.copy(JS / name, cache / name)
        done = subprocess.run(
            [npm, "ci", "--no-audit", "--no-fund"],
            cwd=cache,
            capture_output=True,
            text=True,
            timeout=600,
            check=False,
        )
        if done.returncode:
            pytest.fail(f"npm ci in {cache} failed:\n{done.stdout}\n{done.stderr}")
    shutil.copy(JS / FILES[2], cache / FILES[2])  # the test's own, every time
    return cache


def _python_view(path: Path) -> dict[str, Any]:
    """What read_mcap.mjs prints, from the `mcap` package's reader."""
    with path.open("rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        topics: dict[str, Any] = {}
        hashes: dict[str, Any] = {}
        for channel in summary.channels.values():
            schema = summary.schemas[channel.schema_id]
            topics[channel.topic] = {
                "schema": schema.name,
                "schemaEncoding": schema.encoding,
                "messageEncoding": channel.message_encoding,
                "count": 0,
                "first": None,
                "last": None,
            }
            hashes[channel.topic] = hashlib.sha256()
        for _, channel, message in reader.iter_messages():
            topic = topics[channel.topic]
            topic["count"] += 1
            topic["first"] = topic["first"] or str(message.log_time)
            topic["last"] = str(message.log_time)
            hashes[channel.topic].update(message.data)
        for name, digest in hashes.items():
            topics[name]["hash"] = digest.hexdigest()
        return {
            "profile": reader.get_header().profile,
            "compression": sorted({c.compression for c in summary.chunk_indexes}),
            "messageCount": str(summary.statistics.message_count),
            "topics": topics,
        }


def test_mcap_core_reads_every_message_of_a_stage_log(tmp_path: Path) -> None:
    cache = _installed()
    record = random_record(seed=2, n_c=600, n_p=6000)  # several chunks
    bag = write_stage(record, tmp_path, "4.3")
    done = subprocess.run(
        ["node", str(cache / "read_mcap.mjs"), str(bag / "4.3.mcap")],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    seen = json.loads(done.stdout)
    assert seen["compression"] == ["zstd"]
    assert seen["topics"]["/joint_states"]["count"] == 6000
    assert seen == _python_view(bag / "4.3.mcap")
