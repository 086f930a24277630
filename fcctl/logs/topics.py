"""The topics of a stage bag: message types and frames, and which signals fill which fields.

The signal table (`fcctl.signals.SIGNALS`) names each logged signal's topic and message field;
this module adds what is the topic's own: its message type and the values fixed for the whole
topic (frame ids, the stage name, joint names, sequence lengths), in the order of the bag's
connections (docs/design.md §5). `Topic.layout` is the `CdrLayout` the writer encodes and the
reader decodes with, `Topic.bindings` maps each of the topic's signals onto that layout's
columns. Every message's header stamp is the log time, the time signal of the topic's rate.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING, Any

import numpy as np

from fcctl.logs.cdr import CdrLayout, FieldSpec
from fcctl.logs.errors import LogError
from fcctl.logs.types import (
    CONTROLLER_STATE,
    DRIVE_CONTROLLER,
    DRIVE_ROBOT,
    IMPEDANCE_STATE,
    INTERFACE_STATE,
    OBJECT_TRACKING,
)
from fcctl.signals import (  # the frame ids of the logged topics (docs/design.md §5)
    BASE_FRAME,
    PLANT,
    SENSOR_FRAME,
    SENSOR_MOVING_FRAME,
    SIGNALS,
    TCP_FRAME,
    WORLD_FRAME,
    Signal,
)

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

#: Version of the topic layout below, stored as custom_data ``fcctl.log_format``.
LOG_FORMAT = "1"

#: Keys of the bag's custom_data (metadata.yaml); all values are strings.
KEY_STAGE, KEY_STATUS, KEY_MESSAGE = "fcctl.stage", "fcctl.status", "fcctl.message"
KEY_DECIMATION, KEY_JOINT_NAMES, KEY_FORMAT = (
    "fcctl.plant_decimation",
    "fcctl.joint_names",
    "fcctl.log_format",
)

POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
TRANSFORM_STAMPED = "geometry_msgs/msg/TransformStamped"
WRENCH_STAMPED = "geometry_msgs/msg/WrenchStamped"
JOINT_STATE = "sensor_msgs/msg/JointState"

REFERENCE_FRAME = "reference"  # the programmed tcp pose x_r (§2.2's system r)

#: Last components of the header stamp fields, filled with the log time.
_STAMP = ("header.stamp.sec", "header.stamp.nanosec")


class Meta(Enum):
    """Per-stage values a topic's constants refer to."""

    STAGE = "the stage name"
    JOINT_NAMES = "the joint names"
    JOINT_COUNT = "the joint count"


@dataclass(frozen=True)
class Binding:
    """Where one signal sits in a layout: the columns that carry its last axis.

    Attributes:
        signal: the table row.
        columns: (column path, first index on the signal's last axis, width); width None: the
            column is the whole signal (same per-sample shape), 0: a scalar column.
    """

    signal: Signal
    columns: tuple[tuple[str, int, int | None], ...]


@dataclass(frozen=True)
class Topic:
    """One logged topic.

    Attributes:
        name: topic name.
        msgtype: ROS 2 message type.
        constants: values fixed for the whole topic by field path (`CdrLayout`); `Meta` values
            are the stage's.
        sequence_lengths: element count of each sequence by field path (`Meta.JOINT_COUNT`:
            the joint count).
    """

    name: str
    msgtype: str
    constants: Mapping[str, Any] = field(default_factory=dict)
    sequence_lengths: Mapping[str, int | Meta] = field(default_factory=dict)

    @property
    def signals(self) -> tuple[Signal, ...]:
        """The table rows the topic carries, in table order."""
        return tuple(s for s in SIGNALS if s.topic == self.name)

    @property
    def plant_rate(self) -> bool:
        """True for plant-rate topics (decimated by `plant_decimation`)."""
        return self.signals[0].rate == PLANT

    @property
    def group(self) -> str | None:
        """The optional group of the signals it carries; None: always written."""
        return self.signals[0].group

    def layout(self, store: Typestore, stage: str, joint_names: Sequence[str]) -> CdrLayout:
        """The topic's byte layout for one stage."""
        values = {
            Meta.STAGE: stage,
            Meta.JOINT_NAMES: list(joint_names),
            Meta.JOINT_COUNT: len(joint_names),
        }

        def resolve(value: Any) -> Any:
            return values[value] if isinstance(value, Meta) else value

        return CdrLayout(
            store,
            self.msgtype,
            constants={k: resolve(v) for k, v in self.constants.items()},
            sequence_lengths={k: resolve(v) for k, v in self.sequence_lengths.items()},
        )

    def bindings(self, layout: CdrLayout, joint_count: int) -> tuple[Binding, ...]:
        """Each of the topic's signals mapped onto the columns of `layout`.

        A signal whose field is a primitive (array) of the signal's per-sample shape is that
        column. A wider signal spans the primitives under its field in message order, along
        its last axis; axes before it are message-array axes the columns share.

        Raises:
            LogError: a field that does not fit its signal (a table or message error).
        """
        columns = layout.columns
        bindings = []
        for signal in self.signals:
            assert signal.field is not None
            shape = signal.sample_shape(joint_count)
            spec = columns.get(signal.field)
            if spec is not None and spec.shape == shape:
                bindings.append(Binding(signal, ((signal.field, 0, None),)))
                continue
            bindings.append(Binding(signal, _spanned(self, signal, shape, columns)))
        return tuple(bindings)


def _spanned(
    topic: Topic, signal: Signal, shape: tuple[int, ...], columns: Mapping[str, FieldSpec]
) -> tuple[tuple[str, int, int | None], ...]:
    prefix = f"{signal.field}."
    leaves = [(p, spec) for p, spec in columns.items() if p.startswith(prefix)]
    lead, spanned = shape[:-1], []
    start = 0
    for path, spec in leaves:
        if spec.shape[: len(lead)] != lead or len(spec.shape) > len(lead) + 1:
            raise LogError(f"{topic.name}: field {path} does not fit {signal.name} {shape}")
        width = spec.shape[-1] if len(spec.shape) > len(lead) else 0
        spanned.append((path, start, width))
        start += max(width, 1)
    if not shape or start != shape[-1]:
        raise LogError(
            f"{topic.name}: the fields under {signal.field} hold {start} values, "
            f"{signal.name} has shape {shape}"
        )
    return tuple(spanned)


def stamp_columns(layout: CdrLayout) -> dict[str, FieldSpec]:
    """The columns of `layout` that hold the header stamps (every header, at any depth)."""
    return {p: s for p, s in layout.columns.items() if p.endswith(_STAMP)}


def split_stamps(stamps_ns: np.ndarray, columns: Mapping[str, FieldSpec]) -> dict[str, Any]:
    """The stamp columns of a layout from int64 times [ns], broadcast over message arrays."""
    sec, nanosec = np.divmod(stamps_ns, 1_000_000_000)
    out = {}
    for path, spec in columns.items():
        value = nanosec if path.endswith("nanosec") else sec
        out[path] = np.broadcast_to(
            value.reshape(-1, *(1,) * len(spec.shape)), (len(value), *spec.shape)
        )
    return out


_TCP = {"header.frame_id": TCP_FRAME}
_JOINTS = {"position": Meta.JOINT_COUNT, "velocity": Meta.JOINT_COUNT}

#: Every signal topic of a stage bag, in the order of the bag's connections: the required ones
#: (`TOPICS`), then those of the optional groups (`OPTIONAL_TOPICS`), written only when the
#: stage recorded the group. The scene's topics (/tf, /tf_static, /robot_description) follow
#: them (`fcctl.logs.scene`).
ALL_TOPICS: tuple[Topic, ...] = (
    Topic("/fcctl/reference_pose", POSE_STAMPED, {"header.frame_id": WORLD_FRAME}),
    Topic("/fcctl/desired_pose", POSE_STAMPED, {"header.frame_id": WORLD_FRAME}),
    Topic("/fcctl/actual_pose", POSE_STAMPED, {"header.frame_id": WORLD_FRAME}),
    Topic("/fcctl/tcp_pose", POSE_STAMPED, {"header.frame_id": WORLD_FRAME}),
    Topic(
        "/fcctl/sensor/deflection",
        TRANSFORM_STAMPED,
        {"header.frame_id": SENSOR_FRAME, "child_frame_id": SENSOR_MOVING_FRAME},
    ),
    Topic("/fcctl/contact/wrench", WRENCH_STAMPED, _TCP),
    Topic("/fcctl/controller/state", CONTROLLER_STATE, {**_TCP, "stage": Meta.STAGE}),
    Topic(
        "/joint_states",
        JOINT_STATE,
        {"header.frame_id": BASE_FRAME, "name": Meta.JOINT_NAMES},
        {**_JOINTS, "effort": Meta.JOINT_COUNT},
    ),
    Topic("/fcctl/interface/state", INTERFACE_STATE, {"header.frame_id": WORLD_FRAME}),
    Topic("/fcctl/object/pose", POSE_STAMPED, {"header.frame_id": WORLD_FRAME}),
    Topic("/fcctl/object/tracking", OBJECT_TRACKING, {"header.frame_id": WORLD_FRAME}),
    Topic("/fcctl/impedance/state", IMPEDANCE_STATE, {"header.frame_id": REFERENCE_FRAME}),
    Topic("/fcctl/robot/feedforward_wrench", WRENCH_STAMPED, {"header.frame_id": WORLD_FRAME}),
    Topic(
        "/fcctl/robot/feedforward_torque",
        JOINT_STATE,
        {"header.frame_id": BASE_FRAME, "name": Meta.JOINT_NAMES},
        {"position": 0, "velocity": 0, "effort": Meta.JOINT_COUNT},
    ),
    Topic(
        "/fcctl/drive/robot",
        DRIVE_ROBOT,
        {"header.frame_id": BASE_FRAME},
        {"commanded_position": Meta.JOINT_COUNT},
    ),
    Topic("/fcctl/drive/controller", DRIVE_CONTROLLER, {"header.frame_id": WORLD_FRAME}),
)

#: The topics every stage bag has, in the order of the bag's connections.
TOPICS = tuple(t for t in ALL_TOPICS if t.group is None)

#: The optional topics by record group (`fcctl.signals.OPTIONAL_GROUPS`).
OPTIONAL_TOPICS: dict[str, tuple[Topic, ...]] = {}
for _topic in ALL_TOPICS:
    if _topic.group is not None:
        OPTIONAL_TOPICS[_topic.group] = (*OPTIONAL_TOPICS.get(_topic.group, ()), _topic)
del _topic
