"""Serving a stage's messages live over the Foxglove SDK's WebSocket server (`fcctl simulate
--live`, docs/live.md).

What a client sees is what the stage's log holds: one channel per topic of the log, with the
same topic name, schema name, schema encoding (``ros2msg``), schema text (`writer.definition`)
and message encoding (``cdr``), and the same CDR payloads at the same log times, because the
messages are encoded by the writer's own function (`writer.encode_stage`) from the rows of the
record that are final. `LiveServer.send` gives them to the server in time order, in batches of
`BATCH_S` of log time, each when `Pacer` says it is due at real time × speed. The scene's
once-only topics (/robot_description, /tf_static) are sent when the stage starts and again
whenever a client subscribes to them, as a transient-local publisher's would be (to every
subscriber of the topic: the SDK's Python API names no single client to send to, and a
repeated URDF or static transform changes nothing for the others).

Each stage is one session of the server: when the next stage starts, the session is cleared
(clients reset their state, as Foxglove does when another file is opened; the channels stay)
and the stage's log times start again at 0, as in its log file. A status message names the
stage.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sequence

import foxglove
import numpy as np
from foxglove import Channel, Schema
from foxglove.websocket import ChannelView, Client, ServerListener, StatusLevel

from fcctl import addresses
from fcctl.errors import ConfigError
from fcctl.logs.mcap_file import MESSAGE_ENCODING, SCHEMA_ENCODING, time_order
from fcctl.logs.scene import SCENE_TOPICS
from fcctl.logs.topics import ALL_TOPICS
from fcctl.logs.writer import LATCHED_TOPICS, _EncodedTopic, definition

#: The address `fcctl simulate --live` serves on unless told otherwise.
DEFAULT_HOST, DEFAULT_PORT = "127.0.0.1", 8765

#: Log time per paced batch [s]: a batch is sent when its last message is due, so that no
#: message goes out before its time and none more than this much log time after it.
BATCH_S = 0.02

#: Longest single sleep of the pacing [s], so that a stop request is seen at once.
_SLEEP_SLICE = 0.05


def log_topics(groups: Iterable[str]) -> list[tuple[str, str]]:
    """(topic, msgtype) of every topic of a stage log whose record has these optional groups
    (`fcctl.signals.OPTIONAL_GROUPS`), in the log's order: the signal topics, then the
    scene's (as `write_stage` writes them with a scene)."""
    groups = frozenset(groups)
    topics = [(t.name, t.msgtype) for t in ALL_TOPICS if t.group is None or t.group in groups]
    return topics + list(SCENE_TOPICS)


def parse_address(text: str) -> tuple[str, int]:
    """HOST:PORT of `--live-address` (PORT 0: any free port).

    Raises:
        ConfigError: not HOST:PORT with a port in 0 … 65535 (located at --live-address).
    """
    return addresses.parse_address(text, "--live-address")


def check_speed(speed: float) -> float:
    """`--speed`: simulated time per real time, a finite number > 0.

    Raises:
        ConfigError: zero, negative or not finite (located at --speed).
    """
    if not (math.isfinite(speed) and speed > 0.0):
        raise ConfigError.single(
            f"{speed:g}",
            "must be a finite number > 0 (simulated seconds per real second, e.g. 1 or 0.5)",
            path="--speed",
        )
    return speed


class Pacer:
    """Holds messages back until real time × `speed` has reached their log time.

    `start` marks the moment the stage's simulated time 0 corresponds to; `wait(t)` returns
    once `speed` × (real time since then) ≥ t, at once if that has passed (a simulation slower
    than asked is served as fast as it runs, never faster than asked), or as soon as
    `should_stop` says so (the run was interrupted: its last messages go out unpaced).

    Args:
        speed: simulated seconds per real second, > 0.
        should_stop: polled while waiting; a true value ends every wait at once.
        clock, sleep: the monotonic clock [s] and the sleep to use (tests give their own).
    """

    def __init__(
        self,
        speed: float,
        should_stop: Callable[[], object] | None = None,
        *,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.speed = check_speed(speed)
        self._should_stop = should_stop
        self._clock, self._sleep = clock, sleep
        self._origin = clock()

    def start(self) -> None:
        """Simulated time 0 is now."""
        self._origin = self._clock()

    def wait(self, simulated_s: float) -> None:
        """Return when simulated time `simulated_s` [s] is due (or at once when stopping)."""
        due = self._origin + simulated_s / self.speed
        while not (self._should_stop is not None and self._should_stop()):
            left = due - self._clock()
            if left <= 0.0:
                return
            self._sleep(min(left, _SLEEP_SLICE))


def in_time_order(
    encoded: Sequence[_EncodedTopic], pacer: Pacer | None = None
) -> Iterator[tuple[int, int, bytes]]:
    """(topic index, log time [ns], payload) of every message of `encoded`, in time order
    (equal times in the order of the topics, as in the log), in batches of `BATCH_S` of log
    time: the first message of each batch once `pacer` says the batch's last one is due."""
    stamps = np.concatenate([topic.stamps_ns for topic in encoded]).astype(np.int64)
    topic_of = np.concatenate([np.full(len(t.stamps_ns), k) for k, t in enumerate(encoded)])
    row_of = np.concatenate([np.arange(len(t.stamps_ns)) for t in encoded])
    order = time_order(stamps)  # the log's order
    events = list(
        zip(stamps[order].tolist(), topic_of[order].tolist(), row_of[order].tolist(), strict=True)
    )
    data = [topic.messages.data for topic in encoded]
    offsets = [topic.messages.offsets.tolist() for topic in encoded]
    batch_ns = round(BATCH_S * 1e9)
    end = 0
    for start, (stamp, k, i) in enumerate(events):
        if start == end and pacer is not None:  # a new batch: wait for its last message
            batch = stamp // batch_ns
            end = start + 1
            while end < len(events) and events[end][0] // batch_ns == batch:
                end += 1
            pacer.wait(events[end - 1][0] * 1e-9)
        yield k, stamp, data[k][offsets[k][i] : offsets[k][i + 1]]


class LiveServer:
    """The Foxglove WebSocket server a run is served on, one stage at a time.

    The channels are made before the server starts listening, and kept for the whole run:
    a client then finds them in the server's first advertisement. (With foxglove-sdk 0.30,
    a client that subscribes at once to the first channel advertised after it connected can
    be told the channel is unknown; channels that exist before it connects never are.)

    Args:
        host, port: where to listen (port 0: any free port; `port` says which).
        name: the server's name, shown by Foxglove.
        topics: (topic, msgtype) of the run's logs (`log_topics`), in the log's order.

    Raises:
        ConfigError: the server cannot listen there (the port is in use, say), located at
            --live-address.
    """

    def __init__(self, host: str, port: int, name: str, topics: Sequence[tuple[str, str]]) -> None:
        self._lock = threading.Lock()
        self._channels: dict[str, Channel] = {}
        self._latched: dict[int, tuple[Channel, bytes, int]] = {}  # channel id → message
        self._stages = 0
        self._advertise(topics)
        try:
            self._server = foxglove.start_server(
                name=name, host=host, port=port, server_listener=_Listener(self)
            )
        except RuntimeError as exc:  # the SDK's error for a failed bind
            self._advertise(())
            raise ConfigError.single(
                f"{host}:{port}",
                f"cannot serve there: {exc}; choose another address or port",
                path="--live-address",
            ) from None
        self.host, self.port = host, self._server.port

    @property
    def url(self) -> str:
        """The WebSocket URL clients connect to."""
        return f"ws://{addresses.join_address(self.host, self.port)}"

    def begin_stage(self, label: str, topics: Sequence[tuple[str, str]]) -> None:
        """Start serving a stage with these (topic, msgtype): from the second stage on, a new
        session (clients reset their state: the stage's time starts at 0 again); a status
        message `label`."""
        with self._lock:
            self._latched.clear()
        if self._stages:
            self._server.clear_session()
        self._stages += 1
        self._advertise(topics)
        self._server.publish_status(label, StatusLevel.Info, id="fcctl-stage")

    def send(self, encoded: Sequence[_EncodedTopic], pacer: Pacer | None = None) -> None:
        """Send the messages of `encoded` (`writer.encode_stage`) as `in_time_order` releases them;
        the once-only topics are kept for later subscribers."""
        channels = [self._channels[topic.name] for topic in encoded]
        latched = [topic.name in LATCHED_TOPICS for topic in encoded]
        for k, stamp, payload in in_time_order(encoded, pacer):
            channels[k].log(payload, log_time=stamp)
            if latched[k]:
                with self._lock:
                    self._latched[channels[k].id()] = (channels[k], payload, stamp)

    def close(self) -> None:
        """Unadvertise the channels and stop the server; clients are disconnected."""
        self._advertise(())
        self._server.stop()

    def _advertise(self, topics: Sequence[tuple[str, str]]) -> None:
        """Have exactly one channel per (topic, msgtype): the missing ones made, the others
        closed. (The SDK is called outside the lock: it may call the listener back.)"""
        wanted = dict(topics)
        with self._lock:
            stale = [
                self._channels.pop(topic)
                for topic, channel in list(self._channels.items())
                if wanted.get(topic) != channel.schema_name()
            ]
            self._latched = {k: v for k, v in self._latched.items() if v[0] not in stale}
        for channel in stale:
            channel.close()
        for topic, msgtype in topics:
            if topic not in self._channels:
                schema = Schema(
                    name=msgtype, encoding=SCHEMA_ENCODING, data=definition(msgtype)[0].encode()
                )
                self._channels[topic] = Channel(
                    topic, schema=schema, message_encoding=MESSAGE_ENCODING
                )

    def resend_latched(self, channel_id: int) -> None:
        """A client subscribed to channel `channel_id`: if it is a once-only topic whose
        message was sent, send it again (the server's listener thread calls this)."""
        with self._lock:  # held while sending: the channel is not closed meanwhile
            latched = self._latched.get(channel_id)
            if latched is not None:
                channel, payload, stamp = latched
                channel.log(payload, log_time=stamp)


class _Listener(ServerListener):
    """The server's callbacks (the SDK's no-ops but one): a subscription to a once-only
    topic gets its message again."""

    def __init__(self, server: LiveServer) -> None:
        self._server = server

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        if channel.topic in LATCHED_TOPICS:
            self._server.resend_latched(channel.id)


__all__ = [
    "BATCH_S",
    "DEFAULT_HOST",
    "DEFAULT_PORT",
    "MESSAGE_ENCODING",
    "SCHEMA_ENCODING",
    "LiveServer",
    "Pacer",
    "check_speed",
    "in_time_order",
    "log_topics",
    "parse_address",
]
