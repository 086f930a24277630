"""Benchmark of the stage log writer and reader against the naive rosbags paths, on a real stage.

Simulates stage 4.4 of the shipped point-surface experiment once (12 s: 1200 controller cycles,
12 000 plant steps, 6 joints; 5 controller-rate topics × 1200 + 3 plant-rate topics × 12 000,
/tf at 100 Hz, /tf_static and /robot_description once: 43 202 messages), then prints the median
of 5 runs (after one untimed warm-up), in this process:

- writing: `write_stage` with the scene, computed from the record as `fcctl simulate` does,
  against the naive path (rosbags message objects, `typestore.serialize_cdr` and rosbags'
  `Writer.write` per message, uncompressed chunks), and their ratio; where `write_stage`'s time
  goes (the scene, encoding, the container) and what the `mcap` package's own `Writer` with
  zstd takes for the same pre-encoded messages;
- size: the stage's MCAP file against the naive path's (uncompressed chunks);
- reading: `read_stage` (bulk MCAP reading, bulk decoding) against deserializing every message
  with rosbags' AnyReader, their ratio, and `read_stage`'s rosbags fallback (rosbags' Reader
  handing out the raw messages, then the same bulk decoding);
- the size of every stage of the shipped experiment (none, 4.2, 4.3, 4.4, each simulated once)
  against the limit of 4·10⁶ bytes, what of it is message indexes, and the same stage in the
  previous layout (chunks interleaved by time, zstd level 1), with the MCAP part of the write
  (`write_bag`) in both layouts.

Run: ``python benchmarks/bench_logs.py``.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any
from unittest import mock

import numpy as np
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.highlevel import AnyReader
from rosbags.interfaces import Nodetype
from rosbags.rosbag2 import StoragePlugin, Writer

from fcctl.config import load_experiment
from fcctl.experiment.runner import run_stage
from fcctl.experiment.scene import stage_scene
from fcctl.logs import CONTROLLER_STATE, TOPICS, mcap_file, read_stage, typestore, write_stage
from fcctl.logs import reader as reader_module
from fcctl.logs.scene import Scene
from fcctl.logs.writer import custom_data, definition, encode_stage, write_bag
from fcctl.signals import CONTROLLER, PLANT, SIGNALS, TIME, StageRecord

REPEATS = 5


def write_naive(record: StageRecord, scene: Scene, bag: Path) -> None:
    """The straightforward path: one rosbags message object and serialize_cdr per message."""
    store = typestore()
    t = store.types
    Header, Time = t["std_msgs/msg/Header"], t["builtin_interfaces/msg/Time"]
    Pose, Point = t["geometry_msgs/msg/Pose"], t["geometry_msgs/msg/Point"]
    Quaternion, Vector3 = t["geometry_msgs/msg/Quaternion"], t["geometry_msgs/msg/Vector3"]
    Transform, Wrench = t["geometry_msgs/msg/Transform"], t["geometry_msgs/msg/Wrench"]
    PoseStamped, WrenchStamped = (
        t["geometry_msgs/msg/PoseStamped"],
        t["geometry_msgs/msg/WrenchStamped"],
    )
    TransformStamped, JointState = (
        t["geometry_msgs/msg/TransformStamped"],
        t["sensor_msgs/msg/JointState"],
    )
    TFMessage, ControllerState = t["tf2_msgs/msg/TFMessage"], t[CONTROLLER_STATE]

    def header(ns: int, frame: str) -> Any:
        return Header(Time(ns // 1_000_000_000, ns % 1_000_000_000), frame)

    def pose(p: np.ndarray) -> Any:
        return Pose(Point(*p[:3]), Quaternion(*p[3:]))

    def transform(p: np.ndarray) -> Any:
        return Transform(Vector3(*p[:3]), Quaternion(*p[3:]))

    def wrench(w: np.ndarray) -> Any:
        return Wrench(Vector3(*w[:3]), Vector3(*w[3:]))

    r = record
    # The ControllerState fields from the signal table, so that a new field needs no edit here.
    nested = dict(store.fielddefs[CONTROLLER_STATE][1])
    state_signals = [s for s in SIGNALS if s.topic == "/fcctl/controller/state"]

    def state_fields(i: int) -> dict[str, Any]:
        values = {}
        for signal in state_signals:
            assert signal.field is not None
            value = getattr(r, signal.name)[i]
            if nested[signal.field] == (Nodetype.NAME, "geometry_msgs/msg/Wrench"):
                value = wrench(value)
            elif value.ndim == 0:
                value = value.item()
            values[signal.field] = value
        return values

    c_ns = np.rint(r.controller_time * 1e9).astype(np.int64).tolist()
    p_ns = np.rint(r.plant_time * 1e9).astype(np.int64).tolist()
    builders: dict[str, tuple[list[int], Callable[[int, int], Any]]] = {
        "/fcctl/reference_pose": (
            c_ns,
            lambda i, s: PoseStamped(header(s, "world"), pose(r.reference_pose[i])),
        ),
        "/fcctl/desired_pose": (
            c_ns,
            lambda i, s: PoseStamped(header(s, "world"), pose(r.desired_pose[i])),
        ),
        "/fcctl/actual_pose": (
            c_ns,
            lambda i, s: PoseStamped(header(s, "world"), pose(r.actual_pose[i])),
        ),
        "/fcctl/tcp_pose": (
            p_ns,
            lambda i, s: PoseStamped(header(s, "world"), pose(r.tcp_pose[i])),
        ),
        "/fcctl/sensor/deflection": (
            c_ns,
            lambda i, s: TransformStamped(
                header(s, "sensor"), "sensor_moving", transform(r.measured_deflection[i])
            ),
        ),
        "/fcctl/contact/wrench": (
            p_ns,
            lambda i, s: WrenchStamped(header(s, "tcp"), wrench(r.contact_wrench_tcp[i])),
        ),
        "/fcctl/controller/state": (
            c_ns,
            lambda i, s: ControllerState(header=header(s, "tcp"), stage=r.stage, **state_fields(i)),
        ),
        "/joint_states": (
            p_ns,
            lambda i, s: JointState(
                header(s, "base"),
                list(r.joint_names),
                r.joint_position[i],
                r.joint_velocity[i],
                r.joint_effort[i],
            ),
        ),
        "/tf": (
            np.rint(scene.times * 1e9).astype(np.int64).tolist(),
            lambda i, s: TFMessage(
                [
                    TransformStamped(header(s, parent), child, transform(scene.poses[i, k]))
                    for k, (parent, child) in enumerate(scene.frames)
                ]
            ),
        ),
        "/tf_static": (
            [0],
            lambda i, s: TFMessage(
                [
                    TransformStamped(header(s, parent), child, transform(scene.static_poses[k]))
                    for k, (parent, child) in enumerate(scene.static_frames)
                ]
            ),
        ),
        "/robot_description": ([0], lambda i, s: t["std_msgs/msg/String"](scene.description)),
    }
    types = {topic.name: topic.msgtype for topic in TOPICS}
    types |= {"/tf": TFMessage.__msgtype__, "/tf_static": TFMessage.__msgtype__}
    types["/robot_description"] = "std_msgs/msg/String"
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        for name, msgtype in types.items():
            stamps, build = builders[name]
            connection = writer.add_connection(name, msgtype, typestore=store)
            for i, stamp in enumerate(stamps):
                writer.write(connection, stamp, store.serialize_cdr(build(i, stamp), msgtype))


def read_naive(bag: Path) -> int:
    """The straightforward read: every message deserialized into a rosbags object."""
    count = 0
    with AnyReader([bag], default_typestore=typestore()) as reader:
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            count += 1
    return count


def read_fallback(bag: Path) -> StageRecord:
    """`read_stage` through its general path: rosbags' Reader instead of the bulk MCAP read."""
    with mock.patch.object(reader_module, "read_mcap", return_value=None):
        return read_stage(bag)


def write_mcap_package(encoded: list[Any], path: Path) -> None:
    """The pre-encoded messages through the `mcap` package's Writer (zstd chunks), one
    `add_message` per message in global time order: the library writer considered first."""
    stamps = np.concatenate([e.stamps_ns for e in encoded])
    topic = np.concatenate([np.full(len(e.stamps_ns), i) for i, e in enumerate(encoded)])
    index = np.concatenate([np.arange(len(e.stamps_ns)) for e in encoded])
    order = np.argsort(stamps, kind="stable")
    with path.open("wb") as stream:
        writer = McapWriter(stream, compression=CompressionType.ZSTD)
        writer.start("ros2", "mcap")
        channels = []
        for e in encoded:
            msgdef = definition(e.msgtype)[0].encode()
            schema = writer.register_schema(e.msgtype, "ros2msg", msgdef)
            channels.append(writer.register_channel(e.name, "cdr", schema))
        for t, i, stamp in zip(
            topic[order].tolist(), index[order].tolist(), stamps[order].tolist(), strict=True
        ):
            writer.add_message(channels[t], stamp, encoded[t].messages.message(i), stamp)
        writer.finish()


@contextmanager
def previous_layout() -> Iterator[None]:
    """The writer as it was before a chunk held its records channel by channel: the chunks
    in time order throughout, zstd level 1 with its own match length."""
    with (
        mock.patch.object(mcap_file, "grouped", lambda ids, bounds: np.arange(len(ids))),
        mock.patch.object(mcap_file, "ZSTD_LEVEL", 1),
        mock.patch.object(mcap_file, "ZSTD_MIN_MATCH", 0),  # 0: the level's own
        mock.patch.object(mcap_file, "ZSTD_HASH_LOG", 0),
        mock.patch.object(mcap_file, "ZSTD_SEARCH_LOG", 0),
    ):
        yield


def stage_sizes(root: Path) -> None:
    """Bytes of each stage of the shipped experiment, now and in the previous layout."""
    limit = 4_000_000
    print(f"size of each stage of the shipped experiment (limit {limit:,} bytes):")
    largest = 0
    for stage in ("none", "4.2", "4.3", "4.4"):
        config = load_experiment(None, [f"controller.stage={stage}"]).config
        record = run_stage(config).record
        scene = stage_scene(config, record)
        encoded = encode_stage(record, 1, scene)
        custom = custom_data(record.stage, record.status, record.message, 1, record.joint_names)
        messages = sum(len(e.stamps_ns) for e in encoded)
        directory = root / f"sizes-{stage}"
        for layout in ("now", "then"):
            (directory / layout).mkdir(parents=True)

        def write(d: Path, encoded: list[Any] = encoded, custom: dict[str, str] = custom) -> None:
            write_bag(d / "s", encoded, custom)

        now = median_seconds(write, directory / "now")
        with previous_layout():
            then = median_seconds(write, directory / "then")
        size = (directory / "now" / "run0" / "s" / "s.mcap").stat().st_size
        before = (directory / "then" / "run0" / "s" / "s.mcap").stat().st_size
        largest = max(largest, size)
        print(
            f"  {stage:>4}: {size:,} bytes ({'within' if size <= limit else 'OVER'} the limit; "
            f"message indexes {16 * messages:,}); previous layout {before:,} bytes "
            f"({size / before:.3f} of it); write_bag {now:.4f} s, previous {then:.4f} s"
        )
    print(f"  largest {largest:,} bytes, {limit - largest:,} under the limit")


def median_seconds(action: Callable[[Path], object], root: Path, *, fresh: bool = True) -> float:
    """Median wall time [s] of REPEATS calls of `action`, after a warm-up; on fresh targets
    (new directories under `root`) unless `fresh` is False (the same `root` each time)."""
    times = []
    warm_up = root / "warm-up" if fresh else root
    warm_up.mkdir(exist_ok=not fresh)
    action(warm_up)  # first call: msgdef generation and caches, not timed
    for k in range(REPEATS):
        target = root / f"run{k}" if fresh else root
        target.mkdir(exist_ok=not fresh)
        start = time.perf_counter()
        action(target)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    loaded = load_experiment(None, ["controller.stage=4.4"])  # the shipped point-surface
    config = loaded.config
    record = run_stage(config).record
    scene = stage_scene(config, record)
    messages = sum(len(getattr(record, TIME[r])) * n for r, n in ((CONTROLLER, 5), (PLANT, 3)))
    messages += len(scene.times) + 2
    typestore()  # created once per process (cached); not part of any timing
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        for name in ("fast", "naive", "signals", "container", "mcap"):
            (root / name).mkdir()
        fast = median_seconds(
            lambda d: write_stage(record, d, "stage", scene=stage_scene(config, record)),
            root / "fast",
        )
        naive = median_seconds(lambda d: write_naive(record, scene, d / "stage"), root / "naive")
        scene_only = median_seconds(lambda _: stage_scene(config, record), root, fresh=False)

        def encode() -> list[Any]:
            return encode_stage(record, 1, scene)

        encoding = median_seconds(lambda _: encode(), root, fresh=False)
        encoded = encode()
        custom = custom_data(record.stage, record.status, record.message, 1, record.joint_names)
        container = median_seconds(
            lambda d: write_bag(d / "stage", encoded, custom), root / "container"
        )
        package = median_seconds(
            lambda d: write_mcap_package(encoded, d / "stage.mcap"), root / "mcap"
        )
        bag = root / "fast" / "run0" / "stage"
        size = (bag / "stage.mcap").stat().st_size
        naive_size = (root / "naive" / "run0" / "stage" / "stage.mcap").stat().st_size
        read = median_seconds(lambda _: read_stage(bag), bag, fresh=False)
        naive_read = median_seconds(lambda _: read_naive(bag), bag, fresh=False)
        fallback = median_seconds(lambda _: read_fallback(bag), bag, fresh=False)
    mib = 2**20
    print(f"stage 4.4 of {loaded.source}: {messages} messages, {REPEATS} runs, medians")
    print(f"write_stage:  {fast:.4f} s ({messages / fast:,.0f} messages/s), scene included")
    print(f"naive write:  {naive:.4f} s ({messages / naive:,.0f} messages/s)")
    print(f"ratio naive / write_stage: {naive / fast:.1f}")
    print(
        f"of write_stage: the scene {scene_only:.4f} s, encoding {encoding:.4f} s, "
        f"the MCAP file and metadata.yaml {container:.4f} s"
    )
    print(f"the mcap package's Writer (zstd), pre-encoded messages: {package:.4f} s")
    print(
        f"size: {size / mib:.2f} MiB ({size} bytes); naive (uncompressed chunks) "
        f"{naive_size / mib:.2f} MiB; ratio {naive_size / size:.2f}"
    )
    print(f"read_stage:   {read:.4f} s ({messages / read:,.0f} messages/s)")
    print(f"naive read:   {naive_read:.4f} s (rosbags AnyReader, deserialize per message)")
    print(f"ratio naive read / read_stage: {naive_read / read:.1f}")
    print(f"read_stage through rosbags' Reader (its fallback path): {fallback:.4f} s")
    with tempfile.TemporaryDirectory() as tmp:
        stage_sizes(Path(tmp))


if __name__ == "__main__":
    main()
