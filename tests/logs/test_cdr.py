"""The bulk CDR encoder against rosbags' own serializer, byte for byte."""

from __future__ import annotations

import struct
import zlib
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from fcctl.logs import TOPICS, CdrLayout, LogError, typestore
from fcctl.logs.cdr import PRIMITIVE_DTYPES
from fcctl.logs.reader import _walk
from fcctl.logs.topics import ALL_TOPICS

N = 5  # messages per encoded batch


def _sequence_paths(store: Any, msgtype: str, prefix: str = "") -> list[tuple[str, int]]:
    """(path, bound or 0) of every sequence reachable from `msgtype`."""
    found = []
    for name, (kind, detail) in store.fielddefs[msgtype][1]:
        path = f"{prefix}{name}"
        if kind == Nodetype.NAME:
            found += _sequence_paths(store, detail, f"{path}.")
        elif kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            subdesc = detail[0]
            if kind == Nodetype.SEQUENCE:
                found.append((path, detail[1]))
            if subdesc[0] == Nodetype.NAME:
                found += _sequence_paths(store, subdesc[1], f"{path}.")
    return found


def _random_values(basetype: str, shape: tuple[int, ...], rng: np.random.Generator) -> np.ndarray:
    """Random values over the whole range of the type; floats include NaN, -0.0 and inf."""
    dtype = PRIMITIVE_DTYPES[basetype]
    if dtype.kind == "b":
        return rng.random(shape) < 0.5
    if dtype.kind in "iu":
        info = np.iinfo(dtype)
        return rng.integers(info.min, info.max, size=shape, dtype=dtype, endpoint=True)
    values = rng.normal(scale=1e3, size=shape).astype(dtype)
    special = np.array([np.nan, -0.0, np.inf, -np.inf], dtype=dtype)
    flat = values.reshape(-1)
    flat[: min(len(flat), 4)] = rng.permutation(special)[: min(len(flat), 4)]
    return values


def _random_string(rng: np.random.Generator, bound: int) -> str:
    """Up to 8 characters, multi-byte ones too; ASCII within `bound` bytes if bounded."""
    alphabet = list("abcxyz_/0") if bound else list("abcxyz_/0ä€")
    return "".join(rng.choice(alphabet, size=int(rng.integers(0, min(bound or 8, 8) + 1))))


def random_batch(
    store: Any, msgtype: str, rng: np.random.Generator
) -> tuple[CdrLayout, dict[str, np.ndarray], dict[str, Any]]:
    """A layout with random sequence lengths and string constants, and random columns."""
    lengths = {
        path: int(rng.integers(0, min(bound or 3, 3) + 1))
        for path, bound in _sequence_paths(store, msgtype)
    }
    # A first pass without strings tells the string fields and shapes; strings never
    # change the per-message shapes, only the offsets.
    probe = _probe_fields(store, msgtype, lengths)
    constants = {
        path: np.vectorize(lambda _, b=bound: _random_string(rng, b), otypes=[object])(
            np.empty(shape)
        )
        if shape
        else _random_string(rng, bound)
        for path, (basetype, bound, shape) in probe.items()
        if basetype == "string"
    }
    layout = CdrLayout(store, msgtype, constants=constants, sequence_lengths=lengths)
    columns = {
        path: _random_values(spec.basetype, (N, *spec.shape), rng)
        for path, spec in layout.columns.items()
    }
    return layout, columns, constants


def _probe_fields(
    store: Any, msgtype: str, lengths: dict[str, int], prefix: str = "", outer: tuple[int, ...] = ()
) -> dict[str, tuple[str, int, tuple[int, ...]]]:
    """(basetype, bound, per-message shape) of every primitive field, for these lengths."""
    fields: dict[str, tuple[str, int, tuple[int, ...]]] = {}
    for name, (kind, detail) in store.fielddefs[msgtype][1]:
        path = f"{prefix}{name}"
        if kind == Nodetype.NAME:
            fields |= _probe_fields(store, detail, lengths, f"{path}.", outer)
        elif kind == Nodetype.BASE:
            fields[path] = (*detail, outer)
        else:
            subdesc, length = detail
            length = lengths[path] if kind == Nodetype.SEQUENCE else length
            if subdesc[0] == Nodetype.NAME:
                fields |= _probe_fields(store, subdesc[1], lengths, f"{path}.", (*outer, length))
            else:
                fields[path] = (*subdesc[1], (*outer, length))
    return fields


def build_message(
    store: Any,
    msgtype: str,
    layout: CdrLayout,
    columns: dict[str, np.ndarray],
    constants: dict[str, Any],
    row: int,
    prefix: str = "",
    index: tuple[int, ...] = (),
) -> Any:
    """Message `row` as a rosbags object, built from the same columns (the test oracle)."""
    args = []
    for name, (kind, detail) in store.fielddefs[msgtype][1]:
        path = f"{prefix}{name}"
        if kind == Nodetype.NAME:
            args.append(
                build_message(store, detail, layout, columns, constants, row, f"{path}.", index)
            )
            continue
        if kind != Nodetype.BASE and detail[0][0] == Nodetype.NAME:
            count = _count(layout, path, index)
            args.append(
                [
                    build_message(
                        store,
                        detail[0][1],
                        layout,
                        columns,
                        constants,
                        row,
                        f"{path}.",
                        (*index, i),
                    )
                    for i in range(count)
                ]
            )
            continue
        spec = layout.fields[path]
        if spec.basetype == "string":
            value = np.broadcast_to(np.asarray(constants[path], dtype=object), spec.shape)[index]
            args.append(value if kind == Nodetype.BASE else list(value))
            continue
        value = columns[path][row][index]
        if kind == Nodetype.BASE:
            args.append(value.item())
        else:
            args.append(np.array(value, dtype=PRIMITIVE_DTYPES[spec.basetype]).ravel())
    return store.types[msgtype](*args)


def _count(layout: CdrLayout, path: str, index: tuple[int, ...]) -> int:
    """Length of the message array/sequence at `path`: the outer axis it adds to its fields."""
    depth = len(index)
    for field_path, spec in layout.fields.items():
        if field_path.startswith(f"{path}."):
            return spec.shape[depth]
    return 0


def assert_identical(store: Any, msgtype: str, rng: np.random.Generator) -> None:
    layout, columns, constants = random_batch(store, msgtype, rng)
    encoded = layout.encode(columns, n=N)
    assert len(encoded) == N
    for row in range(N):
        message = build_message(store, msgtype, layout, columns, constants, row)
        expected = bytes(store.serialize_cdr(message, msgtype, little_endian=True))
        assert encoded.message(row) == expected, f"{msgtype} message {row}"
        # and rosbags reads our bytes back into a message that serializes the same
        decoded = store.deserialize_cdr(encoded.message(row), msgtype)
        assert bytes(store.serialize_cdr(decoded, msgtype, little_endian=True)) == expected


@pytest.mark.parametrize("msgtype", sorted({t.msgtype for t in TOPICS}))
def test_encoder_matches_serialize_cdr_for_every_topic_type(msgtype: str) -> None:
    rng = np.random.default_rng(zlib.crc32(msgtype.encode()))
    for _ in range(20):
        assert_identical(typestore(), msgtype, rng)


def assert_decodes(store: Any, msgtype: str, rng: np.random.Generator) -> None:
    """decode gives back the encoded columns bit for bit, and what deserialize reads."""
    layout, columns, _ = random_batch(store, msgtype, rng)
    encoded = layout.encode(columns, n=N)
    decoded = layout.decode(encoded.data, N)
    assert decoded.keys() == layout.columns.keys()
    messages = [store.deserialize_cdr(encoded.message(row), msgtype) for row in range(N)]
    for path, spec in layout.columns.items():
        dtype = PRIMITIVE_DTYPES[spec.basetype]
        want = np.asarray(columns[path]).astype(dtype)
        assert decoded[path].shape == (N, *spec.shape) and decoded[path].dtype == dtype, path
        assert decoded[path].tobytes() == want.tobytes(), f"{msgtype} {path}"
        read = np.array([_walk(m, path.split(".")) for m in messages], dtype=dtype)
        assert read.reshape(N, *spec.shape).tobytes() == want.tobytes(), f"{msgtype} {path}"


@pytest.mark.parametrize("msgtype", sorted({t.msgtype for t in ALL_TOPICS}))
def test_decoder_inverts_the_encoder_for_every_topic_type(msgtype: str) -> None:
    rng = np.random.default_rng(zlib.crc32(msgtype.encode()) + 1)
    for _ in range(20):
        assert_decodes(typestore(), msgtype, rng)


def test_decoder_inverts_the_encoder_for_every_type_in_the_store() -> None:
    store = typestore()
    for msgtype in sorted(store.fielddefs):
        assert_decodes(store, msgtype, np.random.default_rng(zlib.crc32(msgtype.encode()) + 1))


def test_decoder_refuses_messages_of_another_layout() -> None:
    store = typestore()
    layout = CdrLayout(store, "geometry_msgs/msg/PoseStamped", constants={"header.frame_id": "w"})
    other = CdrLayout(store, "geometry_msgs/msg/PoseStamped", constants={"header.frame_id": "m"})
    columns = {p: np.zeros((2, *spec.shape), dtype=int) for p, spec in layout.columns.items()}
    data = other.encode(columns).data
    assert len(data) == 2 * layout.size  # same size, another frame id
    with pytest.raises(LogError, match="messages differ from the layout's constants"):
        layout.decode(data, 2)
    with pytest.raises(LogError, match=r"bytes are not 3 messages of \d+ bytes"):
        layout.decode(data, 3)
    assert all(len(c) == 0 for c in layout.decode(b"", 0).values())


def test_encoder_matches_serialize_cdr_for_every_type_in_the_store() -> None:
    """Every message type rosbags ships for Humble, with random lengths 0..3 and strings."""
    store = typestore()
    for msgtype in sorted(store.fielddefs):
        rng = np.random.default_rng(zlib.crc32(msgtype.encode()))
        assert_identical(store, msgtype, rng)


ALIGNMENT_MSG = """
uint8 a
float64 b
uint16 c
string s
int32 d
bool[3] e
float32[<=4] f
string<=8 g
"""


@pytest.fixture
def custom_store() -> Any:
    store = get_typestore(Stores.ROS2_HUMBLE)
    store.register(get_types_from_msg(ALIGNMENT_MSG, "test_msgs/msg/Alignment"))
    return store


def test_layout_follows_the_cdr_alignment_rules(custom_store: Any) -> None:
    # Hand-derived from the CDR rules (each primitive aligned to its size, counted from the
    # byte after the 4-byte encapsulation header; strings and sequences start with a uint32):
    # a@0, pad 1..7, b@8..16, c@16..18, pad 18..20, s: len@20 "xyz\0"@24..28, d@28..32,
    # e@32..35, pad 35..36, f: count@36 (2 elements) 40..48, g: len@48 "\0"@52..53.
    layout = CdrLayout(
        custom_store,
        "test_msgs/msg/Alignment",
        constants={"s": "xyz", "g": ""},
        sequence_lengths={"f": 2},
    )
    assert layout.size == 4 + 53
    encoded = layout.encode(
        {
            "a": np.array([0xAB]),
            "b": np.array([1.5]),
            "c": np.array([0x1234]),
            "d": np.array([-2]),
            "e": np.array([[True, False, True]]),
            "f": np.array([[0.5, -1.0]]),
        }
    )
    expected = (
        b"\x00\x01\x00\x00"
        + b"\xab" + bytes(7)
        + struct.pack("<d", 1.5)
        + struct.pack("<H", 0x1234) + bytes(2)
        + struct.pack("<I", 4) + b"xyz\x00"
        + struct.pack("<i", -2)
        + b"\x01\x00\x01" + bytes(1)
        + struct.pack("<I", 2) + struct.pack("<ff", 0.5, -1.0)
        + struct.pack("<I", 1) + b"\x00"
    )  # fmt: skip
    assert encoded.data == expected
    assert encoded.offsets.tolist() == [0, len(expected)]


def test_header_bytes_by_hand() -> None:
    layout = CdrLayout(typestore(), "std_msgs/msg/Header", constants={"frame_id": "ab"})
    encoded = layout.encode(
        {"stamp.sec": np.array([1, 7]), "stamp.nanosec": np.array([2, 999_999_999])}
    )
    first = b"\x00\x01\x00\x00" + struct.pack("<iiI", 1, 2, 3) + b"ab\x00"
    second = b"\x00\x01\x00\x00" + struct.pack("<iII", 7, 999_999_999, 3) + b"ab\x00"
    assert encoded.data == first + second
    assert encoded.offsets.tolist() == [0, 19, 38]
    assert encoded.message(1) == second


def test_numeric_constants_are_baked_into_every_message() -> None:
    layout = CdrLayout(
        typestore(),
        "geometry_msgs/msg/Vector3",
        constants={"x": 1.0, "z": -2.0},
    )
    assert set(layout.columns) == {"y"}
    encoded = layout.encode({"y": np.array([3.0, 4.0])})
    assert encoded.data == (
        b"\x00\x01\x00\x00" + struct.pack("<ddd", 1.0, 3.0, -2.0)
        + b"\x00\x01\x00\x00" + struct.pack("<ddd", 1.0, 4.0, -2.0)
    )  # fmt: skip


def test_fields_of_an_empty_message_sequence_keep_their_shape() -> None:
    layout = CdrLayout(
        typestore(),
        "tf2_msgs/msg/TFMessage",
        constants={"transforms.header.frame_id": "w", "transforms.child_frame_id": "c"},
        sequence_lengths={"transforms": 0},
    )
    assert layout.columns["transforms.transform.translation.x"].shape == (0,)
    encoded = layout.encode(
        {p: np.zeros((3, 0), PRIMITIVE_DTYPES[f.basetype]) for p, f in layout.columns.items()}
    )
    assert encoded.data == 3 * (b"\x00\x01\x00\x00" + bytes(4))


def _pose_layout() -> CdrLayout:
    return CdrLayout(
        typestore(), "geometry_msgs/msg/PoseStamped", constants={"header.frame_id": "w"}
    )


def _pose_columns(n: int = 2) -> dict[str, np.ndarray]:
    return {
        p: np.zeros(n, dtype=np.int32 if "stamp" in p else np.float64)
        for p in _pose_layout().columns
    }


@pytest.mark.parametrize(
    ("msgtype", "kwargs", "message"),
    [
        ("nope_msgs/msg/Nope", {}, "'nope_msgs/msg/Nope' is not in the typestore"),
        ("std_msgs/msg/Header", {}, "string field 'frame_id' needs a constant value per topic"),
        (
            "sensor_msgs/msg/JointState",
            {"constants": {"header.frame_id": "b", "name": ["j"]}},
            "no length given for sequence 'position'",
        ),
        (
            "std_msgs/msg/Header",
            {"constants": {"frame_id": "b", "frame": "x"}},
            "constants for unknown or non-primitive fields: ['frame']",
        ),
        (
            "std_msgs/msg/Header",
            {"constants": {"frame_id": "b", "stamp": 0}},
            "constants for unknown or non-primitive fields: ['stamp']",
        ),
        (
            "std_msgs/msg/Header",
            {"constants": {"frame_id": "b"}, "sequence_lengths": {"stamp": 2}},
            "sequence lengths for unknown sequences: ['stamp']",
        ),
        (
            "std_msgs/msg/Header",
            {"constants": {"frame_id": 5}},
            "constant for 'frame_id' must be str, got 5",
        ),
        (
            "tf2_msgs/msg/TFMessage",
            {
                "constants": {
                    "transforms.header.frame_id": ["a", "b"],
                    "transforms.child_frame_id": "c",
                },
                "sequence_lengths": {"transforms": 3},
            },
            "constant for 'transforms.header.frame_id' has shape (2,), expected (3,)",
        ),
        (
            "geometry_msgs/msg/Vector3",
            {"constants": {"x": "one"}},
            "field 'x' (float64) cannot take values of dtype <U3",
        ),
        (
            "test_msgs/msg/Alignment",
            {"constants": {"s": "", "g": "123456789"}, "sequence_lengths": {"f": 1}},
            "string 'g' is bounded to 8 bytes, got '123456789'",
        ),
        (
            "test_msgs/msg/Alignment",
            {"constants": {"s": "", "g": ""}, "sequence_lengths": {"f": 5}},
            "sequence 'f' is bounded to 4 elements, got length 5",
        ),
    ],
)
def test_bad_layouts_are_refused_with_the_reason(
    custom_store: Any, msgtype: str, kwargs: dict[str, Any], message: str
) -> None:
    with pytest.raises(LogError) as error:
        CdrLayout(custom_store, msgtype, **kwargs)
    assert message in str(error.value)


def test_unsupported_primitive_is_refused() -> None:
    store = SimpleNamespace(fielddefs={"t/msg/T": ([], [("q", (Nodetype.BASE, ("float128", 0)))])})
    with pytest.raises(LogError, match="field 'q': unsupported type 'float128'"):
        CdrLayout(store, "t/msg/T")  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda c: c.pop("pose.position.x"), "missing columns ['pose.position.x']"),
        (lambda c: c.update(extra=np.zeros(2)), "unknown columns ['extra']"),
        (
            lambda c: c.update({"pose.position.x": np.zeros((2, 3))}),
            "column 'pose.position.x' has shape (2, 3), expected (N, )",
        ),
        (
            lambda c: c.update({"pose.position.x": np.zeros(3)}),
            "columns of differing lengths [2, 3]",
        ),
        (
            lambda c: c.update({"header.stamp.nanosec": np.array([0, -1])}),
            "field 'header.stamp.nanosec' out of uint32 range",
        ),
        (
            lambda c: c.update({"header.stamp.sec": np.array([0.0, 1.0])}),
            "field 'header.stamp.sec' (int32) cannot take values of dtype float64",
        ),
    ],
)
def test_bad_columns_are_refused_with_the_reason(change: Any, message: str) -> None:
    columns = _pose_columns()
    change(columns)
    with pytest.raises(LogError) as error:
        _pose_layout().encode(columns)
    assert message in str(error.value)


def test_bool_fields_take_only_bools() -> None:
    layout = CdrLayout(typestore(), "std_msgs/msg/Bool")
    with pytest.raises(
        LogError, match=r"field 'data' \(bool\) cannot take values of dtype float64"
    ):
        layout.encode({"data": np.array([0.0, 1.0])})
    assert layout.encode({"data": np.array([True, False])}).data == b"\x00\x01\x00\x00\x01" + (
        b"\x00\x01\x00\x00\x00"
    )


def test_layout_without_columns_needs_the_message_count() -> None:
    layout = CdrLayout(typestore(), "std_msgs/msg/String", constants={"data": "hi"})
    with pytest.raises(LogError, match="no columns, give the number of messages n"):
        layout.encode({})
    assert len(layout.encode({}, n=3)) == 3
