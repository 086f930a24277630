"""One stage of a run as a rosbag2 directory (MCAP storage, CDR, ros2msg schemas), and back.

`write_stage` encodes every topic in bulk (`fcctl.logs.cdr`) and writes the messages through
the rosbags `Writer` in one pass, in global time order. `read_stage` reads such a bag with
rosbags' `AnyReader` into a `StageRecord`. Topics, types, rates and frames are DESIGN.md §5;
timestamps are simulation time in ns, and every message's header stamp equals its log time.

A failed write leaves no directory at the target: the bag is written into a fresh staging
directory ``<directory>/<name>.<random>.partial/<name>/`` (so that the MCAP file inside is
already called ``<name>.mcap``), moved to ``<directory>/<name>`` once it is complete, and the
staging directory is deleted on any error. A process killed mid-write leaves only the
``*.partial`` directory behind.
"""

from __future__ import annotations

import gc
import json
import shutil
import tempfile
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager, suppress
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.rosbag2 import ReaderError, StoragePlugin, Writer, WriterError
from ruamel.yaml import YAML, YAMLError

from fcctl.experiment.record import OPTIONAL_GROUPS, PLANT_RATE, TF_CHAIN, StageRecord
from fcctl.logs.cdr import CdrLayout, EncodedMessages
from fcctl.logs.errors import LogError
from fcctl.logs.types import (
    CONTROLLER_STATE,
    IMPEDANCE_STATE,
    INTERFACE_STATE,
    OBJECT_TRACKING,
    typestore,
)

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

#: Version of the topic layout below, stored as custom_data ``fcctl.log_format``.
LOG_FORMAT = "1"

POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
TRANSFORM_STAMPED = "geometry_msgs/msg/TransformStamped"
WRENCH_STAMPED = "geometry_msgs/msg/WrenchStamped"
JOINT_STATE = "sensor_msgs/msg/JointState"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"

#: Frame ids of the logged topics (DESIGN.md §5).
WORLD_FRAME, BASE_FRAME, SENSOR_FRAME, SENSOR_MOVING_FRAME, TCP_FRAME = (
    "world",
    "base",
    "sensor",
    "sensor_moving",
    "tcp",
)
REFERENCE_FRAME = "reference"  # the programmed tcp pose x_r (§2.2's system r)


@dataclass(frozen=True)
class Topic:
    """One logged topic.

    Attributes:
        name: topic name.
        msgtype: ROS 2 message type.
        plant_rate: True for plant-rate topics (decimated by `plant_decimation`),
            False for controller-rate topics.
    """

    name: str
    msgtype: str
    plant_rate: bool


#: Every topic of a stage bag, in the order of the bag's connections.
TOPICS = (
    Topic("/fcctl/reference_pose", POSE_STAMPED, plant_rate=False),
    Topic("/fcctl/desired_pose", POSE_STAMPED, plant_rate=False),
    Topic("/fcctl/actual_pose", POSE_STAMPED, plant_rate=False),
    Topic("/fcctl/tcp_pose", POSE_STAMPED, plant_rate=True),
    Topic("/fcctl/sensor/deflection", TRANSFORM_STAMPED, plant_rate=False),
    Topic("/fcctl/contact/wrench", WRENCH_STAMPED, plant_rate=True),
    Topic("/fcctl/controller/state", CONTROLLER_STATE, plant_rate=False),
    Topic("/joint_states", JOINT_STATE, plant_rate=True),
    Topic("/tf", TF_MESSAGE, plant_rate=False),
)

#: §2 topics, by record group (`fcctl.experiment.record.OPTIONAL_GROUPS`): written after
#: `TOPICS` only when the stage recorded the group, i.e. when its feature was configured.
OPTIONAL_TOPICS: dict[str, tuple[Topic, ...]] = {
    "interface": (Topic("/fcctl/interface/state", INTERFACE_STATE, plant_rate=False),),
    "object": (Topic("/fcctl/object/pose", POSE_STAMPED, plant_rate=True),),
    "tracking": (Topic("/fcctl/object/tracking", OBJECT_TRACKING, plant_rate=False),),
    "impedance": (Topic("/fcctl/impedance/state", IMPEDANCE_STATE, plant_rate=False),),
    "feedforward": (
        Topic("/fcctl/robot/feedforward_wrench", WRENCH_STAMPED, plant_rate=False),
        Topic("/fcctl/robot/feedforward_torque", JOINT_STATE, plant_rate=False),
    ),
}

#: Keys of the bag's custom_data (metadata.yaml); all values are strings.
KEY_STAGE, KEY_STATUS, KEY_MESSAGE = "fcctl.stage", "fcctl.status", "fcctl.message"
KEY_DECIMATION, KEY_JOINT_NAMES, KEY_FORMAT = (
    "fcctl.plant_decimation",
    "fcctl.joint_names",
    "fcctl.log_format",
)

_XYZ = ("x", "y", "z")
_XYZW = ("x", "y", "z", "w")
# Highest stamp a builtin_interfaces/Time holds (int32 seconds).
_MAX_TIME = float(2**31 - 1)

# Per-message trailing shape of every StageRecord array that is logged; `None` = n_joints.
_SHAPES: dict[str, tuple[int | None, ...]] = {
    "controller_time": (),
    "reference_pose": (7,),
    "desired_pose": (7,),
    "actual_pose": (7,),
    "measured_deflection": (7,),
    "saturated": (6,),
    "measured_wrench_tcp": (6,),
    "desired_wrench_tcp": (6,),
    "phase": (),
    "contact_detected": (),
    "delta": (),
    "phi0": (3,),
    "measured_rotation_tcp": (3,),
    "condition_torque": (),
    "condition_orientation": (),
    "object_rotation": (3,),
    "object_rotation_std": (),
    "tf": (len(TF_CHAIN), 7),
    "plant_time": (),
    "tcp_pose": (7,),
    "contact_wrench_tcp": (6,),
    "joint_position": (None,),
    "joint_velocity": (None,),
    "joint_effort": (None,),
}
_BOOL_FIELDS = ("saturated", "contact_detected", "starved")
_OPTIONAL_SHAPES: dict[str, tuple[int | None, ...]] = {
    "packet_status": (),
    "segment_age": (),
    "starved": (),
    "object_pose": (7,),
    "object_measured": (3,),
    "object_measurement_age": (),
    "object_estimate": (3,),
    "object_velocity_estimate": (3,),
    "explicit_modification": (6,),
    "impedance_modification": (6,),
    "nominal_wrench_tcp": (6,),
    "feedforward_wrench": (6,),
    "feedforward_torque": (None,),
}


# -- writing --------------------------------------------------------------------------------


def write_stage(
    record: StageRecord,
    directory: Path,
    name: str,
    *,
    plant_decimation: int = 1,
) -> Path:
    """Write one stage as the rosbag2 directory ``directory/name`` (metadata.yaml + name.mcap).

    Topics and frames are those of `TOPICS` (DESIGN.md §5). Poses are in frame ``world``, the
    measured deflection ˢT_s' in ``sensor`` (child ``sensor_moving``), the contact wrench and
    the controller state in ``tcp``, joint states in ``base``; ``/tf`` carries the transforms
    of `TF_CHAIN`. Log time and header stamp of every message are the simulation time [ns],
    rounded to the nearest ns. ``record.deflection`` (the true sensor deflection) is not
    logged. The stage name, status, message, joint names and the decimation are stored in the
    bag's custom_data (``fcctl.stage``, ...).

    Args:
        record: the stage's arrays; times in s, non-negative, finite and non-decreasing.
        directory: existing directory that receives the bag, e.g. the run directory.
        name: name of the bag directory and of its MCAP file, a single path component.
        plant_decimation: keep every k-th plant-rate sample (1 keeps all), starting with the
            first.

    Returns:
        The bag directory ``directory/name``.

    Raises:
        LogError: bad arguments or record (with the offending field), an existing target,
            or a failure of the writer or the file system; no directory is left at the
            target in that case.
    """
    if (
        isinstance(plant_decimation, bool)
        or not isinstance(plant_decimation, int | np.integer)
        or plant_decimation < 1
    ):
        raise LogError(f"plant_decimation must be an integer >= 1, got {plant_decimation!r}")
    directory = Path(directory)
    target = _target(directory, name)
    encoded = _encode(record, int(plant_decimation), typestore())

    try:
        staging = Path(tempfile.mkdtemp(prefix=f"{name}.", suffix=".partial", dir=directory))
    except OSError as exc:
        raise LogError(f"cannot write a bag into {directory}: {exc}") from exc
    try:
        bag = staging / name
        _write_bag(bag, encoded, _custom_data(record, int(plant_decimation)))
        if target.exists() or target.is_symlink():
            raise LogError(f"{target} appeared while writing; not overwriting it")
        bag.rename(target)
    except (OSError, WriterError) as exc:
        shutil.rmtree(staging, ignore_errors=True)
        raise LogError(f"writing the bag {target} failed: {exc}") from exc
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    with suppress(OSError):  # an empty staging directory left behind is harmless
        staging.rmdir()
    return target


def _target(directory: Path, name: str) -> Path:
    if not isinstance(name, str) or not name or name in {".", ".."} or Path(name).name != name:
        raise LogError(f"bag name must be a single path component, got {name!r}")
    if not directory.is_dir():
        raise LogError(f"{directory} is not an existing directory")
    target = directory / name
    if target.exists() or target.is_symlink():
        raise LogError(f"{target} exists already; not overwriting it")
    return target


def _custom_data(record: StageRecord, plant_decimation: int) -> dict[str, str]:
    return {
        KEY_FORMAT: LOG_FORMAT,
        KEY_STAGE: record.stage,
        KEY_STATUS: record.status,
        KEY_MESSAGE: record.message,
        KEY_DECIMATION: str(plant_decimation),
        KEY_JOINT_NAMES: json.dumps(list(record.joint_names)),
    }


@dataclass(frozen=True)
class _EncodedTopic:
    topic: Topic
    stamps_ns: np.ndarray
    messages: EncodedMessages


def _write_bag(bag: Path, encoded: Sequence[_EncodedTopic], custom_data: dict[str, str]) -> None:
    """Write all messages through the rosbags Writer, merged into global time order."""
    stamps = np.concatenate([e.stamps_ns for e in encoded])
    topic_index = np.concatenate(
        [np.full(len(e.stamps_ns), i, dtype=np.int64) for i, e in enumerate(encoded)]
    )
    bases = np.cumsum([0] + [len(e.messages.data) for e in encoded[:-1]])
    starts = np.concatenate(
        [e.messages.offsets[:-1] + b for e, b in zip(encoded, bases, strict=True)]
    )
    ends = np.concatenate([e.messages.offsets[1:] + b for e, b in zip(encoded, bases, strict=True)])
    data = memoryview(b"".join(e.messages.data for e in encoded))
    # Stable sort of sorted runs: equal stamps keep topic order, each topic its own order.
    order = np.argsort(stamps, kind="stable")

    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        for key, value in custom_data.items():
            writer.set_custom_data(key, value)
        connections = []
        for e in encoded:
            msgdef, rihs01 = _definition(e.topic.msgtype)
            connections.append(
                writer.add_connection(e.topic.name, e.topic.msgtype, msgdef=msgdef, rihs01=rihs01)
            )
        ordered = [connections[i] for i in topic_index[order].tolist()]
        write = writer.write
        with _gc_paused():
            for connection, stamp, start, end in zip(
                ordered,
                stamps[order].tolist(),
                starts[order].tolist(),
                ends[order].tolist(),
                strict=True,
            ):
                write(connection, stamp, data[start:end])


@contextmanager
def _gc_paused() -> Iterator[None]:
    """Pause the cyclic garbage collector, restoring its previous state afterwards.

    The writer allocates a few small acyclic objects per message (~200 k per 12 s stage);
    they trigger collections that traverse the whole heap of the simulation process and find
    nothing. Pausing saves a few percent here and removes the slow outliers.
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


@cache
def _definition(msgtype: str) -> tuple[str, str]:
    """ros2msg schema text and RIHS01 hash of `msgtype` in `typestore()`, computed once."""
    store = typestore()
    return store.generate_msgdef(msgtype, ros_version=2)[0], store.hash_rihs01(msgtype)


def _encode(record: StageRecord, plant_decimation: int, store: Typestore) -> list[_EncodedTopic]:
    """Check the record and encode every topic of `TOPICS`, in that order."""
    arrays = _checked_arrays(record)
    every = slice(None, None, plant_decimation)
    plant = {k: v[every] for k, v in arrays.items() if k in PLANT_RATE}
    controller = {k: v for k, v in arrays.items() if k not in PLANT_RATE}
    controller_ns = _stamps_ns(controller["controller_time"], "controller_time")
    plant_ns = _stamps_ns(plant["plant_time"], "plant_time")
    stamp_c, stamp_p = _stamp_columns(controller_ns), _stamp_columns(plant_ns)

    def poses(pose: np.ndarray, stamp: dict[str, np.ndarray]) -> EncodedMessages:
        return _pose_layout(store).encode({**stamp, **_pose_columns("pose", pose)})

    joint_count = len(record.joint_names)
    joint_layout = CdrLayout(
        store,
        JOINT_STATE,
        constants={"header.frame_id": BASE_FRAME, "name": list(record.joint_names)},
        sequence_lengths={"position": joint_count, "velocity": joint_count, "effort": joint_count},
    )
    tf_layout = CdrLayout(
        store,
        TF_MESSAGE,
        constants={
            "transforms.header.frame_id": [parent for parent, _ in TF_CHAIN],
            "transforms.child_frame_id": [child for _, child in TF_CHAIN],
        },
        sequence_lengths={"transforms": len(TF_CHAIN)},
    )
    state_layout = CdrLayout(
        store,
        CONTROLLER_STATE,
        constants={"header.frame_id": TCP_FRAME, "stage": record.stage},
    )
    tf = controller["tf"]
    tf_stamp = {k: np.repeat(v[:, None], len(TF_CHAIN), axis=1) for k, v in stamp_c.items()}
    optional = _optional_encoders(
        record, arrays, plant, controller, stamp_c, stamp_p, poses, joint_count, store
    )

    encoders: dict[str, Callable[[], EncodedMessages]] = {
        "/fcctl/reference_pose": lambda: poses(controller["reference_pose"], stamp_c),
        "/fcctl/desired_pose": lambda: poses(controller["desired_pose"], stamp_c),
        "/fcctl/actual_pose": lambda: poses(controller["actual_pose"], stamp_c),
        "/fcctl/tcp_pose": lambda: poses(plant["tcp_pose"], stamp_p),
        "/fcctl/sensor/deflection": lambda: _deflection_layout(store).encode(
            {**stamp_c, **_transform_columns("transform", controller["measured_deflection"])}
        ),
        "/fcctl/contact/wrench": lambda: _wrench_layout(store).encode(
            {**stamp_p, **_wrench_columns("wrench", plant["contact_wrench_tcp"])}
        ),
        "/fcctl/controller/state": lambda: state_layout.encode(
            {
                **stamp_c,
                "phase": controller["phase"],
                "contact_detected": controller["contact_detected"],
                "delta": controller["delta"],
                "phi0": controller["phi0"],
                "measured_rotation_tcp": controller["measured_rotation_tcp"],
                "condition_torque": controller["condition_torque"],
                "condition_orientation": controller["condition_orientation"],
                "object_rotation": controller["object_rotation"],
                "object_rotation_std": controller["object_rotation_std"],
                "saturated": controller["saturated"],
                **_wrench_columns("measured_wrench_tcp", controller["measured_wrench_tcp"]),
                **_wrench_columns("desired_wrench_tcp", controller["desired_wrench_tcp"]),
            }
        ),
        "/joint_states": lambda: joint_layout.encode(
            {
                **stamp_p,
                "position": plant["joint_position"],
                "velocity": plant["joint_velocity"],
                "effort": plant["joint_effort"],
            }
        ),
        "/tf": lambda: tf_layout.encode(
            {
                **{f"transforms.{k}": v for k, v in tf_stamp.items()},
                **{
                    f"transforms.transform.{part}.{axis}": tf[:, :, column]
                    for part, axes, first in (("translation", _XYZ, 0), ("rotation", _XYZW, 3))
                    for column, axis in enumerate(axes, start=first)
                },
            }
        ),
    }
    encoders.update(optional)
    written = [*TOPICS, *(t for g in OPTIONAL_TOPICS.values() for t in g if t.name in optional)]
    return [
        _EncodedTopic(
            topic, plant_ns if topic.plant_rate else controller_ns, encoders[topic.name]()
        )
        for topic in written
    ]


def _optional_encoders(
    record: StageRecord,
    arrays: dict[str, np.ndarray],
    plant: dict[str, np.ndarray],
    controller: dict[str, np.ndarray],
    stamp_c: dict[str, np.ndarray],
    stamp_p: dict[str, np.ndarray],
    poses: Callable[[np.ndarray, dict[str, np.ndarray]], EncodedMessages],
    joint_count: int,
    store: Typestore,
) -> dict[str, Callable[[], EncodedMessages]]:
    """Encoders of the §2 topics whose group the record holds."""
    present = {group for group in OPTIONAL_TOPICS if OPTIONAL_GROUPS[group][0] in arrays}
    encoders: dict[str, Callable[[], EncodedMessages]] = {}

    def vector(prefix: str, values: np.ndarray) -> dict[str, np.ndarray]:
        return {f"{prefix}.{a}": values[:, i] for i, a in enumerate(_XYZ)}

    if "interface" in present:
        layout = CdrLayout(store, INTERFACE_STATE, constants={"header.frame_id": WORLD_FRAME})
        encoders["/fcctl/interface/state"] = lambda: layout.encode(
            {
                **stamp_c,
                "packet": controller["packet_status"],
                "segment_age": controller["segment_age"],
                "starved": controller["starved"],
            }
        )
    if "object" in present:
        encoders["/fcctl/object/pose"] = lambda: poses(plant["object_pose"], stamp_p)
    if "tracking" in present:
        tracking = CdrLayout(store, OBJECT_TRACKING, constants={"header.frame_id": WORLD_FRAME})
        encoders["/fcctl/object/tracking"] = lambda: tracking.encode(
            {
                **stamp_c,
                **vector("measured_displacement", controller["object_measured"]),
                "measurement_age": controller["object_measurement_age"],
                **vector("estimated_displacement", controller["object_estimate"]),
                **vector("estimated_velocity", controller["object_velocity_estimate"]),
            }
        )
    if "impedance" in present:
        impedance = CdrLayout(
            store, IMPEDANCE_STATE, constants={"header.frame_id": REFERENCE_FRAME}
        )
        encoders["/fcctl/impedance/state"] = lambda: impedance.encode(
            {
                **stamp_c,
                "explicit_modification": controller["explicit_modification"],
                "modification": controller["impedance_modification"],
                **_wrench_columns("nominal_wrench_tcp", controller["nominal_wrench_tcp"]),
            }
        )
    if "feedforward" in present:
        wrench = CdrLayout(store, WRENCH_STAMPED, constants={"header.frame_id": WORLD_FRAME})
        torque = CdrLayout(
            store,
            JOINT_STATE,
            constants={"header.frame_id": BASE_FRAME, "name": list(record.joint_names)},
            sequence_lengths={"position": 0, "velocity": 0, "effort": joint_count},
        )
        n = len(controller["controller_time"])
        encoders["/fcctl/robot/feedforward_wrench"] = lambda: wrench.encode(
            {**stamp_c, **_wrench_columns("wrench", controller["feedforward_wrench"])}
        )
        encoders["/fcctl/robot/feedforward_torque"] = lambda: torque.encode(
            {
                **stamp_c,
                "position": np.zeros((n, 0)),
                "velocity": np.zeros((n, 0)),
                "effort": controller["feedforward_torque"],
            }
        )
    return encoders


def _shaped(
    record: StageRecord, field: str, trailing: tuple[int | None, ...], joint_count: int
) -> np.ndarray:
    """`record.field` as an array, checked to have the trailing shape (None: the joints)."""
    array = np.asarray(getattr(record, field))
    expected = tuple(joint_count if n is None else n for n in trailing)
    if array.ndim != 1 + len(expected) or array.shape[1:] != expected:
        wanted = "".join(f", {n}" for n in expected)
        raise LogError(f"StageRecord.{field} has shape {array.shape}, expected (n{wanted})")
    return array


def _typed(field: str, array: np.ndarray) -> np.ndarray:
    """`array`, checked to be bool for the flag fields and numeric for the others."""
    if field in _BOOL_FIELDS and array.dtype != np.bool_:
        raise LogError(f"StageRecord.{field} must be bool, got {array.dtype}")
    if field not in _BOOL_FIELDS and array.dtype.kind not in "iuf":
        raise LogError(f"StageRecord.{field} must be numeric, got {array.dtype}")
    return array


def _checked_arrays(record: StageRecord) -> dict[str, np.ndarray]:
    """The logged arrays of `record`, with shapes and dtypes checked (the §2 groups only
    when recorded: they have no rows otherwise)."""
    joint_count = len(record.joint_names)
    if not all(isinstance(n, str) for n in record.joint_names):
        raise LogError(f"StageRecord.joint_names must be strings, got {record.joint_names!r}")
    for text in ("stage", "status", "message"):
        if not isinstance(getattr(record, text), str):
            raise LogError(f"StageRecord.{text} must be a string")
    arrays: dict[str, np.ndarray] = {}
    rows: dict[bool, tuple[str, int]] = {}
    for field, trailing in _SHAPES.items():
        array = _shaped(record, field, trailing, joint_count)
        rate = field in PLANT_RATE
        first, count = rows.setdefault(rate, (field, len(array)))
        if len(array) != count:
            raise LogError(
                f"StageRecord.{field} has {len(array)} rows but {first} has {count} "
                f"({'plant' if rate else 'controller'} rate)"
            )
        arrays[field] = _typed(field, array)
    phase = arrays["phase"]
    if phase.size and (phase.dtype.kind == "f" or phase.min() < 0 or phase.max() > 255):
        raise LogError("StageRecord.phase must hold integers in [0, 255] (PHASE_* constants)")
    for group, names in OPTIONAL_GROUPS.items():
        if all(len(np.asarray(getattr(record, name))) == 0 for name in names):
            continue  # not recorded
        for field in names:
            array = _shaped(record, field, _OPTIONAL_SHAPES[field], joint_count)
            rate = field in PLANT_RATE
            first, count = rows[rate]
            if len(array) != count:
                raise LogError(
                    f"StageRecord.{field} ({group}) has {len(array)} rows but {first} has "
                    f"{count} ({'plant' if rate else 'controller'} rate)"
                )
            arrays[field] = _typed(field, array)
    status = arrays.get("packet_status")
    if status is not None and status.size and (status.dtype.kind == "f" or status.max() > 255):
        raise LogError("StageRecord.packet_status must hold integers in [0, 255] (PACKET_*)")
    return arrays


def _stamps_ns(times: np.ndarray, field: str) -> np.ndarray:
    """Simulation times [s] as int64 ns, checked to be finite, in range and non-decreasing."""
    if times.size:
        if not np.all(np.isfinite(times)):
            raise LogError(f"StageRecord.{field} holds non-finite times")
        if times.min() < 0.0 or times.max() > _MAX_TIME:
            raise LogError(f"StageRecord.{field} must lie in [0, {_MAX_TIME:.0f}] s")
        if np.any(np.diff(times) < 0.0):
            raise LogError(f"StageRecord.{field} must be non-decreasing")
    return np.rint(np.asarray(times, dtype=np.float64) * 1e9).astype(np.int64)


def _stamp_columns(stamps_ns: np.ndarray) -> dict[str, np.ndarray]:
    sec, nanosec = np.divmod(stamps_ns, 1_000_000_000)
    return {"header.stamp.sec": sec, "header.stamp.nanosec": nanosec}


def _pose_columns(prefix: str, pose: np.ndarray) -> dict[str, np.ndarray]:
    columns = {f"{prefix}.position.{a}": pose[:, i] for i, a in enumerate(_XYZ)}
    columns.update({f"{prefix}.orientation.{a}": pose[:, 3 + i] for i, a in enumerate(_XYZW)})
    return columns


def _transform_columns(prefix: str, pose: np.ndarray) -> dict[str, np.ndarray]:
    columns = {f"{prefix}.translation.{a}": pose[:, i] for i, a in enumerate(_XYZ)}
    columns.update({f"{prefix}.rotation.{a}": pose[:, 3 + i] for i, a in enumerate(_XYZW)})
    return columns


def _wrench_columns(prefix: str, wrench: np.ndarray) -> dict[str, np.ndarray]:
    columns = {f"{prefix}.force.{a}": wrench[:, i] for i, a in enumerate(_XYZ)}
    columns.update({f"{prefix}.torque.{a}": wrench[:, 3 + i] for i, a in enumerate(_XYZ)})
    return columns


def _pose_layout(store: Typestore) -> CdrLayout:
    return CdrLayout(store, POSE_STAMPED, constants={"header.frame_id": WORLD_FRAME})


def _deflection_layout(store: Typestore) -> CdrLayout:
    return CdrLayout(
        store,
        TRANSFORM_STAMPED,
        constants={"header.frame_id": SENSOR_FRAME, "child_frame_id": SENSOR_MOVING_FRAME},
    )


def _wrench_layout(store: Typestore) -> CdrLayout:
    return CdrLayout(store, WRENCH_STAMPED, constants={"header.frame_id": TCP_FRAME})


# -- reading --------------------------------------------------------------------------------


def read_topic(path: Path, topic: str) -> tuple[np.ndarray, list[Any]]:
    """All messages of one topic of a bag, in log-time order.

    Args:
        path: rosbag2 directory.
        topic: topic name, e.g. ``/fcctl/controller/state``.

    Returns:
        (int64 log times [ns], deserialized rosbags message objects).

    Raises:
        LogError: the bag cannot be read or has no such topic.
    """
    messages = _read_topics(Path(path), [topic])[topic]
    return messages[0], messages[1]


def read_stage(path: Path) -> StageRecord:
    """Read a bag written by `write_stage` back into a `StageRecord`.

    Plant-rate arrays hold the samples that were written (every `plant_decimation`-th). Times
    are the log times [ns] converted to s. ``deflection`` (the true sensor deflection) is not
    logged and comes back as NaN, shape (n_p, 6).

    Args:
        path: rosbag2 directory written by `write_stage`.

    Returns:
        The record; stage, status and message from the bag's custom_data.

    Raises:
        LogError: the bag cannot be read, lacks a topic of `TOPICS` or fcctl's custom_data.
    """
    path = Path(path)
    custom = _custom_data_of(path)
    optional = [t.name for group in OPTIONAL_TOPICS.values() for t in group]
    topics = _read_topics(path, [t.name for t in TOPICS], optional=optional)
    controller_ns, states = topics["/fcctl/controller/state"]
    plant_ns, joints = topics["/joint_states"]
    try:
        joint_names = tuple(json.loads(custom[KEY_JOINT_NAMES]))
        if joints:
            joint_names = tuple(joints[0].name)
        record = StageRecord(stage=custom[KEY_STAGE], joint_names=joint_names)
        record.status, record.message = custom[KEY_STATUS], custom[KEY_MESSAGE]
    except (KeyError, TypeError, ValueError) as exc:
        raise LogError(f"{path}: custom_data lacks fcctl's keys or is malformed: {exc}") from exc

    n_j = len(joint_names)
    record.controller_time = controller_ns / 1e9
    record.plant_time = plant_ns / 1e9
    for field in ("reference_pose", "desired_pose", "actual_pose", "tcp_pose"):
        msgs = topics[f"/fcctl/{field}"][1]
        setattr(record, field, _rows([_pose_row(m.pose) for m in msgs], 7))
    record.measured_deflection = _rows(
        [_transform_row(m.transform) for m in topics["/fcctl/sensor/deflection"][1]], 7
    )
    record.contact_wrench_tcp = _rows(
        [_wrench_row(m.wrench) for m in topics["/fcctl/contact/wrench"][1]], 6
    )
    record.phase = np.array([m.phase for m in states], dtype=np.uint8)
    record.contact_detected = np.array([m.contact_detected for m in states], dtype=bool)
    record.delta = np.array([m.delta for m in states], dtype=np.float64)
    record.phi0 = _rows([m.phi0 for m in states], 3)
    record.measured_rotation_tcp = _rows([m.measured_rotation_tcp for m in states], 3)
    record.condition_torque = np.array([m.condition_torque for m in states], dtype=np.float64)
    record.condition_orientation = np.array(
        [m.condition_orientation for m in states], dtype=np.float64
    )
    record.object_rotation = _rows([m.object_rotation for m in states], 3)
    record.object_rotation_std = np.array([m.object_rotation_std for m in states], dtype=np.float64)
    record.measured_wrench_tcp = _rows([_wrench_row(m.measured_wrench_tcp) for m in states], 6)
    record.desired_wrench_tcp = _rows([_wrench_row(m.desired_wrench_tcp) for m in states], 6)
    record.saturated = np.array([m.saturated for m in states], dtype=bool).reshape(-1, 6)
    record.tf = _rows(
        [[_transform_row(t.transform) for t in m.transforms] for m in topics["/tf"][1]],
        len(TF_CHAIN),
        7,
    )
    record.joint_position = _rows([m.position for m in joints], n_j)
    record.joint_velocity = _rows([m.velocity for m in joints], n_j)
    record.joint_effort = _rows([m.effort for m in joints], n_j)
    record.deflection = np.full((len(plant_ns), 6), np.nan)
    _read_optional(record, topics, n_j)
    return record


def _read_optional(
    record: StageRecord, topics: dict[str, tuple[np.ndarray, list[Any]]], n_j: int
) -> None:
    """The §2 groups whose topics the bag has; the others keep their empty defaults."""
    if "/fcctl/interface/state" in topics:
        states = topics["/fcctl/interface/state"][1]
        record.packet_status = np.array([m.packet for m in states], dtype=np.uint8)
        record.segment_age = np.array([m.segment_age for m in states], dtype=np.float64)
        record.starved = np.array([m.starved for m in states], dtype=bool)
    if "/fcctl/object/pose" in topics:
        msgs = topics["/fcctl/object/pose"][1]
        record.object_pose = _rows([_pose_row(m.pose) for m in msgs], 7)
    if "/fcctl/object/tracking" in topics:
        msgs = topics["/fcctl/object/tracking"][1]
        record.object_measured = _rows([_vector_row(m.measured_displacement) for m in msgs], 3)
        record.object_measurement_age = np.array(
            [m.measurement_age for m in msgs], dtype=np.float64
        )
        record.object_estimate = _rows([_vector_row(m.estimated_displacement) for m in msgs], 3)
        record.object_velocity_estimate = _rows(
            [_vector_row(m.estimated_velocity) for m in msgs], 3
        )
    if "/fcctl/impedance/state" in topics:
        msgs = topics["/fcctl/impedance/state"][1]
        record.explicit_modification = _rows([m.explicit_modification for m in msgs], 6)
        record.impedance_modification = _rows([m.modification for m in msgs], 6)
        record.nominal_wrench_tcp = _rows([_wrench_row(m.nominal_wrench_tcp) for m in msgs], 6)
    if "/fcctl/robot/feedforward_wrench" in topics:
        msgs = topics["/fcctl/robot/feedforward_wrench"][1]
        record.feedforward_wrench = _rows([_wrench_row(m.wrench) for m in msgs], 6)
        torques = topics["/fcctl/robot/feedforward_torque"][1]
        record.feedforward_torque = _rows([m.effort for m in torques], n_j)


def _vector_row(vector: Any) -> tuple[float, ...]:
    return (vector.x, vector.y, vector.z)


def _rows(rows: Sequence[Any], *shape: int) -> np.ndarray:
    return np.array(rows, dtype=np.float64).reshape(-1, *shape)


def pose_rows(messages: Sequence[Any]) -> np.ndarray:
    """(x, y, z, qx, qy, qz, qw) rows of PoseStamped messages, shape (n, 7)."""
    return _rows([_pose_row(m.pose) for m in messages], 7)


def _pose_row(pose: Any) -> tuple[float, ...]:
    p, q = pose.position, pose.orientation
    return (p.x, p.y, p.z, q.x, q.y, q.z, q.w)


def _transform_row(transform: Any) -> tuple[float, ...]:
    t, q = transform.translation, transform.rotation
    return (t.x, t.y, t.z, q.x, q.y, q.z, q.w)


def _wrench_row(wrench: Any) -> tuple[float, ...]:
    f, m = wrench.force, wrench.torque
    return (f.x, f.y, f.z, m.x, m.y, m.z)


def _read_topics(
    path: Path, names: Sequence[str], optional: Sequence[str] = ()
) -> dict[str, tuple[np.ndarray, list[Any]]]:
    """Log times [ns] and messages of each topic in `names`, and of those in `optional`
    that the bag has, in one pass over the bag."""
    stamps: dict[str, list[int]] = {n: [] for n in (*names, *optional)}
    messages: dict[str, list[Any]] = {n: [] for n in stamps}
    try:
        with AnyReader([path], default_typestore=typestore()) as reader:
            wanted = [c for c in reader.connections if c.topic in stamps]
            if missing := sorted(set(names) - {c.topic for c in wanted}):
                raise LogError(f"{path}: no topic {', '.join(missing)} in the bag")
            present = {c.topic for c in wanted}
            for name in optional:
                if name not in present:
                    del stamps[name], messages[name]
            deserialize = reader.deserialize
            for connection, stamp, raw in reader.messages(connections=wanted):
                stamps[connection.topic].append(stamp)
                messages[connection.topic].append(deserialize(raw, connection.msgtype))
    except (AnyReaderError, ReaderError, OSError) as exc:
        raise LogError(f"cannot read the bag {path}: {exc}") from exc
    return {n: (np.array(stamps[n], dtype=np.int64), messages[n]) for n in stamps}


def _custom_data_of(path: Path) -> dict[str, str]:
    # rosbags' Reader keeps custom_data only in a private attribute; metadata.yaml is public.
    metadata = path / "metadata.yaml"
    try:
        loaded = YAML(typ="safe").load(metadata.read_text(encoding="utf-8"))
        custom = loaded["rosbag2_bagfile_information"].get("custom_data") or {}
    except (OSError, YAMLError, KeyError, TypeError, AttributeError) as exc:
        raise LogError(f"cannot read the bag metadata {metadata}: {exc}") from exc
    return {str(k): str(v) for k, v in custom.items()}
