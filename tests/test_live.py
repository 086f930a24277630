"""`fcctl simulate --live`: a real fcctl process serves the run, a real WebSocket client
(`websockets`) watches it as Foxglove would, and what it received is checked against the logs
the run wrote, read afterwards by the `mcap` reader.

The client speaks the Foxglove WebSocket protocol as foxglove-sdk 0.30 serves it (subprotocol
``foxglove.sdk.v1``; JSON ``serverInfo``, ``advertise``, ``status``, ``subscribe``; binary
message data: opcode 1, subscription id u32, log time u64 ns, payload). Everything is on the
loopback interface, every wait is bounded.
"""

from __future__ import annotations

import asyncio
import json
import math
import os
import signal
import socket
import struct
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import websockets
from mcap.reader import make_reader
from websockets.asyncio.client import ClientConnection

from fcctl.logs import typestore
from fcctl.logs.live import BATCH_S, Pacer, in_time_order
from fcctl.logs.scene import ROBOT_DESCRIPTION, TF_STATIC
from fcctl.logs.writer import encode_stage
from tests.conftest import REPO

SUBPROTOCOL = "foxglove.sdk.v1"
STAGES = ["none", "4.2", "4.3", "4.4"]
#: Short stages at 2.5x real time: 0.6 s of pacing each; the loop runs ~20x faster than that.
#: (At 5x, 0.3 s a stage, one stall of the server of 0.2 s at the start of a stage, seen once
#: in a clean-clone CI run, left too little of the stage paced for the wall-clock check.)
DURATION, SPEED = 1.5, 2.5
#: The run both the live and the plain process simulate.
RUN = ("simulate", "--stage", "all", "--set", f"task.duration={DURATION}")
#: Longest wait for any one thing the server should do [s] (a loaded machine is slow).
TIMEOUT = 60.0
MESSAGE_DATA = 1


def _fcctl(*argv: str) -> list[str]:
    return [sys.executable, "-m", "fcctl", *argv]


ENV = {**os.environ, "PYTHONPATH": str(REPO)}


@dataclass
class Received:
    """What one client saw: the JSON operations in order, and every message (session number,
    topic, log time, payload, monotonic time of receipt)."""

    ops: list[dict] = field(default_factory=list)
    channels: dict[int, dict] = field(default_factory=dict)
    messages: list[tuple[int, str, int, bytes, float]] = field(default_factory=list)
    sessions: list[str] = field(default_factory=list)

    def of(self, session: int) -> list[tuple[str, int, bytes, float]]:
        return [(t, lt, p, w) for s, t, lt, p, w in self.messages if s == session]


class Client:
    """A Foxglove WebSocket client: subscribes to the topics it is told, records the rest."""

    def __init__(self, url: str, topics: set[str] | None = None) -> None:
        self.url, self.topics, self.seen = url, topics, Received()
        self._subscriptions: dict[int, str] = {}

    async def run(self, stop: asyncio.Event | None = None) -> None:
        async with websockets.connect(
            self.url, subprotocols=[SUBPROTOCOL], max_size=None, open_timeout=TIMEOUT
        ) as ws:
            assert ws.subprotocol == SUBPROTOCOL
            while stop is None or not stop.is_set():
                try:
                    frame = await asyncio.wait_for(ws.recv(), TIMEOUT)
                except websockets.ConnectionClosed:
                    return
                if isinstance(frame, str):
                    await self._control(ws, json.loads(frame))
                elif frame[0] == MESSAGE_DATA:
                    _, subscription, log_time = struct.unpack_from("<BIQ", frame)
                    self.seen.messages.append(
                        (
                            len(self.seen.sessions) - 1,
                            self._subscriptions[subscription],
                            log_time,
                            bytes(frame[13:]),
                            time.monotonic(),
                        )
                    )

    async def _control(self, ws: ClientConnection, op: dict) -> None:
        self.seen.ops.append(op)
        if op["op"] == "serverInfo":
            self.seen.sessions.append(op["sessionId"])
        elif op["op"] == "advertise":
            wanted = []
            for channel in op["channels"]:
                self.seen.channels[channel["id"]] = channel
                if self.topics is None or channel["topic"] in self.topics:
                    sid = len(self._subscriptions) + 1
                    self._subscriptions[sid] = channel["topic"]
                    wanted.append({"id": sid, "channelId": channel["id"]})
            if wanted:
                await ws.send(json.dumps({"op": "subscribe", "subscriptions": wanted}))


async def _live_address(process: asyncio.subprocess.Process) -> str:
    """The URL fcctl says it serves on (its first line on stderr)."""
    assert process.stderr is not None
    line = await asyncio.wait_for(process.stderr.readline(), TIMEOUT)
    text = line.decode()
    assert text.startswith("live: ws://127.0.0.1:"), text
    assert "Foxglove WebSocket" in text
    return text.split()[1]


def _log(path: Path) -> tuple[dict[str, tuple[str, str, str, str]], dict[tuple[str, int], bytes]]:
    """A stage's MCAP file by the mcap reader: per topic (schema name, schema encoding,
    schema text, message encoding), and every message's payload by (topic, log time)."""
    with path.open("rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary is not None
        channels = {
            c.topic: (
                summary.schemas[c.schema_id].name,
                summary.schemas[c.schema_id].encoding,
                summary.schemas[c.schema_id].data.decode(),
                c.message_encoding,
            )
            for c in summary.channels.values()
        }
        messages = {(c.topic, m.log_time): m.data for _, c, m in reader.iter_messages()}
    return channels, messages


@dataclass
class LiveRun:
    """One `fcctl simulate --live --stage all` watched by two clients: `early` connects as
    soon as the server is up and subscribes to everything; `late` connects once the first
    stage is half through and subscribes to the scene's once-only topics only."""

    out: Path
    early: Received
    late: Received
    returncode: int
    stderr: str


@pytest.fixture(scope="module")
def live_run(tmp_path_factory: pytest.TempPathFactory) -> LiveRun:
    out = tmp_path_factory.mktemp("live") / "run"
    argv = _fcctl(
        *RUN, "--out", str(out), "--live", "--speed", str(SPEED), "--live-address", "127.0.0.1:0"
    )

    async def watch() -> LiveRun:
        process = await asyncio.create_subprocess_exec(
            *argv,
            env=ENV,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        try:
            url = await _live_address(process)
            early = Client(url)
            late = Client(url, {ROBOT_DESCRIPTION, TF_STATIC})
            early_task = asyncio.create_task(early.run())

            async def late_watch() -> None:  # from half-way through the first stage
                deadline = time.monotonic() + TIMEOUT
                while not any(m[2] >= DURATION / 2 * 1e9 for m in early.seen.messages):
                    assert time.monotonic() < deadline, "no message from the first stage"
                    await asyncio.sleep(0.005)
                await late.run()

            late_task = asyncio.create_task(late_watch())
            _, stderr = await asyncio.wait_for(process.communicate(), 5 * TIMEOUT)
            await asyncio.wait_for(asyncio.gather(early_task, late_task), TIMEOUT)
        finally:
            if process.returncode is None:
                process.kill()
                await process.wait()
        return LiveRun(out, early.seen, late.seen, process.returncode or 0, stderr.decode())

    return asyncio.run(watch())


def test_the_run_completes_and_writes_its_logs(live_run: LiveRun) -> None:
    assert live_run.returncode == 0, live_run.stderr
    summary = json.loads((live_run.out / "summary.json").read_text())
    assert summary["status"] == "complete"
    assert sorted(summary["stages"]) == sorted(STAGES)
    assert "Traceback" not in live_run.stderr


def test_every_channel_is_a_log_topic_with_the_logs_schema(live_run: LiveRun) -> None:
    """Topic, schema name, schema encoding, schema text and message encoding of every
    advertised channel are those of the stage's MCAP file, and every log topic is served."""
    advertised = {
        c["topic"]: (c["schemaName"], c["schemaEncoding"], c["schema"], c["encoding"])
        for c in live_run.early.channels.values()
    }
    for stage in STAGES:
        logged, _ = _log(live_run.out / stage / f"{stage}.mcap")
        assert advertised == logged, stage


def test_each_stage_is_a_session_announced_by_a_status(live_run: LiveRun) -> None:
    """One serverInfo per stage (a new session id each: Foxglove resets, the stage's time
    starts at 0 again), each stage named by a status message."""
    seen = live_run.early
    assert seen.ops[0]["op"] == "serverInfo"
    assert len(seen.sessions) == len(STAGES) == len(set(seen.sessions))
    statuses = [op["message"] for op in seen.ops if op["op"] == "status"]
    for k, stage in enumerate(STAGES, 1):
        assert any(f"stage {stage} ({k} of {len(STAGES)})" in text for text in statuses)


def test_the_messages_are_the_logs_byte_for_byte(live_run: LiveRun) -> None:
    """Every message received is the log's message of that topic at that log time, and most
    of each stage's messages arrive (the server drops the oldest only for a client that
    falls behind by ~1000 messages)."""
    for session, stage in enumerate(STAGES):
        _, logged = _log(live_run.out / stage / f"{stage}.mcap")
        received = live_run.early.of(session)
        for topic, log_time, payload, _ in received:
            assert logged.get((topic, log_time)) == payload, (stage, topic, log_time)
        assert len({(t, lt) for t, lt, _, _ in received}) > 0.8 * len(logged), stage
        assert {t for t, _ in logged} == {t for t, _, _, _ in received}, stage


def test_a_sample_decodes_to_the_logs_messages(live_run: LiveRun) -> None:
    """Decoded with rosbags' typestore, a sample of each topic equals the log's message at
    that log time, and carries it as its header stamp; the controller state names the
    session's stage."""
    store = typestore()
    for session, stage in enumerate(STAGES):
        types = {
            topic: t[0] for topic, t in _log(live_run.out / stage / f"{stage}.mcap")[0].items()
        }
        _, logged = _log(live_run.out / stage / f"{stage}.mcap")
        by_topic: dict[str, list[tuple[int, bytes]]] = {}
        for topic, log_time, payload, _ in live_run.early.of(session):
            by_topic.setdefault(topic, []).append((log_time, payload))
        for topic, messages in by_topic.items():
            for log_time, payload in messages[:: max(1, len(messages) // 5)]:
                live = store.deserialize_cdr(payload, types[topic])
                log = store.deserialize_cdr(logged[(topic, log_time)], types[topic])
                assert repr(live) == repr(log)
                header = getattr(live, "header", None)
                if header is None and getattr(live, "transforms", None):
                    header = live.transforms[0].header
                if header is not None:
                    assert header.stamp.sec * 10**9 + header.stamp.nanosec == log_time
                if topic == "/fcctl/controller/state":
                    assert live.stage == stage


def test_a_late_subscriber_gets_the_robot_description(live_run: LiveRun) -> None:
    """A client that subscribes half-way through the first stage still gets
    /robot_description and /tf_static of it (the log's messages, at the stage's first log
    time), as a transient-local topic's late subscriber does, and those of every stage
    after."""
    late = live_run.late
    for session, stage in enumerate(STAGES):
        _, logged = _log(live_run.out / stage / f"{stage}.mcap")
        got = {(t, lt): p for t, lt, p, _ in late.of(session)}
        for topic in (ROBOT_DESCRIPTION, TF_STATIC):
            assert got.get((topic, 0)) == logged[(topic, 0)], (stage, topic)
    assert {t for _, t, _, _, _ in late.messages} == {ROBOT_DESCRIPTION, TF_STATIC}


def test_the_messages_come_at_real_time_times_the_speed(live_run: LiveRun) -> None:
    """Pacing: per stage, the wall time over which the messages arrive is at least half the
    simulated time they span divided by the speed. Receipt can only be later than sending,
    so this fails spuriously only if the stage's first message is held up on the way by more
    than ~0.3 s while its last is not; unpaced, the stage would arrive in a burst well under
    that (the loop runs ~20x faster than 2.5x real time). That the server is never ahead of
    real time x speed by more than a batch is checked exactly, with a clock the test
    controls (`test_the_pacer_is_never_ahead_and_at_most_a_batch_late`)."""
    for session, stage in enumerate(STAGES):
        received = live_run.early.of(session)
        first = min(received, key=lambda m: m[3])
        last = max(received, key=lambda m: m[3])
        span_s = (max(m[1] for m in received) - min(m[1] for m in received)) * 1e-9
        assert span_s > 0.8 * DURATION, stage
        wall_s = last[3] - first[3]
        assert wall_s >= 0.5 * span_s / SPEED, (stage, wall_s, span_s)


def test_the_logs_are_those_of_a_run_without_live(live_run: LiveRun, tmp_path: Path) -> None:
    """--live changes nothing on disk: the same messages in every stage's log, the same
    metadata.yaml, the same summary but for the wall-clock timings."""
    plain = tmp_path / "plain"
    subprocess.run(
        _fcctl(*RUN, "--out", str(plain), "-q"),
        env=ENV,
        check=True,
        timeout=5 * TIMEOUT,
        stdin=subprocess.DEVNULL,
    )
    for stage in STAGES:
        assert _log(plain / stage / f"{stage}.mcap") == _log(live_run.out / stage / f"{stage}.mcap")
        meta = "metadata.yaml"
        assert (plain / stage / meta).read_text() == (live_run.out / stage / meta).read_text()

    def untimed(path: Path) -> dict:
        summary = json.loads(path.read_text())
        for metrics in summary["stages"].values():
            metrics.pop("timing")
        return summary

    assert untimed(plain / "summary.json") == untimed(live_run.out / "summary.json")


# --- in-process: the pacing and the encoding, exactly --------------------------------------


class FakeClock:
    """A monotonic clock that only sleep advances."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        assert seconds > 0.0
        self.now += seconds


@pytest.mark.parametrize("speed", [0.5, 1.0, 20.0])
def test_the_pacer_is_never_ahead_and_at_most_a_batch_late(speed: float) -> None:
    """Each message is released no earlier than its log time / speed after the stage's
    start, and no later than one batch (`BATCH_S` of log time) after that, when the
    simulation keeps up."""
    from fcctl.config import load_experiment
    from fcctl.experiment.runner import run_stage

    clock = FakeClock()
    pacer = Pacer(speed, clock=clock, sleep=clock.sleep)
    record = run_stage(load_experiment(None, ["task.duration=0.5"]).config).record
    pacer.start()
    start = clock.now
    released = [
        (stamp, clock.now - start)
        for _, stamp, _ in in_time_order(encode_stage(record, 1, None), pacer)
    ]
    assert len(released) > 1000
    assert [s for s, _ in released] == sorted(s for s, _ in released)
    for log_time, at in released:
        due = log_time * 1e-9 / speed
        assert due - 1e-9 <= at <= due + BATCH_S / speed + 1e-9


def test_a_stopped_pacer_does_not_wait() -> None:
    clock = FakeClock()
    stop = [False]
    pacer = Pacer(1.0, lambda: stop[0], clock=clock, sleep=clock.sleep)
    pacer.wait(0.3)
    assert clock.now == pytest.approx(100.3)
    stop[0] = True
    pacer.wait(1000.0)
    assert clock.now == pytest.approx(100.3)


@pytest.mark.parametrize("speed", [0.0, -1.0, math.nan, math.inf])
def test_a_bad_speed_is_refused(speed: float) -> None:
    from fcctl.errors import ConfigError

    with pytest.raises(ConfigError, match="--speed"):
        Pacer(speed)


def test_pieces_encode_to_the_whole_records_messages() -> None:
    """Encoding a record piece by piece (cut as `fcctl.experiment.live` cuts it, with a plant
    decimation and a /tf stride that do not divide the piece) gives exactly the messages of
    encoding it whole, as the log does."""
    from fcctl.config import load_experiment
    from fcctl.experiment.live import LiveStage
    from fcctl.experiment.runner import run_stage
    from fcctl.experiment.scene import stage_scene

    config = load_experiment(
        None, ["task.duration=0.4", "logging.plant_decimation=3", "logging.tf_rate=70"]
    ).config
    pieces: list = []

    class Server:
        def begin_stage(self, label: str, topics: object) -> None:
            pass

        def send(self, encoded: list, pacer: object) -> None:
            pieces.extend(encoded)

    observer = LiveStage(Server(), Pacer(1.0), config, "test")  # type: ignore[arg-type]
    observer.cycles = 7  # pieces that are no multiple of the decimations
    record = run_stage(config, observer=observer).record
    whole = encode_stage(record, 3, stage_scene(config, record))

    def messages(encoded: list) -> Iterator[tuple[str, int, bytes]]:
        for e in encoded:
            for i, stamp in enumerate(e.stamps_ns.tolist()):
                yield e.name, stamp, e.messages.message(i)

    assert sorted(messages(pieces)) == sorted(messages(whole))


# --- the process's edges: bad options, a port in use, Ctrl-C ------------------------------


def test_a_port_in_use_is_refused_before_anything_is_written(tmp_path: Path) -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        result = subprocess.run(
            _fcctl(
                "simulate",
                "--set",
                "task.duration=0.5",
                "--out",
                str(tmp_path / "run"),
                "--live",
                "--live-address",
                f"127.0.0.1:{port}",
            ),
            env=ENV,
            capture_output=True,
            text=True,
            timeout=TIMEOUT,
            stdin=subprocess.DEVNULL,
        )
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and f"127.0.0.1:{port}: --live-address: cannot serve there" in lines[0]
    assert "in use" in lines[0]
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("signame", ["SIGINT", "SIGTERM"])
def test_an_interrupted_live_run_ends_cleanly(signame: str, tmp_path: Path) -> None:
    """Ctrl-C or SIGTERM while a stage is served at real time: the stage is interrupted and
    logged as such, the server closes the connection, the process ends at once (exit 1)."""
    out = tmp_path / "run"
    argv = _fcctl("simulate", "--out", str(out), "--live", "--live-address", "127.0.0.1:0")

    async def watch() -> tuple[int, str, Received, float]:
        process = await asyncio.create_subprocess_exec(
            *argv, env=ENV, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE
        )
        try:
            client = Client(await _live_address(process))
            task = asyncio.create_task(client.run())
            deadline = time.monotonic() + TIMEOUT
            while not any(m[2] >= 0.3e9 for m in client.seen.messages):  # 0.3 s in, at 1x
                assert time.monotonic() < deadline
                await asyncio.sleep(0.01)
            sent = time.monotonic()
            process.send_signal(getattr(signal, signame))
            _, stderr = await asyncio.wait_for(process.communicate(), TIMEOUT)
            ended = time.monotonic() - sent
            await asyncio.wait_for(task, TIMEOUT)  # the server closed the connection
        finally:
            if process.returncode is None:
                process.kill()
                await process.wait()
        return process.returncode or 0, stderr.decode(), client.seen, ended

    code, stderr, seen, ended = asyncio.run(watch())
    assert code == 1, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    assert (out / "none.interrupted" / "none.interrupted.mcap").is_file()
    assert ended < 10.0  # not the remaining 11 s of the stage at real time
    _, logged = _log(out / "none.interrupted" / "none.interrupted.mcap")
    for topic, log_time, payload, _ in seen.of(0):
        assert logged.get((topic, log_time)) == payload
