"""Bulk CDR encoding: many messages of one type with a layout fixed for a whole topic.

A ROS 2 message whose strings are the same in every message of a topic (frame ids, joint
names) and whose sequences have the same length in every message (6 joints, 4 transforms)
has the same byte layout in every message. `CdrLayout` computes that layout once from the
typestore's field definitions and then encodes N messages at once from column arrays with
numpy: a template row holds everything constant (encapsulation header, string and sequence
lengths, string bytes, padding, constant numbers), a structured dtype with explicit offsets
writes the per-message columns into it. The result is byte-identical to
`Typestore.serialize_cdr(msg, msgtype)` (little endian), which the tests check per type.
`CdrLayout.decode` is the inverse: N messages of the layout back to back, checked against the
template, viewed through the same dtype as columns.

Layout rules (plain CDR / XCDR1 as rosbags and Fast-CDR write it): a 4-byte encapsulation
header ``00 01 00 00`` (CDR little endian); every primitive is aligned to its own size (at
most 8) relative to the first byte after the header; a string is a uint32 length including
the terminating NUL, its UTF-8 bytes and the NUL; a sequence is a uint32 element count
followed by its elements; fixed arrays and nested messages are inlined.

Fields are addressed by dotted paths without indices (``header.stamp.sec``,
``transforms.transform.translation.x``). Each array or sequence of messages on the way to a
field adds one axis to that field's per-message shape; a primitive array or sequence adds its
length as the last axis. A column for a field with per-message shape S has shape (N, *S).
"""

from __future__ import annotations

import struct
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from rosbags.interfaces import Nodetype

from fcctl.logs.errors import LogError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike
    from rosbags.typesys.store import Typestore

#: CDR encapsulation header: representation CDR_LE, options 0.
ENCAPSULATION_LE = b"\x00\x01\x00\x00"

#: numpy dtype of each supported primitive, as rosbags represents it (byte is int8, char uint8).
PRIMITIVE_DTYPES: dict[str, np.dtype[Any]] = {
    "bool": np.dtype("?"),
    "byte": np.dtype("i1"),
    "char": np.dtype("u1"),
    "int8": np.dtype("i1"),
    "uint8": np.dtype("u1"),
    "int16": np.dtype("<i2"),
    "uint16": np.dtype("<u2"),
    "int32": np.dtype("<i4"),
    "uint32": np.dtype("<u4"),
    "int64": np.dtype("<i8"),
    "uint64": np.dtype("<u8"),
    "float32": np.dtype("<f4"),
    "float64": np.dtype("<f8"),
}


@dataclass(frozen=True)
class FieldSpec:
    """A primitive field of a layout: where it sits and what one message holds of it.

    Attributes:
        path: dotted field path, e.g. ``header.stamp.sec``.
        basetype: ROS primitive type name, e.g. ``float64``.
        shape: per-message shape (outer message-array axes, then the primitive array length).
        constant: True when the value is fixed by the layout (strings always are).
    """

    path: str
    basetype: str
    shape: tuple[int, ...]
    constant: bool


@dataclass(frozen=True)
class EncodedMessages:
    """N serialized messages in one buffer.

    Attributes:
        data: the messages back to back, each with its own encapsulation header.
        offsets: (N + 1,) int64 byte offsets; message i is ``data[offsets[i]:offsets[i + 1]]``.
    """

    data: bytes
    offsets: np.ndarray

    def __len__(self) -> int:
        return len(self.offsets) - 1

    def message(self, index: int) -> bytes:
        """The serialized bytes of message `index`, encapsulation header included."""
        return self.data[self.offsets[index] : self.offsets[index + 1]]


@dataclass(frozen=True)
class _Slot:
    """One contiguous primitive run at a fixed offset (a scalar or a primitive array)."""

    path: str
    index: tuple[int, ...]  # indices into the outer message-array axes
    offset: int  # from the start of the message, encapsulation header included
    dtype: np.dtype[Any]
    count: int | None  # None: scalar; else primitive array length


class CdrLayout:
    """Byte layout of one message type with strings and sequence lengths fixed per topic.

    Args:
        store: typestore that defines `msgtype` and everything it nests.
        msgtype: full type name, e.g. ``geometry_msgs/msg/PoseStamped``.
        constants: values fixed for the whole topic, by dotted path. Every string field must be
            given here; numeric fields may be. A value has the field's per-message shape or
            broadcasts to it (``"transforms.header.frame_id": ["world", "base"]``).
        sequence_lengths: element count of each sequence, by dotted path. A sequence of strings
            given in `constants` takes its length from there.

    Raises:
        LogError: unknown type or path, a string without a constant, a sequence without a
            length or longer than its bound, a constant of the wrong shape or type, a
            primitive not in `PRIMITIVE_DTYPES` (float128).
    """

    def __init__(
        self,
        store: Typestore,
        msgtype: str,
        *,
        constants: Mapping[str, Any] | None = None,
        sequence_lengths: Mapping[str, int] | None = None,
    ) -> None:
        self.msgtype = msgtype
        self._store = store
        self._constants = dict(constants or {})
        self._lengths = dict(sequence_lengths or {})
        self._used: set[str] = set()
        self._template = bytearray(ENCAPSULATION_LE)
        self._slots: list[_Slot] = []
        self._outer: dict[str, tuple[int, ...]] = {}
        self._fields: dict[str, FieldSpec] = {}
        self._walk(msgtype, "", (), ())
        if unused := sorted(set(self._constants) - self._used):
            raise LogError(f"{msgtype}: constants for unknown or non-primitive fields: {unused}")
        if unused := sorted(set(self._lengths) - self._used):
            raise LogError(f"{msgtype}: sequence lengths for unknown sequences: {unused}")

        self.size = len(self._template)
        variable = [s for s in self._slots if s.path not in self._constants]
        self._dtype = np.dtype(
            {
                "names": [f"{s.path}{list(s.index)}" for s in variable],
                "formats": [
                    s.dtype if s.count is None else (s.dtype, (s.count,)) for s in variable
                ],
                "offsets": [s.offset for s in variable],
                "itemsize": self.size,
            }
        )
        self._variable = variable
        self._write_constants()
        # The bytes every message of the layout shares (all but the variable slots).
        shared = np.ones(self.size, dtype=bool)
        for slot in variable:
            shared[slot.offset : slot.offset + slot.dtype.itemsize * (slot.count or 1)] = False
        self._shared = shared

    @property
    def fields(self) -> dict[str, FieldSpec]:
        """Every primitive field by dotted path, constant or not."""
        return dict(self._fields)

    @property
    def columns(self) -> dict[str, FieldSpec]:
        """The fields `encode` expects a column for, by dotted path."""
        return {p: f for p, f in self._fields.items() if not f.constant}

    # -- layout -----------------------------------------------------------------------------

    def _align(self, alignment: int) -> None:
        # Alignment counts from the first byte after the 4-byte encapsulation header.
        pad = -(len(self._template) - len(ENCAPSULATION_LE)) % alignment
        self._template.extend(bytes(pad))

    def _fielddefs(self, msgtype: str) -> list[tuple[str, Any]]:
        try:
            return list(self._store.fielddefs[msgtype][1])
        except KeyError:
            raise LogError(f"message type {msgtype!r} is not in the typestore") from None

    def _walk(
        self,
        msgtype: str,
        prefix: str,
        index: tuple[int, ...],
        outer: tuple[int, ...],
        *,
        emit: bool = True,
    ) -> None:
        """Lay out `msgtype` at the end of the template; `emit=False` only declares its fields
        (for the element type of an empty message array, whose fields still have a shape)."""
        for name, desc in self._fielddefs(msgtype):
            path = f"{prefix}{name}"
            kind, detail = desc
            if kind == Nodetype.NAME:
                self._walk(detail, f"{path}.", index, outer, emit=emit)
            elif kind == Nodetype.BASE:
                self._primitive(path, detail, index, outer, None, emit=emit)
            else:
                subdesc, length = detail
                if kind == Nodetype.SEQUENCE:
                    length = self._sequence_length(path, subdesc, required=emit)
                    if 0 < detail[1] < length:
                        raise LogError(
                            f"{self.msgtype}: sequence {path!r} is bounded to {detail[1]} "
                            f"elements, got length {length}"
                        )
                    if emit:
                        self._align(4)
                        self._template.extend(struct.pack("<I", length))
                if subdesc[0] == Nodetype.NAME:
                    inner = (*outer, length)
                    for i in range(length):
                        self._walk(subdesc[1], f"{path}.", (*index, i), inner, emit=emit)
                    if length == 0:
                        self._walk(subdesc[1], f"{path}.", (*index, 0), inner, emit=False)
                else:
                    self._primitive(path, subdesc[1], index, outer, length, emit=emit)

    def _sequence_length(self, path: str, subdesc: Any, *, required: bool) -> int:
        if path in self._lengths:
            self._used.add(path)
            length = self._lengths[path]
        elif subdesc[0] == Nodetype.BASE and subdesc[1][0] == "string" and path in self._constants:
            length = np.shape(self._constants[path])[-1] if np.ndim(self._constants[path]) else -1
        elif not required:
            length = 0
        else:
            raise LogError(f"{self.msgtype}: no length given for sequence {path!r}")
        if not isinstance(length, int | np.integer) or length < 0:
            raise LogError(f"{self.msgtype}: bad length {length!r} for sequence {path!r}")
        return int(length)

    def _primitive(
        self,
        path: str,
        basetype_bound: tuple[str, int],
        index: tuple[int, ...],
        outer: tuple[int, ...],
        count: int | None,
        *,
        emit: bool,
    ) -> None:
        basetype, bound = basetype_bound
        shape = outer if count is None else (*outer, count)
        if path in self._outer and self._outer[path] != outer:
            raise LogError(f"{self.msgtype}: field {path!r} has differing shapes")
        self._outer[path] = outer
        if basetype == "string":
            self._fields[path] = FieldSpec(path, basetype, shape, True)
            if emit:
                self._string(path, index, count, bound)
            elif path in self._constants:
                self._used.add(path)
            return
        if basetype not in PRIMITIVE_DTYPES:
            raise LogError(f"{self.msgtype}: field {path!r}: unsupported type {basetype!r}")
        dtype = PRIMITIVE_DTYPES[basetype]
        if path in self._constants:
            self._used.add(path)
        self._fields[path] = FieldSpec(path, basetype, shape, path in self._constants)
        if count == 0 or not emit:
            return
        self._align(min(dtype.itemsize, 8))
        self._slots.append(_Slot(path, index, len(self._template), dtype, count))
        self._template.extend(bytes(dtype.itemsize * (count or 1)))

    def _string(self, path: str, index: tuple[int, ...], count: int | None, bound: int) -> None:
        if path not in self._constants:
            raise LogError(
                f"{self.msgtype}: string field {path!r} needs a constant value per topic"
            )
        self._used.add(path)
        shape = self._outer[path] + (() if count is None else (count,))
        try:
            values = np.broadcast_to(np.asarray(self._constants[path], dtype=object), shape)
        except ValueError:
            raise LogError(
                f"{self.msgtype}: constant for {path!r} has shape "
                f"{np.shape(self._constants[path])}, expected {shape}"
            ) from None
        items = values[index]
        for value in [items] if count is None else list(items):
            if not isinstance(value, str):
                raise LogError(f"{self.msgtype}: constant for {path!r} must be str, got {value!r}")
            encoded = value.encode()
            if 0 < bound < len(encoded):
                raise LogError(
                    f"{self.msgtype}: string {path!r} is bounded to {bound} bytes, got {value!r}"
                )
            self._align(4)
            self._template.extend(struct.pack("<I", len(encoded) + 1))
            self._template.extend(encoded + b"\x00")

    def _write_constants(self) -> None:
        for path, value in self._constants.items():
            spec = self._fields.get(path)
            if spec is None or spec.basetype == "string":
                continue
            array = self._checked(path, value, spec, constant=True)
            for slot in self._slots:
                if slot.path != path:
                    continue
                raw = np.ascontiguousarray(array[slot.index], dtype=slot.dtype).tobytes()
                self._template[slot.offset : slot.offset + len(raw)] = raw

    def _checked(
        self, path: str, value: ArrayLike, spec: FieldSpec, *, constant: bool
    ) -> np.ndarray:
        """`value` checked against the field: castable dtype, in range, (N, *shape) or constant."""
        dtype = PRIMITIVE_DTYPES[spec.basetype]
        array = np.asarray(value)
        accepted = {"b": "b", "i": "biu", "u": "biu", "f": "biuf"}[dtype.kind]
        if array.dtype.kind not in accepted:
            raise LogError(
                f"{self.msgtype}: field {path!r} ({spec.basetype}) cannot take values of "
                f"dtype {array.dtype}"
            )
        if dtype.kind in "iu" and array.size and array.dtype.kind in "iu":
            info = np.iinfo(dtype)
            if array.min() < info.min or array.max() > info.max:
                raise LogError(f"{self.msgtype}: field {path!r} out of {spec.basetype} range")
        if constant:
            try:
                return np.broadcast_to(array, spec.shape)
            except ValueError:
                raise LogError(
                    f"{self.msgtype}: constant for {path!r} has shape {array.shape}, "
                    f"expected {spec.shape}"
                ) from None
        if array.shape[1:] != spec.shape:
            raise LogError(
                f"{self.msgtype}: column {path!r} has shape {array.shape}, "
                f"expected (N, {', '.join(map(str, spec.shape))})"
            )
        return array

    # -- encoding ---------------------------------------------------------------------------

    def encode(self, columns: Mapping[str, ArrayLike], n: int | None = None) -> EncodedMessages:
        """Serialize N messages from per-message columns.

        Args:
            columns: one array per non-constant field (see `columns`), shape (N, *shape),
                values castable to the field's type (bool for bool fields, integers within
                range for integer fields).
            n: number of messages; needed only when the layout has no columns.

        Returns:
            The N messages back to back, each identical to ``serialize_cdr``'s output.

        Raises:
            LogError: a missing or unknown column, a wrong shape, differing lengths, a value
                that does not fit the field's type.
        """
        expected = self.columns
        if missing := sorted(expected.keys() - columns.keys()):
            raise LogError(f"{self.msgtype}: missing columns {missing}")
        if unknown := sorted(columns.keys() - expected.keys()):
            raise LogError(f"{self.msgtype}: unknown columns {unknown}")
        arrays = {p: self._checked(p, v, expected[p], constant=False) for p, v in columns.items()}
        lengths = {len(a) for a in arrays.values()} | ({n} if n is not None else set())
        if len(lengths) > 1:
            raise LogError(f"{self.msgtype}: columns of differing lengths {sorted(lengths)}")
        if not lengths:
            raise LogError(f"{self.msgtype}: no columns, give the number of messages n")
        (count,) = lengths

        buffer = np.empty((count, self.size), dtype=np.uint8)
        buffer[:] = np.frombuffer(bytes(self._template), dtype=np.uint8)
        view = buffer.view(self._dtype)[:, 0]
        for slot, name in zip(self._variable, self._dtype.names or (), strict=True):
            rows: tuple[Any, ...] = (slice(None), *slot.index)
            view[name] = arrays[slot.path][rows]
        offsets = np.arange(count + 1, dtype=np.int64) * self.size
        return EncodedMessages(buffer.tobytes(), offsets)

    # -- decoding ---------------------------------------------------------------------------

    def decode(self, data: bytes, n: int) -> dict[str, np.ndarray]:
        """The columns of `n` messages of this layout, serialized back to back (`encode`'s
        inverse).

        Args:
            data: the messages, each with its encapsulation header, ``n * size`` bytes.
            n: number of messages.

        Returns:
            One array per non-constant field (see `columns`), shape (n, *shape), of the
            field's dtype (`PRIMITIVE_DTYPES`).

        Raises:
            LogError: `data` does not hold `n` messages of this layout: another size, or a
                constant (string, sequence length, constant number, padding) that differs
                from the layout's.
        """
        if len(data) != n * self.size:
            raise LogError(
                f"{self.msgtype}: {len(data)} bytes are not {n} messages of {self.size} bytes"
            )
        buffer = np.frombuffer(data, dtype=np.uint8).reshape(n, self.size)
        template = np.frombuffer(bytes(self._template), dtype=np.uint8)
        if n and not np.array_equal(
            buffer[:, self._shared],
            np.broadcast_to(template[self._shared], (n, self._shared.sum())),
        ):
            raise LogError(f"{self.msgtype}: messages differ from the layout's constants")
        view = buffer.view(self._dtype)[:, 0]
        columns: dict[str, np.ndarray] = {}
        for path, spec in self.columns.items():
            columns[path] = np.empty((n, *spec.shape), dtype=PRIMITIVE_DTYPES[spec.basetype])
        for slot, name in zip(self._variable, self._dtype.names or (), strict=True):
            rows: tuple[Any, ...] = (slice(None), *slot.index)
            columns[slot.path][rows] = view[name]
        return columns
