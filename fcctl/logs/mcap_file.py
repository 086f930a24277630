"""The MCAP file of a stage bag, written and read in bulk with numpy (https://mcap.dev/spec).

fcctl's messages come encoded in bulk (`fcctl.logs.cdr`), a topic's messages back to back in
one buffer. Handing them to an MCAP writer one by one costs more than encoding them (rosbags'
`Writer`: 0.19 s for the 43 202 messages of a 12 s stage; the `mcap` package's `Writer` with
zstd: 0.18 s), so `write_mcap` builds the file itself: the global log-time order of all
messages first, cut into chunks of about `CHUNK_SIZE` uncompressed bytes, so that every chunk
is a slice of time; inside a chunk, channel after channel, each channel's records together in
time order; each channel's Message records (31 bytes of header before the payload) as one
array of rows, scattered to their places in one buffer; the chunks are slices of it, each
compressed with zstd, on a thread per core (zstd lets go of the GIL).

Why a chunk holds its records channel by channel: the spec leaves the order of the records
in a chunk free (readers order the messages by their log times, through the message indexes
or by sorting a chunk's records), and zstd finds more of the repetition of one channel's
records (one layout, the same header and constants, row after row) when they follow each
other than when all channels are interleaved by time. Measured on stage ``none`` of the
shipped experiment (12 s, 43 202 messages): at zstd level 9 the chunks grouped this way are
1.4 % smaller than interleaved by time, and level 9 is 2.8 % smaller than level 1. Either
alone leaves the stage over 4·10⁶ bytes (4.02·10⁶ at level 9 interleaved, 4.12·10⁶ at level 1
grouped); both together keep every stage of it under (`benchmarks/bench_logs.py` prints the
four). The message indexes, 16 bytes a message and uncompressed by the spec, are 0.69 MB of
a stage, whatever the layout.

The layout is the one rosbags' MCAP writer gives a rosbag2 bag (profile ``ros2``, ``cdr``
channels, ``ros2msg`` schemas, schema ids in the order of first use, channel ids 1 … n in topic
order, the Schema and Channel records at the start of the first chunk so that a file cut
short still says what its chunks hold, one ``rosbag2`` Metadata record), plus what the spec
offers for checking it: CRCs of every chunk's records, of the data section and of the
summary. After each chunk come its Message Index records (one per channel); the summary holds
the Schemas, Channels, Chunk Indexes, the Metadata Index and the Statistics, and the Summary
Offsets point at each group.

`read_mcap` is the reverse for the files it can take that way: the summary's chunk indexes,
each chunk decompressed once, the message indexes to find each channel's records, the
payloads joined per channel. A file of another shape (no summary, no message indexes, a
channel out of time order, another compression) gives None, for the caller's general reader;
a file of this shape that is damaged (cut short, a CRC or an index that does not match) gives
a `LogError` that names it.
"""

from __future__ import annotations

import os
import struct
import sys
import zlib
from collections import deque
from collections.abc import Collection, Iterator, Mapping, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path
from typing import BinaryIO

import numpy as np
from numpy.lib.stride_tricks import as_strided, sliding_window_view

from fcctl.logs.errors import LogError

if sys.version_info >= (3, 14):
    from compression import zstd
else:  # the standard library's zstd, backported (rosbags reads zstd chunks through it too)
    from backports import zstd

MAGIC = b"\x89MCAP0\r\n"

# Record opcodes of the spec.
HEADER, FOOTER, SCHEMA, CHANNEL, MESSAGE, CHUNK, MESSAGE_INDEX, CHUNK_INDEX = range(1, 9)
STATISTICS, METADATA, METADATA_INDEX, SUMMARY_OFFSET, DATA_END = 0x0B, 0x0C, 0x0D, 0x0E, 0x0F

#: Schema encoding and message encoding of every channel (a rosbag2 bag's).
SCHEMA_ENCODING, MESSAGE_ENCODING = "ros2msg", "cdr"

#: A chunk is closed after the record that takes it beyond this many uncompressed bytes
#: (rosbags' MCAP writer does the same; `fcctl.logs.recovery` reads whole chunks back).
CHUNK_SIZE = 2**20

#: zstd settings of the chunks: level 9 (its lazy2 search), matches of at least 6 bytes, a hash
#: table of 2¹⁹ entries and one search attempt (2¹) instead of level 9's 2⁵. Measured with zstd
#: 1.6.0 on the chunks of the stages none and 4.2 (channel by channel), against these settings:
#: level 1 gives 4.6–5.3 % more bytes, level 3 2.6–2.9 %, level 6 0.2–0.6 % (in as much time),
#: level 9 as it comes within 0.3 % in 1.4 times the time, level 12 in 2.2–2.6 times; a smaller
#: hash table loses 0.3 % (2¹⁸) to 4 % (2¹⁶), a larger one gains nothing.
ZSTD_LEVEL = 9
ZSTD_MIN_MATCH = 6
ZSTD_HASH_LOG = 19
ZSTD_SEARCH_LOG = 1

#: Opcode, record length, channel id, sequence, log time, publish time: a Message record's
#: bytes before its payload.
_MESSAGE_HEADER = np.dtype(
    [
        ("opcode", "u1"),
        ("length", "<u8"),
        ("channel", "<u2"),
        ("sequence", "<u4"),
        ("log_time", "<u8"),
        ("publish_time", "<u8"),
    ]
)
_HEADER_SIZE = _MESSAGE_HEADER.itemsize  # 31
_FOOTER_SIZE = 1 + 8 + 8 + 8 + 4  # opcode, length, summary start, summary offset start, crc
_DATA_END_SIZE = 1 + 8 + 4
_NONE = 2**63 - 1  # rosbags' "no message yet" start time


@dataclass(frozen=True)
class ChannelData:
    """One channel's messages, in log-time order.

    Attributes:
        topic: topic name.
        schema_name: message type, e.g. ``geometry_msgs/msg/PoseStamped``.
        schema_data: the ros2msg definition of the type.
        metadata: the channel's metadata (``offered_qos_profiles``).
        stamps_ns: (n,) int64 log times [ns], also the publish times.
        data: the n payloads back to back.
        offsets: (n + 1,) int64; payload i is ``data[offsets[i]:offsets[i + 1]]``.
    """

    topic: str
    schema_name: str
    schema_data: bytes
    metadata: Mapping[str, str]
    stamps_ns: np.ndarray
    data: bytes
    offsets: np.ndarray


def _u32(value: int) -> bytes:
    return struct.pack("<I", value)


def _string(text: str | bytes) -> bytes:
    raw = text.encode() if isinstance(text, str) else text
    return _u32(len(raw)) + raw


def _map(items: Mapping[str, str]) -> bytes:
    body = b"".join(_string(k) + _string(v) for k, v in items.items())
    return _u32(len(body)) + body


def _record(opcode: int, body: bytes) -> bytes:
    return struct.pack("<BQ", opcode, len(body)) + body


def _place_records(
    buffer: np.ndarray, positions: np.ndarray, channel_id: int, channel: ChannelData
) -> None:
    """Write the channel's Message records into `buffer` (uint8), record i at `positions[i]`."""
    n = len(channel.stamps_ns)
    sizes = np.diff(channel.offsets)
    header = np.empty(n, dtype=_MESSAGE_HEADER)
    header["opcode"] = MESSAGE
    header["length"] = _HEADER_SIZE - 9 + sizes
    header["channel"] = channel_id
    header["sequence"] = 0
    header["log_time"] = channel.stamps_ns
    header["publish_time"] = channel.stamps_ns
    if n and np.all(sizes == sizes[0]):  # rows of one size (fcctl's topics): one scatter
        width = _HEADER_SIZE + int(sizes[0])
        rows = np.empty((n, width), dtype=np.uint8)
        rows[:, :_HEADER_SIZE] = header.view(np.uint8).reshape(n, _HEADER_SIZE)
        rows[:, _HEADER_SIZE:] = np.frombuffer(channel.data, np.uint8).reshape(n, -1)
        # Row i of this view is buffer[i:i + width]; the records do not overlap.
        windows = as_strided(buffer, (len(buffer) - width + 1, width), (1, 1), writeable=True)
        windows[positions] = rows
        return
    heads = header.view(np.uint8).reshape(n, _HEADER_SIZE)
    data = np.frombuffer(channel.data, np.uint8)
    bounds = channel.offsets.tolist()
    for i, at in enumerate(positions.tolist()):
        buffer[at : at + _HEADER_SIZE] = heads[i]
        buffer[at + _HEADER_SIZE : at + _HEADER_SIZE + bounds[i + 1] - bounds[i]] = data[
            bounds[i] : bounds[i + 1]
        ]


def chunk_bounds(ends: np.ndarray) -> np.ndarray:
    """Where the chunks begin and end: `ends` are the records' ends in the buffer, in time
    order; a chunk ends with the record that takes it beyond `CHUNK_SIZE` bytes from its
    start. Returns the indices of the chunks' first records and, last, the record count (one
    empty chunk for no records: the schemas and channels still get theirs)."""
    bounds, first, start = [0], 0, 0
    while first < len(ends):
        first = min(len(ends), int(np.searchsorted(ends, start + CHUNK_SIZE, side="right")) + 1)
        start = int(ends[first - 1])
        bounds.append(first)
    return np.array(bounds if len(bounds) > 1 else [0, 0], dtype=np.int64)


def grouped(ids: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """The order that puts each chunk's records channel by channel, in channel id order, each
    channel's in the order it had (a stable sort per chunk): `ids` are the records' channels in
    time order, `bounds` the chunks' (`chunk_bounds`)."""
    order = np.empty(len(ids), dtype=np.intp)
    for first, last in pairwise(bounds.tolist()):
        order[first:last] = first + np.argsort(ids[first:last], kind="stable")
    return order


def time_order(stamps: np.ndarray) -> np.ndarray:
    """The order of a log's messages: `stamps` are the channels' log times one channel after
    the other (each channel's in time order); the indices sort them by time, equal times in
    channel order (a stable sort of sorted runs)."""
    return np.argsort(stamps, kind="stable")


def write_mcap(
    path: Path,
    channels: Sequence[ChannelData],
    metadata: Sequence[tuple[str, Mapping[str, str]]],
    library: str,
) -> None:
    """Write the MCAP file `path` (which must not exist) with these channels, in this order,
    and Metadata records; the messages sorted by log time (equal times in channel order) and cut
    into chunks, each chunk's records channel by channel.

    Raises:
        OSError: the file exists or cannot be written.
    """
    schema_ids: dict[str, int] = {}
    schemas, channel_records = [], []
    for channel_id, channel in enumerate(channels, start=1):
        if channel.schema_name not in schema_ids:
            schema_ids[channel.schema_name] = len(schema_ids) + 1
            schemas.append(
                _record(
                    SCHEMA,
                    struct.pack("<H", schema_ids[channel.schema_name])
                    + _string(channel.schema_name)
                    + _string(SCHEMA_ENCODING)
                    + _string(channel.schema_data),
                )
            )
        channel_records.append(
            _record(
                CHANNEL,
                struct.pack("<HH", channel_id, schema_ids[channel.schema_name])
                + _string(channel.topic)
                + _string(MESSAGE_ENCODING)
                + _map(channel.metadata),
            )
        )
    prefix = b"".join(schemas) + b"".join(channel_records)  # at the start of the first chunk

    # The global order cut into chunks, each chunk's records channel by channel, then every
    # record written at its place in one buffer (the prefix first): the chunks are slices of it.
    stamps = np.concatenate([c.stamps_ns for c in channels]).astype(np.int64)
    ids = np.concatenate(
        [np.full(len(c.stamps_ns), i, dtype=np.uint16) for i, c in enumerate(channels, 1)]
    )
    sizes = np.concatenate([np.diff(c.offsets) + _HEADER_SIZE for c in channels]).astype(int)
    order = time_order(stamps)
    chunks = chunk_bounds(len(prefix) + np.cumsum(sizes[order]))
    order = order[grouped(ids[order], chunks)]
    stamps, ids, sizes = stamps[order], ids[order], sizes[order]
    ends = len(prefix) + np.cumsum(sizes)
    placed = np.empty(len(order), dtype=np.int64)
    placed[order] = ends - sizes  # where each channel's records go, in channel order
    buffer = np.empty(len(prefix) + int(sizes.sum()), dtype=np.uint8)
    buffer[: len(prefix)] = np.frombuffer(prefix, np.uint8)
    base = 0
    for channel_id, channel in enumerate(channels, start=1):
        count = len(channel.stamps_ns)
        _place_records(buffer, placed[base : base + count], channel_id, channel)
        base += count
    messages = (buffer.data, stamps, ids, sizes, ends, chunks)

    with open(path, "xb") as stream:
        _write_file(stream, channels, schemas, channel_records, prefix, metadata, library, messages)


def _write_file(
    stream: BinaryIO,
    channels: Sequence[ChannelData],
    schemas: list[bytes],
    channel_records: list[bytes],
    prefix: bytes,
    metadata: Sequence[tuple[str, Mapping[str, str]]],
    library: str,
    messages: tuple[memoryview, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
) -> None:
    """The file of `write_mcap`, written to `stream` chunk by chunk as they are made, so that
    a process killed meanwhile leaves its whole chunks (`fcctl.logs.recovery`). `messages`:
    every Message record placed in one buffer (after `prefix`), per message in file order its
    log time, channel id, record size and record end in the buffer, and the chunks' bounds
    (`chunk_bounds`)."""
    view, stamps, ids, sizes, ends, bounds = messages
    n = len(stamps)
    out = _Output(stream)
    out.write(MAGIC)
    out.write(_record(HEADER, _string("ros2") + _string(library)))
    chunk_indexes: list[bytes] = []
    spans = []  # per chunk: its first and last record, and its bytes in the buffer
    for first, last in pairwise(bounds.tolist()):
        start = int(ends[first] - sizes[first]) if first else 0
        spans.append((first, last, start, int(ends[last - 1]) if last > first else len(prefix)))
    packed = _compressed([view[start:stop] for _, _, start, stop in spans])
    for (first, last, start, stop), compressed in zip(spans, packed, strict=True):
        where = ends[first:last] - sizes[first:last] - start
        position = out.position
        chunk, indexes, chunk_index = _chunk_records(
            view[start:stop], compressed, stamps[first:last], ids[first:last], where, position
        )
        chunk_indexes.append(chunk_index)
        out.write(chunk)
        for index in indexes:
            out.write(index)

    metadata_indexes = []
    for name, items in metadata:
        record = _record(METADATA, _string(name) + _map(items))
        metadata_indexes.append(
            _record(METADATA_INDEX, struct.pack("<QQ", out.position, len(record)) + _string(name))
        )
        out.write(record)
    out.write(_record(DATA_END, _u32(out.crc)))
    position = out.position

    counts = np.bincount(ids, minlength=len(channels) + 1)[1:].tolist()
    per_channel = b"".join(struct.pack("<HQ", i, c) for i, c in enumerate(counts, start=1))
    statistics = _record(
        STATISTICS,
        struct.pack(
            "<QHIIII",
            n,
            len(schemas),
            len(channels),
            0,
            len(metadata),
            len(chunk_indexes),
        )
        + struct.pack("<QQ", int(stamps.min()) if n else _NONE, int(stamps.max()) if n else 0)
        + _u32(len(per_channel))
        + per_channel,
    )
    groups = [
        (SCHEMA, schemas),
        (CHANNEL, channel_records),
        (CHUNK_INDEX, chunk_indexes),
        (METADATA_INDEX, metadata_indexes),
        (STATISTICS, [statistics]),
    ]
    summary_start = position
    summary, summary_offsets = [], []
    for opcode, records in groups:
        group = b"".join(records)
        if group:
            summary_offsets.append(
                _record(SUMMARY_OFFSET, struct.pack("<BQQ", opcode, position, len(group)))
            )
            summary.append(group)
            position += len(group)
    summary_offset_start = position
    summary_bytes = b"".join(summary) + b"".join(summary_offsets)
    footer = struct.pack("<BQQQ", FOOTER, 20, summary_start, summary_offset_start)
    summary_crc = zlib.crc32(footer, zlib.crc32(summary_bytes))
    for part in (summary_bytes, footer, _u32(summary_crc), MAGIC):
        out.write(part)


def _threads(chunks: int) -> int:
    """Threads that compress the chunks: one per core the process may run on, at most one a
    chunk."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return max(1, min(chunks, cores or 1))


def _compressed(raws: Sequence[memoryview]) -> Iterator[bytes]:
    """The chunks `raws` compressed, in order, each as soon as it and those before it are
    done: `_threads` of them compressing at a time, and at most one more submitted (a stage's
    compressed chunks are not all held at once; the threads are gone when it returns)."""
    threads = _threads(len(raws))
    with ThreadPoolExecutor(max_workers=threads) as pool:
        pending: deque[Future[bytes]] = deque()
        for raw in raws:
            pending.append(pool.submit(_compress, raw))
            if len(pending) > threads:
                yield pending.popleft().result()
        while pending:
            yield pending.popleft().result()


def _compress(raw: memoryview) -> bytes:
    return zstd.compress(
        raw,
        options={
            zstd.CompressionParameter.compression_level: ZSTD_LEVEL,
            zstd.CompressionParameter.min_match: ZSTD_MIN_MATCH,
            zstd.CompressionParameter.hash_log: ZSTD_HASH_LOG,
            zstd.CompressionParameter.search_log: ZSTD_SEARCH_LOG,
        },
    )


def _chunk_records(
    raw: memoryview,
    compressed: bytes,
    stamps: np.ndarray,
    ids: np.ndarray,
    where: np.ndarray,
    position: int,
) -> tuple[bytes, list[bytes], bytes]:
    """The Chunk record of `raw` (its records: log times `stamps`, channel ids `ids`, at
    `where` in it), its Message Index records and its Chunk Index, the chunk to be written at
    byte `position` of the file."""
    begin, end = (int(stamps.min()), int(stamps.max())) if len(stamps) else (0, 0)
    chunk = _record(
        CHUNK,
        struct.pack("<QQQI", begin, end, len(raw), zlib.crc32(raw))
        + _string("zstd")
        + struct.pack("<Q", len(compressed))
        + compressed,
    )
    indexes, index_offsets = [], []
    index_position = position + len(chunk)
    for channel_id in np.flatnonzero(np.bincount(ids)).tolist():  # (no np.unique: it
        # imports numpy.ma, which `fcctl simulate` does without)
        mine = ids == channel_id
        pairs = np.empty((int(mine.sum()), 2), dtype="<u8")
        pairs[:, 0], pairs[:, 1] = stamps[mine], where[mine]
        entries = pairs.tobytes()
        index = _record(MESSAGE_INDEX, struct.pack("<HI", channel_id, len(entries)) + entries)
        index_offsets.append(struct.pack("<HQ", channel_id, index_position))
        index_position += len(index)
        indexes.append(index)
    offsets = b"".join(index_offsets)
    chunk_index = _record(
        CHUNK_INDEX,
        struct.pack("<QQQQ", begin, end, position, len(chunk))
        + _u32(len(offsets))
        + offsets
        + struct.pack("<Q", index_position - position - len(chunk))
        + _string("zstd")
        + struct.pack("<QQ", len(compressed), len(raw)),
    )
    return chunk, indexes, chunk_index


class _Output:
    """A stream written to, with the bytes written so far and their CRC32."""

    def __init__(self, stream: BinaryIO) -> None:
        self._stream = stream
        self.position = 0
        self.crc = 0

    def write(self, data: bytes | memoryview) -> None:
        self._stream.write(data)
        self.position += len(data)
        self.crc = zlib.crc32(data, self.crc)


@dataclass(frozen=True)
class ChannelMessages:
    """What `read_mcap` gives for one topic: the payloads in log-time order.

    Attributes:
        msgtype: the schema name of the channel.
        stamps_ns: (n,) int64 log times [ns].
        data: the payloads back to back.
        offsets: (n + 1,) int64; payload i is ``data[offsets[i]:offsets[i + 1]]``.
        definition: the channel's message definition as the file holds it (ros2msg text, its
            dependencies after it), or None when the file gives none in that encoding.
    """

    msgtype: str
    stamps_ns: np.ndarray
    data: bytes
    offsets: np.ndarray
    definition: str | None = None

    def messages(self) -> list[bytes]:
        """Every payload on its own."""
        bounds = self.offsets.tolist()
        return [self.data[a:b] for a, b in pairwise(bounds)]


class _Shape(Exception):
    """The file is not of the shape `read_mcap` takes (not an error of the file)."""


class _Damage(Exception):
    """The file is of that shape but damaged: the message says where."""


def read_mcap(path: Path, topics: Collection[str]) -> dict[str, ChannelMessages] | None:
    """The messages of those `topics` the file has, per topic, read in bulk; None when the
    file is not of the shape this reader takes (see the module docstring).

    Raises:
        LogError: the file cannot be read, or is damaged (it names the file and what).
    """
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise LogError(f"cannot read the bag file {path}: {exc}") from exc
    try:
        return _read(data, set(topics))
    except _Shape:
        return None
    except (_Damage, struct.error, zstd.ZstdError, ValueError) as exc:
        raise LogError(f"cannot read the bag file {path}: a damaged MCAP file: {exc}") from exc


def _read(data: bytes, topics: set[str]) -> dict[str, ChannelMessages]:
    if data[: len(MAGIC)] != MAGIC:
        raise _Damage("it does not begin with the MCAP magic")
    if len(data) < 2 * len(MAGIC) + _FOOTER_SIZE or data[-len(MAGIC) :] != MAGIC:
        raise _Damage(f"no footer and closing magic in its {len(data)} bytes: cut short?")
    footer_at = len(data) - len(MAGIC) - _FOOTER_SIZE
    opcode, length, summary_start, offsets_start, summary_crc = struct.unpack_from(
        "<BQQQI", data, footer_at
    )
    if opcode != FOOTER or length != 20:
        raise _Damage("no footer record before the closing magic")
    if not summary_start:
        raise _Shape
    summary_end = offsets_start or footer_at
    if not len(MAGIC) < summary_start <= summary_end <= footer_at:
        raise _Damage("summary offsets beyond the file")
    if summary_crc and zlib.crc32(data[summary_start : footer_at + 1 + 8 + 16]) != summary_crc:
        raise _Damage("summary CRC mismatch")
    data_end = summary_start - _DATA_END_SIZE
    checked = False  # the data section's CRC covers every chunk's compressed bytes
    if data_end > 0 and data[data_end] == DATA_END:
        (data_crc,) = struct.unpack_from("<I", data, data_end + 9)
        if data_crc and zlib.crc32(memoryview(data)[:data_end]) != data_crc:
            raise _Damage("data section CRC mismatch")
        checked = data_crc != 0

    schemas: dict[int, tuple[str, str | None]] = {}  # id → (name, ros2msg text or None)
    channels: dict[int, tuple[str, int, str]] = {}
    chunk_indexes: list[tuple[int, dict[int, int], str, int]] = []
    counts: dict[int, int] | None = None
    at = summary_start
    while at < summary_end:
        opcode, length = struct.unpack_from("<BQ", data, at)
        body = memoryview(data)[at + 9 : at + 9 + length]
        if len(body) != length:
            raise _Damage(f"summary record at byte {at} runs past the summary")
        at += 9 + length
        if opcode == SCHEMA:
            (schema_id,) = struct.unpack_from("<H", body)
            name, rest = _read_string(body, 2)
            encoding, rest = _read_string(body, rest)
            text, _ = _read_string(body, rest)  # the schema's data: u32 length and bytes
            schemas[schema_id] = (name, text if encoding == SCHEMA_ENCODING else None)
        elif opcode == CHANNEL:
            channel_id, schema_id = struct.unpack_from("<HH", body)
            topic, rest = _read_string(body, 4)
            encoding, _ = _read_string(body, rest)
            channels[channel_id] = (topic, schema_id, encoding)
        elif opcode == CHUNK_INDEX:
            chunk_start, chunk_length, map_length = struct.unpack_from("<16xQQI", body)
            entries = body[36 : 36 + map_length]
            index = dict(struct.iter_unpack("<HQ", entries))
            compression, _ = _read_string(body, 36 + map_length + 8)
            chunk_indexes.append((chunk_start, index, compression, chunk_length))
        elif opcode == STATISTICS:
            (map_length,) = struct.unpack_from("<I", body, 42)
            counts = dict(struct.iter_unpack("<HQ", body[46 : 46 + map_length]))
    if not chunk_indexes or counts is None:
        raise _Shape
    wanted = {i: c for i, c in channels.items() if c[0] in topics}
    if any(encoding != MESSAGE_ENCODING for _, _, encoding in wanted.values()):
        raise _Shape

    parts: dict[int, list[memoryview]] = {i: [] for i in wanted}
    stamps: dict[int, list[np.ndarray]] = {i: [] for i in wanted}
    sizes: dict[int, list[np.ndarray]] = {i: [] for i in wanted}
    for chunk_start, index, compression, chunk_length in sorted(chunk_indexes):
        present = [i for i in wanted if i in index]
        if not present:
            continue
        if compression not in ("", "zstd"):
            raise _Shape
        raw = _chunk(data, chunk_start, chunk_length, compression, check_crc=not checked)
        for channel_id in present:
            found = _indexed(data, raw, index[channel_id], channel_id)
            stamps[channel_id].append(found[0])
            parts[channel_id] += found[1]
            sizes[channel_id].append(found[2])
    result = {}
    for channel_id, (topic, schema_id, _) in wanted.items():
        times = np.concatenate(stamps[channel_id]) if stamps[channel_id] else np.zeros(0, int)
        if len(times) != counts.get(channel_id, 0):
            raise _Damage(
                f"{topic}: {len(times)} messages indexed, the statistics say "
                f"{counts.get(channel_id, 0)}"
            )
        if np.any(np.diff(times) < 0):
            raise _Shape  # rosbags' reader sorts such a channel by time; leave it to that
        offsets = np.zeros(len(times) + 1, dtype=np.int64)
        if sizes[channel_id]:
            np.cumsum(np.concatenate(sizes[channel_id]), out=offsets[1:])
        name, definition = schemas.get(schema_id, ("", None))
        result[topic] = ChannelMessages(
            name, times, b"".join(parts[channel_id]), offsets, definition
        )
    return result


def _read_string(body: memoryview, at: int) -> tuple[str, int]:
    (length,) = struct.unpack_from("<I", body, at)
    end = at + 4 + length
    if end > len(body):
        raise _Damage("a string runs past its record")
    return bytes(body[at + 4 : end]).decode(), end


def _chunk(data: bytes, start: int, length: int, compression: str, *, check_crc: bool) -> bytes:
    """The uncompressed records of the chunk at `start`, checked against its CRC if it has one
    and `check_crc`."""
    opcode, size = struct.unpack_from("<BQ", data, start)
    if opcode != CHUNK or 9 + size != length or start + length > len(data):
        raise _Damage(f"no chunk of {length} bytes at byte {start}")
    _, _, raw_size, crc = struct.unpack_from("<QQQI", data, start + 9)
    name_length = struct.unpack_from("<I", data, start + 37)[0]
    at = start + 41 + name_length
    (records_size,) = struct.unpack_from("<Q", data, at)
    records = memoryview(data)[at + 8 : at + 8 + records_size]
    if at + 8 + records_size > start + length:
        raise _Damage(f"the chunk at byte {start} runs past its record")
    raw = zstd.decompress(records) if compression == "zstd" else bytes(records)
    if len(raw) != raw_size:
        raise _Damage(f"the chunk at byte {start} holds {len(raw)} bytes, not {raw_size}")
    if check_crc and crc and zlib.crc32(raw) != crc:
        raise _Damage(f"CRC mismatch of the chunk at byte {start}")
    return raw


def _indexed(
    data: bytes, raw: bytes, index_at: int, channel_id: int
) -> tuple[np.ndarray, list[memoryview], np.ndarray]:
    """Log times, payloads (back to back, in one or more pieces) and payload sizes of one
    channel's messages in a chunk, from its message index, each record checked to be a
    Message of that channel within the chunk."""
    opcode, _, indexed, entries = struct.unpack_from("<BQHI", data, index_at)
    if opcode != MESSAGE_INDEX or indexed != channel_id:
        raise _Damage(f"no message index of channel {channel_id} at byte {index_at}")
    pairs = np.frombuffer(data, dtype="<u8", count=entries // 16 * 2, offset=index_at + 15)
    where = pairs[1::2].astype(np.int64)
    where.sort()  # file order
    chunk = np.frombuffer(raw, dtype=np.uint8)
    if len(where) and (where[0] < 0 or where[-1] + _HEADER_SIZE > len(raw)):
        raise _Damage(f"a message index of channel {channel_id} points outside its chunk")
    heads = chunk[where[:, None] + np.arange(_HEADER_SIZE)].copy().view(_MESSAGE_HEADER)[:, 0]
    ends = where + 9 + heads["length"].astype(np.int64)
    if np.any(heads["opcode"] != MESSAGE) or np.any(heads["channel"] != channel_id):
        raise _Damage(f"a message index of channel {channel_id} points at another record")
    if np.any(heads["length"] < _HEADER_SIZE - 9) or (len(ends) and ends.max() > len(raw)):
        raise _Damage(f"a message of channel {channel_id} runs past its chunk")
    sizes = ends - where - _HEADER_SIZE
    if len(sizes) and np.all(sizes == sizes[0]):  # one size (fcctl's topics): rows of it
        rows = sliding_window_view(chunk, int(sizes[0]))[where + _HEADER_SIZE]
        payloads = [memoryview(rows.tobytes())]
    else:
        view = memoryview(raw)
        starts = (where + _HEADER_SIZE).tolist()
        payloads = [view[a:b] for a, b in zip(starts, ends.tolist(), strict=True)]
    return heads["log_time"].astype(np.int64), payloads, sizes
