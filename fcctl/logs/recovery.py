"""Recovering the log of a stage whose process was killed while writing it.

`write_stage` writes a bag into ``<directory>/<name>.<random>.partial/<name>/<name>.mcap`` and
renames it into place when it is complete. A process killed meanwhile (SIGKILL, out of memory,
power loss) leaves that staging directory behind, with an MCAP file that ends somewhere in the
middle: no summary, no footer, no metadata.yaml, so neither rosbags nor ``mcap``'s seeking
reader opens it. What it does hold is readable: the writer (`fcctl.logs.mcap_file`) puts the
schemas and channels into the first chunk and writes the chunks (about 1 MiB of messages
each) one after the other, so every chunk before the cut is whole.

`partial_logs` finds those staging directories; `recover_bag` reads the whole chunks with
``mcap``'s stream reader (`NonSeekingReader`, which stops at the first incomplete record) and
writes what they hold as an ordinary bag: the same connections, QoS and message definitions
`write_stage` gives, stage, status and message in its custom_data, and messages up to the last
instant every topic was complete at (the writer cuts the messages, sorted by time, into
chunks, so only the last instant of the last whole chunk can be partial, and it is dropped).
`fcctl.logs.read_stage`, rosbags and ``mcap`` read the result as they read any stage log.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader
from rosbags.typesys import TypesysError

from fcctl.logs.cdr import EncodedMessages
from fcctl.logs.errors import LogError
from fcctl.logs.topics import JOINT_STATE
from fcctl.logs.types import typestore
from fcctl.logs.writer import (
    PARTIAL_SUFFIX,
    _EncodedTopic,
    custom_data,
    definition,
    staged_bag,
    write_bag,
)
from fcctl.status import KILLED

__all__ = ["PartialLog", "RecoveredLog", "partial_logs", "read_partial", "recover_bag"]


@dataclass(frozen=True)
class PartialLog:
    """A bag `write_stage` had not finished: its staging directory and the MCAP file in it.

    Attributes:
        name: the bag's name, as `write_stage` was given it (``4.4`` or ``4.4.failed``).
        staging: the ``<name>.<random>.partial`` directory (to remove once recovered).
        mcap: the MCAP file inside, None when the writer had not created it yet.
    """

    name: str
    staging: Path
    mcap: Path | None


@dataclass
class _Read:
    """What the readable part of a partial MCAP holds."""

    #: (topic, msgtype) per channel id, in the order the channels were written.
    channels: dict[int, tuple[str, str]] = field(default_factory=dict)
    #: (channel id, log time [ns], CDR bytes) in file order.
    messages: list[tuple[int, int, bytes]] = field(default_factory=list)
    #: Why reading stopped before the end of the file; None if it reached the end.
    stopped: str | None = None


@dataclass(frozen=True)
class RecoveredLog:
    """What `recover_bag` wrote.

    Attributes:
        path: the bag directory written, or None when nothing whole was left to write.
        messages: messages written, per topic (every channel of the partial file, even one
            without messages, is a topic of the bag).
        last_time: log time of the last message written [s]; None without messages.
        stopped: why the partial file could not be read further (an incomplete record at
            its end), or None when it was read to its end.
    """

    path: Path | None
    messages: dict[str, int]
    last_time: float | None
    stopped: str | None

    @property
    def count(self) -> int:
        """Messages written, all topics together."""
        return sum(self.messages.values())


def partial_logs(directory: Path) -> list[PartialLog]:
    """The unfinished bags `write_stage` left in `directory` (its process was killed)."""
    found = []
    for staging in sorted(Path(directory).glob(f"*{PARTIAL_SUFFIX}")):
        if not staging.is_dir():
            continue
        # <name>.<random>.partial, the random part of letters, digits and underscores
        name = staging.name.removesuffix(PARTIAL_SUFFIX).rpartition(".")[0]
        mcap = staging / name / f"{name}.mcap"
        found.append(PartialLog(name, staging, mcap if mcap.is_file() else None))
    return found


def read_partial(mcap: Path) -> _Read:
    """Channels and messages of the whole chunks of an MCAP file that may end mid-record."""
    read = _Read()
    try:
        with open(mcap, "rb") as stream:
            reader = NonSeekingReader(stream, validate_crcs=True)
            for schema, channel, message in reader.iter_messages(log_time_order=False):
                msgtype = schema.name if schema is not None else ""
                read.channels.setdefault(channel.id, (channel.topic, msgtype))
                read.messages.append((channel.id, message.log_time, message.data))
    except OSError as exc:
        raise LogError(f"cannot read the partial log {mcap}: {exc}") from exc
    except (McapError, struct.error, ValueError, UnicodeDecodeError) as exc:
        read.stopped = f"{type(exc).__name__} {exc}".strip()
    read.channels = dict(sorted(read.channels.items()))  # the order they were added in
    return read


def recover_bag(
    partial: PartialLog,
    directory: Path,
    name: str,
    *,
    stage: str,
    message: str,
    plant_decimation: int | None = None,
) -> RecoveredLog:
    """Write the readable part of a partial bag as the bag ``directory/name``.

    Args:
        partial: the unfinished bag (`partial_logs`).
        directory: existing directory that receives the bag, e.g. the run directory.
        name: the new bag's name, e.g. ``4.4.killed``.
        stage, message: the stage and what happened, for the bag's custom_data (status
            ``killed``).
        plant_decimation: the run's ``logging.plant_decimation``, if known.

    Returns:
        What was written; no bag (`path` None) when no whole chunk with messages was left.

    Raises:
        LogError: the partial file cannot be read at all, holds a message type that is not
            fcctl's, or the new bag cannot be written (nothing is left at the target).
    """
    if partial.mcap is None:
        return RecoveredLog(None, {}, None, "the writer had not created the MCAP file yet")
    read = read_partial(partial.mcap)
    messages = read.messages
    if read.stopped is not None and messages:  # the last instant may lack some topics
        cut = max(stamp for _, stamp, _ in messages)  # (a chunk's records: channel by channel)
        messages = [m for m in messages if m[1] < cut]
    if not messages:
        return RecoveredLog(None, {}, None, read.stopped)
    last = max(stamp for _, stamp, _ in messages)
    store = typestore()
    joint_names: list[str] = []
    counts = {topic: 0 for topic, _ in read.channels.values()}
    for channel_id, _, data in messages:
        topic, msgtype = read.channels[channel_id]
        counts[topic] += 1
        if msgtype == JOINT_STATE and not joint_names:
            joint_state: Any = store.deserialize_cdr(data, JOINT_STATE)
            joint_names = list(joint_state.name)
    custom = custom_data(stage, KILLED, message, plant_decimation, joint_names)
    for topic, msgtype in read.channels.values():
        try:
            definition(msgtype)
        except TypesysError:
            raise LogError(
                f"{partial.mcap}: {topic} has the message type {msgtype!r}, which is not one "
                "of fcctl's logs"
            ) from None
    with staged_bag(directory, name) as bag:
        write_bag(bag, _topics(read.channels, messages), custom)
    return RecoveredLog(directory / name, counts, last / 1e9, read.stopped)


def _topics(
    channels: dict[int, tuple[str, str]], messages: Sequence[tuple[int, int, bytes]]
) -> list[_EncodedTopic]:
    """The messages per channel, in the channels' order, as the writer takes them (it merges
    them into time order again, as the killed writer had them)."""
    topics = []
    for channel_id, (topic, msgtype) in channels.items():
        mine = [(stamp, data) for channel, stamp, data in messages if channel == channel_id]
        offsets = np.zeros(len(mine) + 1, dtype=np.int64)
        np.cumsum([len(data) for _, data in mine], out=offsets[1:])
        stamps = np.array([stamp for stamp, _ in mine], dtype=np.int64)
        encoded = EncodedMessages(b"".join(data for _, data in mine), offsets)
        topics.append(_EncodedTopic(topic, msgtype, stamps, encoded))
    return topics
