"""Benchmark of the stage log writer and reader against the naive rosbags paths, same data.

Record the size of a 12 s run: n_c = 1200 controller cycles at 10 ms, n_p = 12000 plant steps
at 1 ms, 6 joints: 5 controller-rate topics × 1200 + 3 plant-rate topics × 12000, and the 3D
scene of the shipped point-surface config (`fcctl.experiment.scene`): /tf at 100 Hz (1200),
/tf_static and /robot_description once: 43 202 messages. Prints the median of 5 runs (after
one untimed warm-up) of `write_stage` with the scene (computing it included) and of the naive
path (rosbags message objects, `typestore.serialize_cdr` per message, `writer.write`), their
ratio, what computing the scene takes and `write_stage` without it (the signal topics alone),
how much of `write_stage` is the rosbags Writer itself; then the same for reading:
`read_stage` (bulk decoding) against deserializing every message with rosbags, and how much of
`read_stage` is rosbags' Reader handing out the raw messages.

Run: ``python benchmarks/bench_logs.py``.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.interfaces import Nodetype
from rosbags.rosbag2 import Reader, StoragePlugin, Writer

from fcctl.config import load_experiment
from fcctl.experiment.scene import stage_scene
from fcctl.logs import CONTROLLER_STATE, TOPICS, read_stage, typestore, write_stage
from fcctl.logs.scene import Scene
from fcctl.logs.writer import _encode, _encode_scene, _write_bag
from fcctl.signals import SIGNALS, StageRecord

REPEATS = 5
N_CONTROLLER, N_PLANT = 1200, 12000
JOINTS = tuple(f"a{i}" for i in range(1, 7))  # the shipped URDF's, for the scene's kinematics


def make_record(seed: int = 0) -> StageRecord:
    """Random but valid record of a 12 s stage (unit quaternions, increasing times)."""
    rng = np.random.default_rng(seed)
    record = StageRecord.allocate("4.4", JOINTS, N_CONTROLLER, N_PLANT)
    record.controller_time[:] = np.arange(N_CONTROLLER) * 0.010
    record.plant_time[:] = np.arange(N_PLANT) * 0.001

    def poses(*shape: int) -> np.ndarray:
        pose = rng.normal(size=(*shape, 7))
        pose[..., 3:] /= np.linalg.norm(pose[..., 3:], axis=-1, keepdims=True)
        return pose

    for name in ("reference_pose", "desired_pose", "actual_pose", "measured_deflection"):
        getattr(record, name)[:] = poses(N_CONTROLLER)
    record.tcp_pose[:] = poses(N_PLANT)
    record.deflection[:] = rng.normal(scale=1e-3, size=(N_PLANT, 6))
    for name in ("measured_wrench_tcp", "desired_wrench_tcp", "phi0", "measured_rotation_tcp"):
        getattr(record, name)[:] = rng.normal(size=getattr(record, name).shape)
    for name in ("contact_wrench_tcp", "joint_position", "joint_velocity", "joint_effort"):
        getattr(record, name)[:] = rng.normal(size=getattr(record, name).shape)
    record.saturated[:] = rng.random((N_CONTROLLER, 6)) < 0.1
    record.phase[:] = rng.integers(0, 3, N_CONTROLLER)
    record.contact_detected[:] = rng.random(N_CONTROLLER) < 0.5
    record.delta[:] = rng.random(N_CONTROLLER)
    return record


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


def read_raw(bag: Path) -> int:
    """Only the raw messages, as rosbags' Reader hands them out (read_stage's floor)."""
    with Reader(bag) as reader:
        return sum(1 for _ in reader.messages())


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
    record = make_record()
    config = load_experiment(None).config
    scene = stage_scene(config, record)
    messages = 5 * N_CONTROLLER + 3 * N_PLANT + len(scene.times) + 2
    typestore()  # created once per process; not part of either timing
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        (root / "fast").mkdir()
        (root / "naive").mkdir()
        (root / "writer").mkdir()
        (root / "signals").mkdir()
        fast = median_seconds(
            lambda d: write_stage(record, d, "stage", scene=stage_scene(config, record)),
            root / "fast",
        )
        signals = median_seconds(lambda d: write_stage(record, d, "stage"), root / "signals")
        scene_only = median_seconds(lambda _: stage_scene(config, record), root, fresh=False)
        naive = median_seconds(lambda d: write_naive(record, scene, d / "stage"), root / "naive")
        # Where write_stage's time goes: the same, minus checking and encoding.
        encoded = _encode(record, 1, typestore())
        encoded += _encode_scene(scene, encoded, typestore())
        writer = median_seconds(lambda d: _write_bag(d / "stage", encoded, {}), root / "writer")
        bag = root / "fast" / "run0" / "stage"
        read = median_seconds(lambda _: read_stage(bag), bag, fresh=False)
        naive_read = median_seconds(lambda _: read_naive(bag), bag, fresh=False)
        raw = median_seconds(lambda _: read_raw(bag), bag, fresh=False)
    print(f"messages per stage: {messages}")
    print(f"write_stage: median {fast:.4f} s of {REPEATS}, {messages / fast:,.0f} messages/s")
    print(f"naive path:  median {naive:.4f} s of {REPEATS}, {messages / naive:,.0f} messages/s")
    print(f"ratio naive / write_stage: {naive / fast:.1f}")
    print(
        f"of write_stage: computing the scene {scene_only:.4f} s; without the scene "
        f"(the signal topics alone, {messages - len(scene.times) - 2} messages) {signals:.4f} s"
    )
    print(
        f"of write_stage: writing the pre-encoded messages through rosbags' Writer "
        f"{writer:.4f} s ({messages / writer:,.0f} messages/s)"
    )
    print(f"read_stage:  median {read:.4f} s of {REPEATS}, {messages / read:,.0f} messages/s")
    print(
        f"naive read:  median {naive_read:.4f} s of {REPEATS}, "
        f"{messages / naive_read:,.0f} messages/s (rosbags deserialize per message)"
    )
    print(f"ratio naive read / read_stage: {naive_read / read:.1f}")
    print(f"of read_stage: rosbags' Reader handing out the raw messages {raw:.4f} s")


if __name__ == "__main__":
    main()
