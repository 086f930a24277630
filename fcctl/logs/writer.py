"""Writing one stage as a rosbag2 directory (MCAP storage, CDR, ros2msg schemas).

`write_stage` checks the record against the signal table, encodes every topic in bulk with its
`CdrLayout` (`fcctl.logs.topics`) and writes the bag in bulk too: the MCAP file with its
messages sorted by time into zstd-compressed chunks (`fcctl.logs.mcap_file`), and the
metadata.yaml rosbags' `Writer` would write for it (`fcctl.logs.mcap_metadata`). Timestamps are
simulation time in ns, and every message's header stamp equals its log time.

A failed write leaves no directory at the target: the bag is written into a fresh staging
directory ``<directory>/<name>.<random>.partial/<name>/`` (so that the MCAP file inside is
already called ``<name>.mcap``), moved to ``<directory>/<name>`` once it is complete, and the
staging directory is deleted on any error. A process killed mid-write leaves only the
``*.partial`` directory behind.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager, suppress
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)

from fcctl import __version__
from fcctl.logs.cdr import EncodedMessages
from fcctl.logs.errors import LogError
from fcctl.logs.mcap_file import ChannelData, write_mcap
from fcctl.logs.mcap_metadata import TopicInfo, bag_metadata, dump, qos_text
from fcctl.logs.scene import ROBOT_DESCRIPTION, TF_STATIC, Scene, encode_scene
from fcctl.logs.topics import (
    ALL_TOPICS,
    KEY_DECIMATION,
    KEY_FORMAT,
    KEY_JOINT_NAMES,
    KEY_MESSAGE,
    KEY_STAGE,
    KEY_STATUS,
    LOG_FORMAT,
    split_stamps,
    stamp_columns,
)
from fcctl.logs.types import typestore
from fcctl.signals import CONTROLLER, OPTIONAL_GROUPS, PLANT, PLANT_RATE, SIGNALS, TIME, Signal

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

    from fcctl.signals import StageRecord

# rosbags' start time of a bag without messages.
_NO_MESSAGE = 2**63 - 1

# Highest stamp a builtin_interfaces/Time holds (int32 seconds).
_MAX_TIME = float(2**31 - 1)


def write_stage(
    record: StageRecord,
    directory: Path,
    name: str,
    *,
    plant_decimation: int = 1,
    scene: Scene | None = None,
) -> Path:
    """Write one stage as the rosbag2 directory ``directory/name`` (metadata.yaml + name.mcap).

    Topics and frames are those of `fcctl.logs.topics` (docs/design.md §5), their fields the
    signals of `fcctl.signals.SIGNALS`. Poses are in frame ``world``, the measured deflection
    ˢT_s' in ``sensor`` (child ``sensor_moving``), the contact wrench and the controller state
    in ``tcp``, joint states in ``base``. With a `scene`, the bag also has ``/tf`` (its moving
    transforms), ``/tf_static`` and ``/robot_description`` (once each, transient-local QoS;
    `fcctl.logs.scene`). Log time and header stamp of every message are the simulation time
    [ns], rounded to the nearest ns. ``record.deflection`` (the true sensor deflection) is
    no topic of its own (the scene's /tf shows it). The stage name, status, message, joint
    names and the decimation are stored in the bag's custom_data (``fcctl.stage``, ...).

    Args:
        record: the stage's arrays; times in s, non-negative, finite and non-decreasing.
        directory: existing directory that receives the bag, e.g. the run directory.
        name: name of the bag directory and of its MCAP file, a single path component.
        plant_decimation: keep every k-th plant-rate sample (1 keeps all), starting with the
            first.
        scene: the 3D scene of the stage (URDF and transforms); None: no scene topics.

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
    encoded = encode_stage(record, int(plant_decimation), scene)
    with staged_bag(directory, name) as bag:
        write_bag(bag, encoded, _custom_data(record, int(plant_decimation)))
    return target


def encode_stage(
    record: StageRecord, plant_decimation: int, scene: Scene | None = None
) -> list[_EncodedTopic]:
    """The messages of `record` and of its `scene`, as a stage log holds them: every topic of
    the log, in the log's order, each with its log times [ns] and CDR payloads (what
    `write_stage` writes, and `fcctl simulate --live` serves).

    `record` may be a piece of a stage's record: it gives the messages of the whole record's
    rows as long as its plant rows start at a multiple of `plant_decimation` and its scene's
    at a multiple of the scene's stride (the slicing of `fcctl.experiment.live`).

    Raises:
        LogError: a record or scene the writer refuses.
    """
    store = typestore()
    encoded = _encode(record, plant_decimation, store)
    if scene is not None:
        encoded += _encode_scene(scene, encoded, store)
    return encoded


#: Suffix of the staging directory a bag is written in (`staged_bag`).
PARTIAL_SUFFIX = ".partial"


@contextmanager
def staged_bag(directory: Path, name: str) -> Iterator[Path]:
    """The path to write the bag ``directory/name`` at: inside a fresh staging directory
    ``<name>.<random>.partial/``, moved to ``directory/name`` when the block ends; on an
    error the staging directory is deleted and nothing is left at the target. A process
    killed in the block leaves the staging directory (`fcctl.logs.recovery`).

    Raises:
        LogError: a bad name, an existing target, or a failure of the writer or the file
            system.
    """
    target = _target(directory, name)
    try:
        staging = Path(tempfile.mkdtemp(prefix=f"{name}.", suffix=PARTIAL_SUFFIX, dir=directory))
    except OSError as exc:
        raise LogError(f"cannot write a bag into {directory}: {exc}") from exc
    try:
        bag = staging / name
        yield bag
        if target.exists() or target.is_symlink():
            raise LogError(f"{target} appeared while writing; not overwriting it")
        bag.rename(target)
    except OSError as exc:
        shutil.rmtree(staging, ignore_errors=True)
        raise LogError(f"writing the bag {target} failed: {exc}") from exc
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    with suppress(OSError):  # an empty staging directory left behind is harmless
        staging.rmdir()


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
    return custom_data(
        record.stage, record.status, record.message, plant_decimation, record.joint_names
    )


def custom_data(
    stage: str,
    status: str,
    message: str,
    plant_decimation: int | None,
    joint_names: Sequence[str],
) -> dict[str, str]:
    """The bag's custom_data (metadata.yaml): fcctl's keys, every value a string; an unknown
    decimation is empty."""
    return {
        KEY_FORMAT: LOG_FORMAT,
        KEY_STAGE: stage,
        KEY_STATUS: status,
        KEY_MESSAGE: message,
        KEY_DECIMATION: "" if plant_decimation is None else str(plant_decimation),
        KEY_JOINT_NAMES: json.dumps(list(joint_names)),
    }


@dataclass(frozen=True)
class _EncodedTopic:
    name: str
    msgtype: str
    stamps_ns: np.ndarray
    messages: EncodedMessages


def _encode_scene(
    scene: Scene, encoded: Sequence[_EncodedTopic], store: Typestore
) -> list[_EncodedTopic]:
    """The scene's topics; the once-only messages at the stage's first log time."""
    scene.check()
    stamps_ns = _stamps_ns(np.asarray(scene.times, dtype=np.float64), "scene times")
    firsts = [int(e.stamps_ns[0]) for e in encoded if len(e.stamps_ns)]
    start = min(firsts, default=int(stamps_ns[0]) if len(stamps_ns) else 0)
    return [
        _EncodedTopic(name, msgtype, stamps, messages)
        for name, msgtype, stamps, messages in encode_scene(scene, stamps_ns, start, store)
    ]


def write_bag(bag: Path, encoded: Sequence[_EncodedTopic], custom_data: dict[str, str]) -> None:
    """Write the bag directory `bag` (which must not exist): its MCAP file, every message in
    time order (equal stamps in topic order; a chunk's records channel by channel), then
    metadata.yaml.

    Raises:
        OSError: `bag` exists or cannot be written.
    """
    mcap_name = f"{bag.name}.mcap"
    topics = [
        TopicInfo(
            e.name, e.msgtype, definition(e.msgtype)[1], offered_qos(e.name), len(e.stamps_ns)
        )
        for e in encoded
    ]
    stamps = [e.stamps_ns for e in encoded if len(e.stamps_ns)]
    start = min((int(s[0]) for s in stamps), default=_NO_MESSAGE)  # each topic is sorted
    end = max((int(s[-1]) for s in stamps), default=0)
    info = bag_metadata(mcap_name, topics, start, end, custom_data, ROS_DISTRO)
    # The copy in the MCAP file is what rosbags writes there: its own name as ros_distro.
    embedded = dump(info | {"ros_distro": "rosbags"}).strip()
    channels = [
        ChannelData(
            e.name,
            e.msgtype,
            definition(e.msgtype)[0].encode(),
            {"offered_qos_profiles": qos_text(t.qos)},
            e.stamps_ns,
            e.messages.data,
            e.messages.offsets,
        )
        for e, t in zip(encoded, topics, strict=True)
    ]
    bag.mkdir(mode=0o755)
    write_mcap(
        bag / mcap_name,
        channels,
        [("rosbag2", {"serialized_metadata": embedded})],
        library=f"fcctl-{__version__}",
    )
    (bag / "metadata.yaml").write_text(dump({"rosbag2_bagfile_information": info}), "utf-8")


#: ``ros_distro`` of metadata.yaml: the ROS 2 distribution whose bag format the logs are in
#: (rosbag2 metadata version 9 with type description hashes, read by ``ros2 bag`` from Jazzy
#: on; Humble's cannot read version 9). rosbags itself writes ``rosbags`` there.
ROS_DISTRO = "jazzy"

#: Topics published once for late subscribers (transient-local durability, like tf2's static
#: broadcaster and robot_state_publisher); every other topic is volatile.
LATCHED_TOPICS = frozenset({TF_STATIC, ROBOT_DESCRIPTION})

# What ``ros2 bag record`` stores for a publisher with rclcpp's default QoS: the history is not
# visible to a subscriber (unknown, 0), and unset durations show as "infinite".
_INFINITE = QosTime(sec=9223372036, nsec=854775807)


@cache
def offered_qos(topic: str) -> tuple[Qos, ...]:
    """The QoS profile list of a topic's ``offered_qos_profiles`` (one publisher): reliable,
    volatile, or transient-local for `LATCHED_TOPICS`, as ``ros2 bag record`` would have
    stored it, so that ``ros2 bag play`` publishes the topic with that durability."""
    latched = topic in LATCHED_TOPICS
    durability = QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE
    return (
        Qos(
            history=QosHistory.UNKNOWN,
            depth=0,
            reliability=QosReliability.RELIABLE,
            durability=durability,
            deadline=_INFINITE,
            lifespan=_INFINITE,
            liveliness=QosLiveliness.AUTOMATIC,
            liveliness_lease_duration=_INFINITE,
            avoid_ros_namespace_conventions=False,
        ),
    )


@cache
def definition(msgtype: str) -> tuple[str, str]:
    """ros2msg schema text and RIHS01 hash of `msgtype` in `typestore()`, computed once.

    Raises:
        TypesysError: `msgtype` is not in the typestore.
    """
    store = typestore()
    return store.generate_msgdef(msgtype, ros_version=2)[0], store.hash_rihs01(msgtype)


def _encode(record: StageRecord, plant_decimation: int, store: Typestore) -> list[_EncodedTopic]:
    """Check the record and encode every topic it has (`ALL_TOPICS`, in that order)."""
    arrays = _checked_arrays(record)
    every = slice(None, None, plant_decimation)
    samples = {k: v[every] if k in PLANT_RATE else v for k, v in arrays.items()}
    stamps = {rate: _stamps_ns(samples[name], name) for rate, name in TIME.items()}
    joint_count = len(record.joint_names)
    encoded = []
    for topic in ALL_TOPICS:
        if topic.group is not None and OPTIONAL_GROUPS[topic.group][0] not in arrays:
            continue  # the group was not recorded
        layout = topic.layout(store, record.stage, record.joint_names)
        stamps_ns = stamps[PLANT if topic.plant_rate else CONTROLLER]
        columns = split_stamps(stamps_ns, stamp_columns(layout))
        for binding in topic.bindings(layout, joint_count):
            array = samples[binding.signal.name]
            for path, start, width in binding.columns:
                if width is None:
                    columns[path] = array
                elif width == 0:
                    columns[path] = array[..., start]
                else:
                    columns[path] = array[..., start : start + width]
        for path, spec in layout.columns.items():  # empty sequences, e.g. a torque's position
            if path not in columns:
                if np.prod(spec.shape) != 0:
                    raise LogError(f"{topic.name}: no signal for the field {path}")
                columns[path] = np.zeros((len(stamps_ns), *spec.shape))
        encoded.append(_EncodedTopic(topic.name, topic.msgtype, stamps_ns, layout.encode(columns)))
    return encoded


def _shaped(record: StageRecord, signal: Signal, joint_count: int) -> np.ndarray:
    """The signal's array, checked to have its per-sample shape."""
    array = np.asarray(getattr(record, signal.name))
    expected = signal.sample_shape(joint_count)
    if array.ndim != 1 + len(expected) or array.shape[1:] != expected:
        wanted = "".join(f", {n}" for n in expected)
        raise LogError(f"StageRecord.{signal.name} has shape {array.shape}, expected (n{wanted})")
    return array


def _typed(signal: Signal, array: np.ndarray) -> np.ndarray:
    """`array`, checked to be bool for the flag signals and numeric for the others."""
    flag = signal.dtype == np.bool_
    if flag and array.dtype != np.bool_:
        raise LogError(f"StageRecord.{signal.name} must be bool, got {array.dtype}")
    if not flag and array.dtype.kind not in "iuf":
        raise LogError(f"StageRecord.{signal.name} must be numeric, got {array.dtype}")
    return array


def _check_codes(signals: Sequence[Signal], arrays: dict[str, np.ndarray]) -> None:
    """Integer codes (phase, packet status) within their dtype's range."""
    for signal in signals:
        if signal.dtype.kind not in "iu" or signal.name not in arrays:
            continue
        array, info = arrays[signal.name], np.iinfo(signal.dtype)
        if array.size and (
            array.dtype.kind == "f" or array.min() < info.min or array.max() > info.max
        ):
            raise LogError(
                f"StageRecord.{signal.name} must hold integers in [{info.min}, {info.max}] "
                f"({signal.codes})"
            )


def _checked_arrays(record: StageRecord) -> dict[str, np.ndarray]:
    """The logged arrays of `record`, with shapes and dtypes checked (the optional groups only
    when recorded: they have no rows otherwise)."""
    joint_count = len(record.joint_names)
    if not all(isinstance(n, str) for n in record.joint_names):
        raise LogError(f"StageRecord.joint_names must be strings, got {record.joint_names!r}")
    for text in ("stage", "status", "message"):
        if not isinstance(getattr(record, text), str):
            raise LogError(f"StageRecord.{text} must be a string")
    arrays: dict[str, np.ndarray] = {}
    rows: dict[str, tuple[str, int]] = {}
    required = [s for s in SIGNALS if s.logged and s.group is None]
    for signal in required:
        arrays[signal.name] = _checked(record, signal, joint_count, rows, "")
    _check_codes(required, arrays)
    optional = [s for s in SIGNALS if s.logged and s.group is not None]
    for group, names in OPTIONAL_GROUPS.items():
        if all(len(np.asarray(getattr(record, name))) == 0 for name in names):
            continue  # not recorded
        for signal in (s for s in optional if s.group == group):
            arrays[signal.name] = _checked(record, signal, joint_count, rows, f" ({group})")
    _check_codes(optional, arrays)
    return arrays


def _checked(
    record: StageRecord,
    signal: Signal,
    joint_count: int,
    rows: dict[str, tuple[str, int]],
    label: str,
) -> np.ndarray:
    """`record`'s array of `signal`, its shape, dtype and row count checked; the first array
    of each rate sets the row count of that rate (`rows`)."""
    array = _shaped(record, signal, joint_count)
    first, count = rows.setdefault(signal.rate, (signal.name, len(array)))
    if len(array) != count:
        raise LogError(
            f"StageRecord.{signal.name}{label} has {len(array)} rows but {first} has {count} "
            f"({signal.rate} rate)"
        )
    return _typed(signal, array)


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
