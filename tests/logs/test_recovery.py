"""Recovering a stage log whose writer was killed: what a truncated MCAP still holds.

A killed `write_stage` leaves ``<name>.<random>.partial/<name>/<name>.mcap`` cut anywhere. These
tests cut a real bag at chosen bytes, as a kill would, and check that the recovery is an
ordinary bag (rosbags and ``mcap`` open it) holding exactly the first messages of the
original, cut at an instant every topic had reached.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.rosbag2 import Reader

from fcctl.logs import read_stage, write_stage
from fcctl.logs.recovery import partial_logs, recover_bag
from tests.logs.conftest import random_record

#: Big enough for several chunks of 1 MiB uncompressed (the writer's chunk size).
N_CONTROLLER, N_PLANT = 1500, 15000


@pytest.fixture(scope="module")
def whole(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A complete bag of a record several chunks long."""
    record = random_record(seed=3, n_c=N_CONTROLLER, n_p=N_PLANT)
    return write_stage(record, tmp_path_factory.mktemp("whole"), "4.3")


def _killed_writer(whole: Path, directory: Path, size: int | None) -> Path:
    """The staging directory a writer killed after `size` bytes of the bag leaves (None: it
    had created the staging directory, not yet the file)."""
    staging = directory / "4.3.k1ll3d_x.partial"
    (staging / "4.3").mkdir(parents=True)
    if size is not None:
        data = (whole / "4.3.mcap").read_bytes()[:size]
        (staging / "4.3" / "4.3.mcap").write_bytes(data)
    return staging


def _messages(bag: Path) -> list[tuple[str, int, bytes]]:
    with Reader(bag) as reader:
        return [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]


@pytest.mark.parametrize("fraction", [0.35, 0.6, 0.9])
def test_a_cut_bag_is_recovered_up_to_its_last_whole_chunk(
    whole: Path, tmp_path: Path, fraction: float
) -> None:
    size = (whole / "4.3.mcap").stat().st_size
    _killed_writer(whole, tmp_path, int(size * fraction))
    (partial,) = partial_logs(tmp_path)
    assert partial.name == "4.3"
    recovered = recover_bag(partial, tmp_path, "4.3.killed", stage="4.3", message="killed")
    assert recovered.path == tmp_path / "4.3.killed"

    original = _messages(whole)
    kept = _messages(recovered.path)
    assert kept == original[: len(kept)]  # the first messages, byte for byte
    # Everything but the chunk being filled when it was cut (and the instant it ended in).
    with open(whole / "4.3.mcap", "rb") as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes  # type: ignore[union-attr]
    per_chunk = len(original) / len(chunks)
    assert len(kept) > fraction * len(original) - 1.5 * per_chunk
    cut = original[len(kept)][1]  # the first instant left out ...
    assert all(t < cut for _, t, _ in kept)  # ... is left out for every topic
    assert recovered.last_time == kept[-1][1] / 1e9
    assert recovered.count == len(kept)
    assert recovered.stopped is not None

    with open(recovered.path / "4.3.killed.mcap", "rb") as stream:  # mcap's own reader
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count == len(kept)
        assert sum(1 for _ in reader.iter_messages()) == len(kept)

    record = read_stage(recovered.path)  # and fcctl's: consistent controller-rate rows
    assert (record.stage, record.status, record.message) == ("4.3", "killed", "killed")
    full = read_stage(whole)
    n_c, n_p = len(record.controller_time), len(record.plant_time)
    assert 0 < n_c < N_CONTROLLER and 0 < n_p < N_PLANT
    assert len(record.desired_pose) == len(record.reference_pose) == n_c
    np.testing.assert_array_equal(record.desired_pose, full.desired_pose[:n_c])
    np.testing.assert_array_equal(record.contact_wrench_tcp, full.contact_wrench_tcp[:n_p])
    assert record.joint_names == full.joint_names


def test_the_recovered_bag_has_the_topics_and_qos_of_the_writer(
    whole: Path, tmp_path: Path
) -> None:
    _killed_writer(whole, tmp_path, (whole / "4.3.mcap").stat().st_size // 2)
    (partial,) = partial_logs(tmp_path)
    recovered = recover_bag(partial, tmp_path, "4.3.killed", stage="4.3", message="m")
    assert recovered.path is not None
    with Reader(whole) as a, Reader(recovered.path) as b:
        assert [(c.topic, c.msgtype, c.digest) for c in a.connections] == [
            (c.topic, c.msgtype, c.digest) for c in b.connections
        ]
        assert [c.ext for c in a.connections] == [c.ext for c in b.connections]  # QoS
        counts = {c.topic: c.msgcount for c in b.connections}
        total = b.message_count
    assert counts == recovered.messages
    assert total == recovered.count


def _first_chunk_end(bag: Path) -> int:
    """The byte just after the first chunk record, from mcap's reading of the summary."""
    with open(bag / "4.3.mcap", "rb") as stream:
        first = make_reader(stream).get_summary().chunk_indexes[0]  # type: ignore[union-attr]
    return first.chunk_start_offset + first.chunk_length


@pytest.mark.parametrize("size", [None, 0, 8, 4096, "first chunk - 1"])
def test_a_writer_killed_before_its_first_whole_chunk_leaves_nothing_to_recover(
    whole: Path, tmp_path: Path, size: int | str | None
) -> None:
    if size == "first chunk - 1":
        size = _first_chunk_end(whole) - 1
    assert not isinstance(size, str)
    _killed_writer(whole, tmp_path, size)
    (partial,) = partial_logs(tmp_path)
    recovered = recover_bag(partial, tmp_path, "4.3.killed", stage="4.3", message="m")
    assert recovered.path is None and recovered.count == 0
    assert not (tmp_path / "4.3.killed").exists()


def test_a_whole_bag_left_in_its_staging_directory_is_recovered_whole(
    whole: Path, tmp_path: Path
) -> None:
    staging = tmp_path / "4.3.abc.partial"
    shutil.copytree(whole, staging / "4.3")  # killed between closing and renaming it
    (partial,) = partial_logs(tmp_path)
    recovered = recover_bag(partial, tmp_path, "4.3.killed", stage="4.3", message="m")
    assert recovered.stopped is None
    assert recovered.path is not None
    assert _messages(recovered.path) == _messages(whole)


def test_the_name_of_a_marked_stage_comes_back_from_its_staging_directory(
    tmp_path: Path,
) -> None:
    (tmp_path / "4.4.failed.q_9z.partial" / "4.4.failed").mkdir(parents=True)
    (tmp_path / "4.2.x.partial").mkdir()  # killed before the bag's directory was made
    found = {p.name: p.mcap for p in partial_logs(tmp_path)}
    assert found == {"4.4.failed": None, "4.2": None}
