"""The bulk MCAP writer and reader (fcctl/logs/mcap_file.py, mcap_metadata.py) against readers
and a writer that are not fcctl's: rosbags' Writer (the previous path, message by message) as
the reference for metadata.yaml and for what the file holds; rosbags' AnyReader, the `mcap`
package's reader with its ROS 2 decoder, and the summary as the MCAP spec defines it."""

from __future__ import annotations

import io
import struct
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer

from fcctl.logs import LogError, mcap_file, read_stage, typestore, write_stage
from fcctl.logs import reader as reader_module
from fcctl.logs.scene import Scene
from fcctl.logs.writer import (
    ROS_DISTRO,
    _encode,
    _EncodedTopic,
    custom_data,
    definition,
    encode_stage,
    offered_qos,
)
from fcctl.signals import OPTIONAL_GROUPS, StageRecord
from fcctl.status import FAILED

from .conftest import random_record
from .test_bag import assert_same_record
from .test_reader import assert_both_ways_agree, assert_identical


@pytest.fixture(scope="module")
def simulated() -> tuple[StageRecord, Scene]:
    """Stage 4.4 of the shipped point-surface experiment, 1.5 s, and its 3D scene."""
    from fcctl.config import load_experiment
    from fcctl.experiment.runner import run_stage
    from fcctl.experiment.scene import stage_scene

    config = load_experiment(None, ["controller.stage=4.4", "task.duration=1.5"]).config
    record = run_stage(config).record
    return record, stage_scene(config, record)


def rosbags_bag(
    encoded: list[_EncodedTopic], directory: Path, name: str, custom: dict[str, str]
) -> Path:
    """The bag as fcctl wrote it before the bulk writer: rosbags' Writer, version 9, MCAP,
    each topic with fcctl's definition, hash and QoS, one `write` per message in global time
    order (stable: equal stamps in topic order), ros_distro filled in metadata.yaml."""
    bag = directory / name
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        for key, value in custom.items():
            writer.set_custom_data(key, value)
        connections = []
        for e in encoded:
            msgdef, rihs01 = definition(e.msgtype)
            connections.append(
                writer.add_connection(
                    e.name,
                    e.msgtype,
                    msgdef=msgdef,
                    rihs01=rihs01,
                    offered_qos_profiles=list(offered_qos(e.name)),
                )
            )
        stamps = np.concatenate([e.stamps_ns for e in encoded])
        topic = np.concatenate([np.full(len(e.stamps_ns), i) for i, e in enumerate(encoded)])
        index = np.concatenate([np.arange(len(e.stamps_ns)) for e in encoded])
        for k in np.argsort(stamps, kind="stable").tolist():
            e = encoded[topic[k]]
            writer.write(connections[topic[k]], int(stamps[k]), e.messages.message(index[k]))
    metadata = bag / "metadata.yaml"
    text = metadata.read_text(encoding="utf-8")
    metadata.write_text(text.replace("ros_distro: rosbags", f"ros_distro: {ROS_DISTRO}"))
    return bag


def content(path: Path) -> list[Any]:
    """What the `mcap` package's reader hands out of a file, in log-time order (as
    benchmarks/log_digests.py --content digests it: independent of the order of the records
    in a chunk, which the spec leaves free)."""
    with path.open("rb") as stream:
        reader = make_reader(stream)
        held: list[Any] = [
            (
                channel.topic,
                channel.message_encoding,
                sorted(channel.metadata.items()),
                schema.name if schema else None,
                schema.encoding if schema else None,
                schema.data if schema else None,
                message.log_time,
                message.publish_time,
                message.data,
            )
            for schema, channel, message in reader.iter_messages(log_time_order=True)
        ]
        held += [(m.name, sorted(m.metadata.items())) for m in reader.iter_metadata()]
    return held


def _cases() -> dict[str, tuple[StageRecord, int]]:
    failed = random_record(seed=7, n_c=30, n_p=300)
    failed.status = FAILED
    failed.message = (  # folded by ruamel, quoted, with a quote, a colon and a line break
        "run failed: t = 0.5400 s: sensor deflection z: it's not finite — the integration "
        "diverged after the contact was declared at 'approach'; raise plant.substeps\nor "
        "lower the stiffness"
    )
    return {
        "all groups, decimated": (random_record(seed=1, groups=frozenset(OPTIONAL_GROUPS)), 3),
        "several chunks": (random_record(seed=2, n_c=600, n_p=6000), 1),
        "failed with a long message": (failed, 1),
        "no messages": (random_record(seed=3, n_c=0, n_p=0), 1),
    }


CASES = _cases()


@pytest.mark.parametrize("case", list(CASES))
def test_the_bag_is_what_rosbags_writer_made_of_it(case: str, tmp_path: Path) -> None:
    """metadata.yaml byte for byte, and every schema, channel, message and metadata record
    of the MCAP file, equal to rosbags' Writer's bag of the same messages."""
    record, decimation = CASES[case]
    bag = write_stage(record, tmp_path, "4.3.failed", plant_decimation=decimation)
    encoded = _encode(record, decimation, typestore())
    custom = custom_data(
        record.stage, record.status, record.message, decimation, record.joint_names
    )
    (tmp_path / "ref").mkdir()
    reference = rosbags_bag(encoded, tmp_path / "ref", "4.3.failed", custom)
    ours, theirs = (b / "metadata.yaml" for b in (bag, reference))
    assert ours.read_text(encoding="utf-8") == theirs.read_text(encoding="utf-8")
    assert ours.read_bytes() == theirs.read_bytes()
    mcap = "4.3.failed.mcap"
    assert content(bag / mcap) == content(reference / mcap)


def test_a_simulated_stage_with_its_scene_is_what_rosbags_writer_made_of_it(
    simulated: tuple[StageRecord, Scene], tmp_path: Path
) -> None:
    record, scene = simulated
    bag = write_stage(record, tmp_path, "4.4", scene=scene)
    encoded = encode_stage(record, 1, scene)
    custom = custom_data(record.stage, record.status, record.message, 1, record.joint_names)
    (tmp_path / "ref").mkdir()
    reference = rosbags_bag(encoded, tmp_path / "ref", "4.4", custom)
    assert (bag / "metadata.yaml").read_bytes() == (reference / "metadata.yaml").read_bytes()
    assert content(bag / "4.4.mcap") == content(reference / "4.4.mcap")
    # and it is smaller: compressed chunks against rosbags' uncompressed ones
    assert (bag / "4.4.mcap").stat().st_size < 0.6 * (reference / "4.4.mcap").stat().st_size


def test_rosbags_anyreader_deserializes_what_was_recorded(
    simulated: tuple[StageRecord, Scene], tmp_path: Path
) -> None:
    record, scene = simulated
    bag = write_stage(record, tmp_path, "4.4", scene=scene)
    got: dict[str, list[tuple[int, Any]]] = {}
    with AnyReader([bag]) as reader:  # the types from the schemas in the file
        for connection, stamp, raw in reader.messages():
            message = reader.deserialize(raw, connection.msgtype)
            got.setdefault(connection.topic, []).append((stamp, message))
    c_ns = np.rint(record.controller_time * 1e9).astype(np.int64)
    p_ns = np.rint(record.plant_time * 1e9).astype(np.int64)
    desired = got["/fcctl/desired_pose"]
    assert [s for s, _ in desired] == c_ns.tolist()
    for (stamp, m), row in zip(desired, record.desired_pose, strict=True):
        p, q = m.pose.position, m.pose.orientation
        assert (m.header.stamp.sec * 10**9 + m.header.stamp.nanosec) == stamp
        assert [p.x, p.y, p.z, q.x, q.y, q.z, q.w] == row.tolist()
    joints = got["/joint_states"]
    assert [s for s, _ in joints] == p_ns.tolist()
    for (_, m), position, effort in zip(
        joints, record.joint_position, record.joint_effort, strict=True
    ):
        assert list(m.name) == list(record.joint_names)
        assert m.position.tolist() == position.tolist() and m.effort.tolist() == effort.tolist()
    states = [m for _, m in got["/fcctl/controller/state"]]
    assert [m.delta for m in states] == record.delta.tolist()
    assert [m.phase for m in states] == record.phase.tolist()
    forces = [m.measured_wrench_tcp.force.z for m in states]
    assert forces == record.measured_wrench_tcp[:, 2].tolist()
    (description,) = [m for _, m in got["/robot_description"]]
    assert description.data == scene.description
    assert len(got["/tf"]) == len(scene.times)


def test_the_mcap_readers_ros2_decoder_decodes_every_topic(
    simulated: tuple[StageRecord, Scene], tmp_path: Path
) -> None:
    record, scene = simulated
    bag = write_stage(record, tmp_path, "4.4", scene=scene)
    counts: dict[str, int] = {}
    wrench_z, tf_frames = [], set()
    with (bag / "4.4.mcap").open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()], validate_crcs=True)
        for _, channel, message, decoded in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if hasattr(decoded, "header"):
                stamp = decoded.header.stamp
                assert stamp.sec * 10**9 + stamp.nanosec == message.log_time
            if channel.topic == "/fcctl/contact/wrench":
                wrench_z.append(decoded.wrench.force.z)
            if channel.topic == "/tf":
                tf_frames |= {t.child_frame_id for t in decoded.transforms}
    n_c, n_p = len(record.controller_time), len(record.plant_time)
    assert counts == {
        **dict.fromkeys(
            ["/fcctl/reference_pose", "/fcctl/desired_pose", "/fcctl/actual_pose"], n_c
        ),
        "/fcctl/tcp_pose": n_p,
        "/fcctl/sensor/deflection": n_c,
        "/fcctl/contact/wrench": n_p,
        "/fcctl/controller/state": n_c,
        "/joint_states": n_p,
        "/tf": len(scene.times),
        "/tf_static": 1,
        "/robot_description": 1,
    }
    assert wrench_z == record.contact_wrench_tcp[:, 2].tolist()
    assert tf_frames == {child for _, child in scene.frames}


def test_chunks_are_zstd_and_the_index_agrees_with_the_messages(tmp_path: Path) -> None:
    record = CASES["several chunks"][0]
    bag = write_stage(record, tmp_path, "s")
    with (bag / "s.mcap").open("rb") as stream:
        reader = make_reader(stream, validate_crcs=True)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        messages = [(c.id, m.log_time) for _, c, m in reader.iter_messages(log_time_order=False)]
    chunks = summary.chunk_indexes
    assert len(chunks) >= 3
    assert {c.compression for c in chunks} == {"zstd"}
    assert all(c.compressed_size < 0.9 * c.uncompressed_size for c in chunks)
    # every chunk ends with the record that takes it beyond 1 MiB, the last one excepted
    assert all(c.uncompressed_size > mcap_file.CHUNK_SIZE for c in chunks[:-1])
    assert all(c.uncompressed_size < mcap_file.CHUNK_SIZE + 2**12 for c in chunks)
    stats = summary.statistics
    times = [t for _, t in messages]
    assert stats.message_count == len(messages) == 5 * 600 + 3 * 6000
    assert (stats.message_start_time, stats.message_end_time) == (min(times), max(times))
    assert (stats.chunk_count, stats.schema_count) == (len(chunks), len(summary.schemas))
    assert stats.channel_count == len(summary.channels) == 8
    per_channel = {i: sum(1 for c, _ in messages if c == i) for i in summary.channels}
    assert stats.channel_message_counts == per_channel
    # chunk time bounds and message indexes: each chunk's messages, read through its index
    with (bag / "s.mcap").open("rb") as stream:
        reader = make_reader(stream)
        seen = 0
        for chunk in chunks:
            index_total = 0
            for channel_id, offset in chunk.message_index_offsets.items():
                stream.seek(offset)
                opcode, _, indexed, length = struct.unpack("<BQHI", stream.read(15))
                assert (opcode, indexed) == (0x07, channel_id)
                pairs = np.frombuffer(stream.read(length), "<u8").reshape(-1, 2)
                assert np.all(pairs[:, 0] >= chunk.message_start_time)
                assert np.all(pairs[:, 0] <= chunk.message_end_time)
                index_total += len(pairs)
            part = messages[seen : seen + index_total]
            seen += index_total
            assert min(t for _, t in part) == chunk.message_start_time
            assert max(t for _, t in part) == chunk.message_end_time
        assert seen == len(messages)


def _read_both(bag: Path, monkeypatch: pytest.MonkeyPatch) -> tuple[StageRecord, StageRecord]:
    """read_stage through the bulk MCAP reader (checked to be taken) and through rosbags."""
    calls: list[Any] = []
    bulk_read = reader_module.read_mcap

    def spy(path: Path, topics: Any) -> Any:
        calls.append(found := bulk_read(path, topics))
        return found

    with monkeypatch.context() as patch:
        patch.setattr(reader_module, "read_mcap", spy)
        fast = read_stage(bag)
    assert calls and calls[0] is not None  # the bulk path read it
    with monkeypatch.context() as patch:
        patch.setattr(reader_module, "read_mcap", lambda path, topics: None)
        general = read_stage(bag)
    return fast, general


def test_the_bulk_read_equals_the_rosbags_read(
    simulated: tuple[StageRecord, Scene], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    assert_both_ways_agree(_read_both, tmp_path, monkeypatch)
    stage, scene = simulated
    bag = write_stage(stage, tmp_path, "4.4", scene=scene)
    assert_identical(*_read_both(bag, monkeypatch))


def test_a_bag_of_rosbags_writer_is_read_in_bulk_too(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Another writer's layout (uncompressed, no CRCs, rosbags' chunking) of the same shape."""
    record = CASES["several chunks"][0]
    encoded = _encode(record, 1, typestore())
    custom = custom_data(record.stage, record.status, record.message, 1, record.joint_names)
    bag = rosbags_bag(encoded, tmp_path, "s", custom)
    fast, general = _read_both(bag, monkeypatch)
    assert_identical(fast, general)
    assert_same_record(fast, record)


def _cut(data: bytes) -> dict[str, bytes]:
    """Damaged copies of a whole file: cut short as a killed writer leaves it, or a byte
    flipped in each part of it."""
    summary_start = struct.unpack_from("<Q", data, len(data) - 8 - 29 + 9)[0]

    def flipped(at: int) -> bytes:
        return data[:at] + bytes([data[at] ^ 0x55]) + data[at + 1 :]

    cases: dict[str, bytes] = {
        "cut to its header": data[:40],
        "cut in half": data[: len(data) // 2],
        "cut before its summary": data[:summary_start],
        "cut by one byte": data[:-1],
        "a byte of the first chunk": flipped(200),
        "a byte of the middle": flipped(len(data) // 2),
        "a byte of the summary": flipped(summary_start + 20),
        "a byte of the footer": flipped(len(data) - 20),
    }
    if summary_start:  # the real file, not the one that names the cases
        summary = make_reader(io.BytesIO(data)).get_summary()
        assert summary is not None
        index = min(summary.chunk_indexes[1].message_index_offsets.values())
        cases["zeros in a message index"] = data[: index + 15] + bytes(64) + data[index + 79 :]
    return cases


@pytest.mark.parametrize("damage", [*_cut(b"\x00" * 200_000), "zeros in a message index"])
def test_a_cut_or_damaged_file_is_a_log_error_naming_it(damage: str, tmp_path: Path) -> None:
    bag = write_stage(CASES["several chunks"][0], tmp_path, "s")
    mcap = bag / "s.mcap"
    mcap.write_bytes(_cut(mcap.read_bytes())[damage])
    with pytest.raises(LogError) as error:
        read_stage(bag)
    assert str(bag) in str(error.value)
