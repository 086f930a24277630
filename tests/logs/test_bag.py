"""Stage bags: written with write_stage, read back with rosbags and with the plain mcap reader."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from itertools import pairwise
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from fcctl.logs import (
    CONTROLLER_STATE,
    TOPICS,
    LogError,
    mcap_file,
    read_stage,
    read_topic,
    typestore,
    write_stage,
)
from fcctl.ports import PHASE_APPROACH, PHASE_CONTACT, PHASE_FREE, PHASE_TARE
from fcctl.signals import PLANT_RATE, SIGNALS, StageRecord

from .conftest import random_record

#: Arrays that are not logged (no topic carries the true sensor deflection).
NOT_LOGGED = {"deflection"}
TIMES = {"controller_time", "plant_time"}

FRAMES = {
    "/fcctl/reference_pose": ("world", None),
    "/fcctl/desired_pose": ("world", None),
    "/fcctl/actual_pose": ("world", None),
    "/fcctl/tcp_pose": ("world", None),
    "/fcctl/sensor/deflection": ("sensor", "sensor_moving"),
    "/fcctl/contact/wrench": ("tcp", None),
    "/fcctl/controller/state": ("tcp", None),
    "/joint_states": ("base", None),
}


def assert_same_record(read: StageRecord, written: StageRecord, plant_decimation: int = 1) -> None:
    """Exactly equal payloads (NaN equal to NaN), times within 1 ns, same metadata."""
    assert (read.stage, read.status, read.message) == (
        written.stage,
        written.status,
        written.message,
    )
    assert read.joint_names == written.joint_names
    every = slice(None, None, plant_decimation)
    for signal in SIGNALS:
        name = signal.name
        want = getattr(written, name)
        if name in NOT_LOGGED:
            continue
        if name in PLANT_RATE:
            want = want[every]
        got = getattr(read, name)
        assert got.shape == want.shape, name
        assert got.dtype == want.dtype, name
        if name in TIMES:
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-9, err_msg=name)
        else:
            np.testing.assert_array_equal(got, want, err_msg=name, strict=True)


# -- (a) round trip -------------------------------------------------------------------------


def test_round_trip_through_rosbags_restores_every_logged_array(
    record: StageRecord, tmp_path: Path
) -> None:
    bag = write_stage(record, tmp_path, "4.3")
    assert bag == tmp_path / "4.3"
    assert sorted(p.name for p in bag.iterdir()) == ["4.3.mcap", "metadata.yaml"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["4.3"]  # no staging left behind
    read = read_stage(bag)
    assert_same_record(read, record)
    # the true deflection has no topic: it comes back as NaN of the plant-rate shape
    assert read.deflection.shape == record.deflection.shape
    assert np.isnan(read.deflection).all()


def test_round_trip_of_a_failed_run_keeps_non_finite_values_and_the_message(
    failed_record: StageRecord, tmp_path: Path
) -> None:
    assert_same_record(read_stage(write_stage(failed_record, tmp_path, "none")), failed_record)


def test_round_trip_of_an_empty_stage(tmp_path: Path) -> None:
    record = random_record(n_c=0, n_p=0)
    read = read_stage(write_stage(record, tmp_path, "empty"))
    assert_same_record(read, record)
    assert read.joint_names == record.joint_names  # from custom_data, no JointState to read


def test_every_message_has_header_stamp_equal_to_log_time_and_its_frames(
    record: StageRecord, tmp_path: Path
) -> None:
    bag = write_stage(record, tmp_path, "stage")
    for topic, (frame, child) in FRAMES.items():
        times, messages = read_topic(bag, topic)
        stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in messages]
        assert stamps == times.tolist(), topic
        assert {m.header.frame_id for m in messages} == {frame}, topic
        if child is not None:
            assert {m.child_frame_id for m in messages} == {child}, topic
    _, states = read_topic(bag, "/fcctl/controller/state")
    assert {s.stage for s in states} == {record.stage}


def test_stamps_are_simulation_time_rounded_to_the_nearest_ns(tmp_path: Path) -> None:
    record = random_record(n_c=3, n_p=3)
    record.controller_time[:] = [0.0, 1.0000000004, 2.9999999996]
    record.plant_time[:] = [1e-9, 0.0015, 2147483646.5]  # last: near the int32 limit
    bag = write_stage(record, tmp_path, "s")
    assert read_topic(bag, "/fcctl/controller/state")[0].tolist() == [
        0,
        1_000_000_000,
        3_000_000_000,
    ]
    assert read_topic(bag, "/joint_states")[0].tolist() == [1, 1_500_000, 2_147_483_646_500_000_000]


def test_chunks_are_slices_of_time_with_their_records_channel_by_channel(
    tmp_path: Path,
) -> None:
    """The layout the writer promises (fcctl.logs.mcap_file): the messages sorted by time, equal
    times in channel order, cut into chunks; in a chunk, channel after channel, each channel's
    records in time order. Read in log-time order, that is the global time order again."""
    record = random_record(seed=2, n_c=600, n_p=6000)  # several chunks
    bag = write_stage(record, tmp_path, "s")
    with (bag / "s.mcap").open("rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary is not None
        in_file = [(c.id, m.log_time) for _, c, m in reader.iter_messages(log_time_order=False)]
        in_time = [(c.id, m.log_time) for _, c, m in reader.iter_messages(log_time_order=True)]
    assert in_time == sorted(in_file, key=lambda m: (m[1], m[0]))  # ties in channel order
    chunks = summary.chunk_indexes
    assert len(chunks) >= 3
    seen = 0
    for before, after in pairwise(chunks):
        assert before.message_end_time <= after.message_start_time  # slices of time
    for chunk in chunks:
        count = sum(1 for _ in chunk.message_index_offsets)  # channels in the chunk
        mine = in_file[seen : seen + sum(_chunk_counts(bag, chunk).values())]
        seen += len(mine)
        ids = [i for i, _ in mine]
        assert ids == sorted(ids) and len(set(ids)) == count  # channel by channel
        for channel in set(ids):
            times = [t for i, t in mine if i == channel]
            assert times == sorted(times)
            assert min(times) >= chunk.message_start_time
            assert max(times) <= chunk.message_end_time
    assert seen == len(in_file)
    # the file is no longer in time order as a whole: the layout is what the test checks
    assert [t for _, t in in_file] != sorted(t for _, t in in_file)


def _chunk_counts(bag: Path, chunk: Any) -> dict[int, int]:
    """Messages per channel in a chunk, from its message index records."""
    counts = {}
    with (bag / "s.mcap").open("rb") as stream:
        for channel_id, offset in chunk.message_index_offsets.items():
            stream.seek(offset + 1 + 8 + 2)
            counts[channel_id] = int.from_bytes(stream.read(4), "little") // 16
    return counts


def test_custom_data_holds_stage_status_message_and_decimation(
    failed_record: StageRecord, tmp_path: Path
) -> None:
    bag = write_stage(failed_record, tmp_path, "none", plant_decimation=4)
    with AnyReader([bag]) as reader:
        custom = reader.readers[0].storage.metadata.custom  # rosbags has no public accessor
    assert custom == {
        "fcctl.log_format": "1",
        "fcctl.stage": failed_record.stage,
        "fcctl.status": "failed",
        "fcctl.message": failed_record.message,
        "fcctl.plant_decimation": "4",
        "fcctl.joint_names": json.dumps(list(failed_record.joint_names)),
    }


def test_the_bag_is_self_describing(record: StageRecord, tmp_path: Path) -> None:
    """A reader without fcctl's typestore decodes ControllerState from the embedded schema."""
    bag = write_stage(record, tmp_path, "s")
    with AnyReader([bag]) as reader:  # no default_typestore
        (connection,) = [c for c in reader.connections if c.topic == "/fcctl/controller/state"]
        assert connection.msgtype == CONTROLLER_STATE
        first = next(reader.messages(connections=[connection]))
        state = reader.deserialize(first[2], CONTROLLER_STATE)
    assert state.delta == record.delta[0]
    assert list(state.saturated) == record.saturated[0].tolist()
    assert (state.PHASE_TARE, state.PHASE_FREE, state.PHASE_APPROACH, state.PHASE_CONTACT) == (
        PHASE_TARE,
        PHASE_FREE,
        PHASE_APPROACH,
        PHASE_CONTACT,
    )


def test_typestore_is_created_once_and_knows_the_controller_state() -> None:
    assert typestore() is typestore()
    names = [name for name, _ in typestore().fielddefs[CONTROLLER_STATE][1]]
    assert names == [
        "header",
        "stage",
        "phase",
        "contact_detected",
        "delta",
        "phi0",
        "measured_rotation_tcp",
        "condition_torque",
        "condition_orientation",
        "object_rotation",
        "object_rotation_std",
        "measured_wrench_tcp",
        "desired_wrench_tcp",
        "saturated",
    ]


# -- (c) plain mcap reader ------------------------------------------------------------------


def test_plain_mcap_reader_sees_ros2_profile_cdr_ros2msg_and_the_counts(
    record: StageRecord, tmp_path: Path
) -> None:
    bag = write_stage(record, tmp_path, "4.3")
    n_c, n_p = len(record.controller_time), len(record.plant_time)
    with (bag / "4.3.mcap").open("rb") as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary is not None
        counted: dict[str, int] = {}
        for _, channel, _ in reader.iter_messages():
            counted[channel.topic] = counted.get(channel.topic, 0) + 1
    channels = {c.topic: c for c in summary.channels.values()}
    assert sorted(channels) == sorted(t.name for t in TOPICS)
    for topic in TOPICS:
        channel = channels[topic.name]
        schema = summary.schemas[channel.schema_id]
        assert channel.message_encoding == "cdr"
        assert schema.encoding == "ros2msg"
        assert schema.name == topic.msgtype
        assert counted[topic.name] == (n_p if topic.plant_rate else n_c), topic.name
        assert summary.statistics.channel_message_counts[channel.id] == counted[topic.name]
    state_schema = next(s for s in summary.schemas.values() if s.name == CONTROLLER_STATE)
    assert b"float64[3] phi0" in state_schema.data
    assert b"uint8 PHASE_CONTACT=3" in state_schema.data


# -- (d) determinism ------------------------------------------------------------------------


def _digests(bag: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(bag.iterdir())}


def test_same_record_gives_byte_identical_files(tmp_path: Path) -> None:
    first = write_stage(random_record(seed=3), tmp_path / _mkdir(tmp_path, "a"), "stage")
    second = write_stage(random_record(seed=3), tmp_path / _mkdir(tmp_path, "b"), "stage")
    assert _digests(first) == _digests(second)
    other = write_stage(random_record(seed=4), tmp_path / _mkdir(tmp_path, "c"), "stage")
    assert _digests(other)["stage.mcap"] != _digests(first)["stage.mcap"]  # the check can fail


def test_same_record_gives_identical_files_across_processes(tmp_path: Path) -> None:
    """No hash-seed or process dependence (set order, ids): two interpreters, same bytes."""
    script = (
        "import sys; from pathlib import Path; sys.path.insert(0, sys.argv[2]);"
        "from tests.logs.conftest import random_record; from fcctl.logs import write_stage;"
        "write_stage(random_record(seed=3), Path(sys.argv[1]), 'stage')"
    )
    repo = Path(__file__).resolve().parents[2]
    bags = []
    for seed in ("1", "2"):
        directory = tmp_path / seed
        directory.mkdir()
        env = {**os.environ, "PYTHONHASHSEED": seed}
        subprocess.run(
            [sys.executable, "-c", script, str(directory), str(repo)], env=env, check=True
        )
        bags.append(directory / "stage")
    assert _digests(bags[0]) == _digests(bags[1])


def _mkdir(root: Path, name: str) -> str:
    (root / name).mkdir()
    return name


# -- (e) decimation -------------------------------------------------------------------------


@pytest.mark.parametrize("plant_decimation", [1, 3, 10, 1200, 5000])
def test_decimation_keeps_every_kth_plant_sample(
    record: StageRecord, tmp_path: Path, plant_decimation: int
) -> None:
    bag = write_stage(record, tmp_path, "s", plant_decimation=plant_decimation)
    read = read_stage(bag)
    assert_same_record(read, record, plant_decimation)
    expected = -(-len(record.plant_time) // plant_decimation)  # ceil: the first is kept
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    for topic in TOPICS:
        want = expected if topic.plant_rate else len(record.controller_time)
        assert counts[topic.name] == want, topic.name


# -- (f) bad input --------------------------------------------------------------------------


def test_existing_target_is_refused_and_left_untouched(record: StageRecord, tmp_path: Path) -> None:
    (tmp_path / "4.3").mkdir()
    (tmp_path / "4.3" / "mine.txt").write_text("keep")
    with pytest.raises(LogError) as error:
        write_stage(record, tmp_path, "4.3")
    assert str(error.value) == f"{tmp_path / '4.3'} exists already; not overwriting it"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["4.3"]
    assert (tmp_path / "4.3" / "mine.txt").read_text() == "keep"


def test_second_write_of_the_same_stage_is_refused(record: StageRecord, tmp_path: Path) -> None:
    write_stage(record, tmp_path, "s")
    with pytest.raises(LogError, match="exists already; not overwriting it"):
        write_stage(record, tmp_path, "s")


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("", "bag name must be a single path component, got ''"),
        ("a/b", "bag name must be a single path component, got 'a/b'"),
        ("..", "bag name must be a single path component, got '..'"),
    ],
)
def test_bad_bag_name_is_refused(
    record: StageRecord, tmp_path: Path, name: str, message: str
) -> None:
    with pytest.raises(LogError) as error:
        write_stage(record, tmp_path, name)
    assert str(error.value) == message


def test_missing_directory_is_refused(record: StageRecord, tmp_path: Path) -> None:
    with pytest.raises(LogError) as error:
        write_stage(record, tmp_path / "nope", "s")
    assert str(error.value) == f"{tmp_path / 'nope'} is not an existing directory"


@pytest.mark.parametrize("plant_decimation", [0, -1, 1.5, True])
def test_bad_decimation_is_refused(
    record: StageRecord, tmp_path: Path, plant_decimation: Any
) -> None:
    with pytest.raises(LogError) as error:
        write_stage(record, tmp_path, "s", plant_decimation=plant_decimation)
    assert str(error.value) == (
        f"plant_decimation must be an integer >= 1, got {plant_decimation!r}"
    )
    assert list(tmp_path.iterdir()) == []


def _break(record: StageRecord, change: str) -> StageRecord:
    if change == "short tcp_pose":
        record.tcp_pose = record.tcp_pose[:-1]
    elif change == "wide delta":
        record.delta = np.zeros((len(record.delta), 2))
    elif change == "joints":
        record.joint_position = record.joint_position[:, :5]
    elif change == "float saturated":
        record.saturated = record.saturated.astype(float)
    elif change == "phase 300":
        record.phase = np.full(len(record.phase), 300)
    elif change == "backwards time":
        record.controller_time[5] = record.controller_time[4] - 1e-3
    elif change == "nan time":
        record.plant_time[-1] = np.nan
    elif change == "negative time":
        record.controller_time[0] = -0.01
    return record


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            "short tcp_pose",
            "StageRecord.tcp_pose has 1199 rows but plant_time has 1200 (plant rate)",
        ),
        ("wide delta", "StageRecord.delta has shape (120, 2), expected (n)"),
        ("joints", "StageRecord.joint_position has shape (1200, 5), expected (n, 6)"),
        ("float saturated", "StageRecord.saturated must be bool, got float64"),
        ("phase 300", "StageRecord.phase must hold integers in [0, 255] (PHASE_* constants)"),
        ("backwards time", "StageRecord.controller_time must be non-decreasing"),
        ("nan time", "StageRecord.plant_time holds non-finite times"),
        ("negative time", "StageRecord.controller_time must lie in [0, 2147483647] s"),
    ],
)
def test_bad_record_is_refused_naming_the_field(
    record: StageRecord, tmp_path: Path, change: str, message: str
) -> None:
    with pytest.raises(LogError) as error:
        write_stage(_break(record, change), tmp_path, "s")
    assert str(error.value) == message
    assert list(tmp_path.iterdir()) == []


class _FailingFile:
    """A file whose writes fail part of the way through (a full disk) or are interrupted."""

    def __init__(self, path: Path, mode: str, error: BaseException) -> None:
        self._file = open(path, mode)  # noqa: SIM115 (closed in __exit__)
        self._error = error
        self._writes = 0

    def __enter__(self) -> _FailingFile:
        return self

    def __exit__(self, *exc: object) -> None:
        self._file.close()

    def write(self, data: bytes) -> int:
        self._writes += 1
        if self._writes == 4:  # the header and the first chunk are on the disk
            raise self._error
        return self._file.write(data)


def test_failure_mid_write_leaves_no_bag_and_no_staging(
    record: StageRecord, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    opened: list[Path] = []

    def full_disk(path: Path, mode: str) -> _FailingFile:
        opened.append(path)
        return _FailingFile(path, mode, OSError(28, "No space left on device"))

    monkeypatch.setattr(mcap_file, "open", full_disk, raising=False)
    with pytest.raises(LogError) as error:
        write_stage(record, tmp_path, "s")
    assert [p.name for p in opened] == ["s.mcap"]
    assert str(error.value).startswith(f"writing the bag {tmp_path / 's'} failed: ")
    assert "No space left on device" in str(error.value)
    assert list(tmp_path.iterdir()) == []


def test_interrupt_mid_write_leaves_no_bag_and_is_not_swallowed(
    record: StageRecord, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def interrupted(path: Path, mode: str) -> _FailingFile:
        return _FailingFile(path, mode, KeyboardInterrupt())

    monkeypatch.setattr(mcap_file, "open", interrupted, raising=False)
    with pytest.raises(KeyboardInterrupt):
        write_stage(record, tmp_path, "s")
    assert list(tmp_path.iterdir()) == []


def test_reading_something_that_is_not_a_stage_bag_is_refused(
    record: StageRecord, tmp_path: Path
) -> None:
    with pytest.raises(LogError, match="cannot read the bag metadata"):
        read_stage(tmp_path)
    bag = write_stage(record, tmp_path, "s")
    with pytest.raises(LogError, match=r"no topic /nope in the bag"):
        read_topic(bag, "/nope")
    (bag / "s.mcap").write_bytes(b"\x89MCAP0\r\nbroken")
    with pytest.raises(LogError, match="cannot read the bag"):
        read_stage(bag)
