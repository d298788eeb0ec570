"""Hand-written CDR (XCDR1, little endian) for the three messages of the 1 kHz loop.

rclpy turns every message into Python objects and lists (serialize/deserialize cost tens of us
per message in Python); the fast path of both nodes instead takes and publishes the serialized
bytes (`Subscription(raw=True)`, `Publisher.publish(bytes)`) and reads or writes the numbers
straight from/into preallocated numpy arrays with these codecs.

Wire format, after the 4-byte encapsulation header (00 01 00 00 = CDR little endian): every
primitive is aligned to its size *relative to the end of that header*; a string is
uint32 length (including the NUL) + bytes (no NUL) + NUL; a sequence is uint32 count + elements.

    sensor_msgs/JointState      int32 sec, uint32 nanosec, string frame_id, string[] name,
                                float64[] position, float64[] velocity, float64[] effort
    std_msgs/Float64MultiArray  MultiArrayDimension[] dim (string label, uint32 size, uint32 stride),
                                uint32 data_offset, float64[] data
    rosgraph_msgs/Clock         int32 sec, uint32 nanosec

Templates (constant prefixes) are produced once by rclpy's own serializer, so the byte layout is
the middleware's, not a guess; the tests compare every codec with serialize/deserialize_message.
Padding bytes written by other serializers may be arbitrary: decoders never rely on them.
Decoders read nothing without checking its bounds first: any bytes that are not a well-formed
message of their type (truncated, mutated, random) raise CdrError, never another exception.
`JointStateDecoder.layout` and `names_buffer` describe the last message read, for
raw_state.gather_known_state (compiled).
"""
from __future__ import annotations

import itertools
import struct

import numpy as np

HEADER = 4                      # encapsulation header length; alignment is relative to its end
_U32 = struct.Struct('<I')
_STAMP = struct.Struct('<iI')
NAMES_AT = 12                   # the frame_id + name section starts after the header and the stamp
# JointStateDecoder.layout: the last fully read message's length (-1: none), the length of its frame_id +
# name section (in names_buffer; -1: longer than NAMES_CAPACITY), the absolute offsets of the position,
# velocity, effort counts, the three counts, the offsets of the position and velocity doubles
LENGTH, NAMES_LENGTH, COUNT_AT, COUNTS, DATA_AT = 0, 1, 2, 5, 8
LAYOUT_SIZE = 10
NAMES_CAPACITY = 4096           # bytes of a frame_id + name section a gathering compares (longer: decoded in full)


def _align(offset: int, size: int) -> int:
    """Offset (absolute) rounded up so that offset - HEADER is a multiple of size."""
    return offset + (-(offset - HEADER)) % size


class CdrError(ValueError):
    """The bytes are not a well-formed message of the expected type."""


def _u32(raw: bytes, offset: int) -> int:
    """The uint32 at `offset` (already aligned); CdrError if the message ends before it."""
    if offset + 4 > len(raw):
        raise CdrError(f'message of {len(raw)} bytes ends before the uint32 at {offset}')
    return _U32.unpack_from(raw, offset)[0]


def _string(raw: bytes, offset: int) -> tuple[str, int]:
    offset = _align(offset, 4)
    length = _u32(raw, offset)
    start = offset + 4
    end = start + length
    if length == 0 or end > len(raw):
        raise CdrError(f'bad string length {length} at {offset}')
    if raw[end - 1] != 0 or raw.find(0, start, end - 1) != -1:     # one NUL, the last byte (a C string)
        raise CdrError(f'string at {offset} is not NUL-terminated or contains a NUL')
    return raw[start:end - 1].decode('utf-8', 'replace'), end


def _float64_sequence(raw: bytes, offset: int) -> tuple[int, int, int]:
    """(count, offset of the first double, offset after the sequence)."""
    offset = _align(offset, 4)
    count = _u32(raw, offset)
    data = _align(offset + 4, 8) if count else offset + 4
    end = data + 8 * count
    if end > len(raw):
        raise CdrError(f'float64 sequence of {count} overruns the message')
    return count, data, end


class JointStateDecoder:
    """Decodes serialized sensor_msgs/JointState without building a message object.

    After `decode(raw)`: `sec`, `nanosec` (header stamp), `names` (list of str, parsed only when
    the bytes of the frame_id + name section differ from the last message's), `position`,
    `velocity`, `effort` (read-only float64 views into `raw`, no copy). Raises CdrError; after
    one, the next message is decoded from scratch (no layout of a half-read message is reused).
    """

    def __init__(self):
        self.sec = 0
        self.nanosec = 0
        self.names: list[str] = []
        self.names_parsed = 0            # how many times the name section was parsed (diagnostics)
        self._names_bytes = b''          # bytes 12 .. start of the position sequence of the last parse
        self._position_at = 0            # absolute offset of the position sequence count
        self.position = self.velocity = self.effort = np.zeros(0)
        self.data_offsets: tuple[int, ...] = (0, 0, 0)    # absolute offsets of the three runs of doubles
        # the layout of the last message: its length, the three counts and one struct that reads
        # them back at their offsets (a message of the same length, names and counts has it too)
        self._counts: tuple[int, ...] = (0, 0, 0)
        self._length, self._counts_struct = -1, struct.Struct('<III')      # length -1: no layout yet
        self._rows_shape, self._rows_strides = None, None   # three equal, evenly spaced runs: one view
        self.layout = np.full(LAYOUT_SIZE, -1, dtype=np.int64)       # for gather_known_state
        self.names_buffer = np.zeros(NAMES_CAPACITY, dtype=np.uint8)  # the bytes NAMES_AT .. the position count

    def decode(self, raw: bytes) -> None:
        """Parse a serialized JointState into names, stamp and the position/velocity/effort views; raises
        CdrError."""
        try:
            self._decode(raw)
        except CdrError:
            self._names_bytes, self._length = b'', -1     # forget the cached layout
            self.layout[LENGTH] = -1
            raise

    def _decode(self, raw: bytes) -> None:
        if len(raw) < 24 or raw[1] != 1:
            raise CdrError('not a little-endian CDR JointState')
        self.sec, self.nanosec = _STAMP.unpack_from(raw, HEADER)
        cached = self._names_bytes
        same_names = bool(cached) and raw.startswith(cached, 12)
        if not (same_names and len(raw) == self._length
                and self._counts_struct.unpack_from(raw, self._position_at) == self._counts):
            self._read_layout(raw, self._position_at if same_names else self._parse_names(raw))
        (count_p, count_v, count_e), (data_p, data_v, data_e) = self._counts, self.data_offsets
        f8 = np.float64
        if self._rows_shape is not None:     # the usual case: one strided view, three row views of it
            rows = np.ndarray(self._rows_shape, f8, raw, data_p, self._rows_strides)
            self.position, self.velocity, self.effort = rows[0], rows[1], rows[2]
            return
        self.position = np.frombuffer(raw, f8, count_p, data_p)
        self.velocity = np.frombuffer(raw, f8, count_v, data_v)
        self.effort = np.frombuffer(raw, f8, count_e, data_e)

    def _read_layout(self, raw: bytes, offset: int) -> None:
        """Walk the three float64 sequences from `offset` (checking bounds) and remember the layout."""
        counts, data, count_at = [], [], []
        for _ in range(3):
            count_at.append(_align(offset, 4))
            count, start, offset = _float64_sequence(raw, offset)
            counts.append(count)
            data.append(start)
        gaps = [b - (a + 4) for a, b in itertools.pairwise(count_at)]
        self._counts_struct = struct.Struct(f'<I{gaps[0]}xI{gaps[1]}xI')
        self._counts, self.data_offsets, self._length = tuple(counts), tuple(data), len(raw)
        names_length = len(self._names_bytes)
        if names_length <= NAMES_CAPACITY:
            self.names_buffer[:names_length] = np.frombuffer(self._names_bytes, np.uint8)
        else:
            names_length = -1
        self.layout[:] = (len(raw), names_length, *count_at, *counts, data[0], data[1])
        # equal counts n > 0 with the runs one stride apart (n doubles + the next count, padded: the
        # layout of every JointState whose arrays have one length) -> a (3, n) view with that stride
        stride = data[1] - data[0]
        if counts[0] > 0 and counts[0] == counts[1] == counts[2] and data[2] - data[1] == stride:
            self._rows_shape, self._rows_strides = (3, counts[0]), (stride, 8)
        else:
            self._rows_shape, self._rows_strides = None, None

    def _parse_names(self, raw: bytes) -> int:
        _, offset = _string(raw, 12)                    # frame_id
        offset = _align(offset, 4)
        count = _u32(raw, offset)
        offset += 4
        names = []
        for _ in range(count):
            name, offset = _string(raw, offset)
            names.append(name)
        offset = _align(offset, 4)
        if names != self.names:
            self.names = names                          # a new list object: consumers re-index
        self._names_bytes = raw[12:offset]
        self._position_at = offset
        self.names_parsed += 1
        return offset


def _template(msg_type, **fields) -> bytes:
    from rclpy.serialization import serialize_message
    return bytes(serialize_message(msg_type(**fields)))


class Float64ArrayEncoder:
    """A serialized std_msgs/Float64MultiArray of fixed layout and size, written in place.

    `data` is a writable (size,) float64 view into the message bytes: fill it (np.copyto, out=...)
    and publish `to_bytes()`. The layout (dims) is serialized once, at construction.
    """

    def __init__(self, size: int, dims=()):
        from std_msgs.msg import Float64MultiArray, MultiArrayDimension, MultiArrayLayout
        layout = MultiArrayLayout(dim=[MultiArrayDimension(label=label, size=width, stride=stride)
                                       for label, width, stride in dims])
        template = _template(Float64MultiArray, layout=layout, data=[0.0] * size)
        self.size = size
        self.data_offset = len(template) - 8 * size
        if float64_array_data(template).size != size:
            raise CdrError('unexpected Float64MultiArray layout')
        self._buffer = bytearray(template)
        self.data = np.frombuffer(self._buffer, np.float64, size, self.data_offset)

    def to_bytes(self) -> bytes:
        """The serialized message (a copy of the buffer)."""
        return bytes(self._buffer)


def float64_array_data(raw: bytes) -> np.ndarray:
    """The `data` of a serialized std_msgs/Float64MultiArray as a read-only float64 view."""
    if len(raw) < 16 or raw[1] != 1:
        raise CdrError('not a little-endian CDR Float64MultiArray')
    n_dims = _u32(raw, HEADER)
    offset = HEADER + 4
    for _ in range(n_dims):
        _, offset = _string(raw, offset)
        offset = _align(offset, 4) + 8                   # size, stride
    offset = _align(offset, 4) + 4                       # data_offset
    count, data, _ = _float64_sequence(raw, offset)
    return np.frombuffer(raw, np.float64, count, data)


def float64_array_or_none(raw: bytes) -> np.ndarray | None:
    """float64_array_data(raw), or None where the bytes are not a readable Float64MultiArray (a command the
    forwarder cannot read: the bridge and the guard judge it as the wrong size)."""
    try:
        return float64_array_data(raw)
    except CdrError:
        return None


class JointStateEncoder:
    """A serialized sensor_msgs/JointState with fixed names (empty frame_id), written in place.

    `position`, `velocity`, `effort` are writable (n,) float64 views into the message bytes;
    `set_stamp(sec, nanosec)`; publish `to_bytes()`.
    """

    def __init__(self, names):
        from sensor_msgs.msg import JointState
        n = len(names)
        template = _template(JointState, name=list(names), position=[0.0] * n, velocity=[0.0] * n,
                             effort=[0.0] * n)
        decoder = JointStateDecoder()
        decoder.decode(template)
        self._buffer = bytearray(template)
        offsets = decoder.data_offsets             # the double runs, located in rclpy's own serialization
        f8 = np.float64
        self.position = np.frombuffer(self._buffer, f8, n, offsets[0])
        self.velocity = np.frombuffer(self._buffer, f8, n, offsets[1])
        self.effort = np.frombuffer(self._buffer, f8, n, offsets[2])

    def set_stamp(self, sec: int, nanosec: int) -> None:
        """Write header.stamp = (sec, nanosec) into the message."""
        _STAMP.pack_into(self._buffer, HEADER, sec, nanosec)

    def to_bytes(self) -> bytes:
        """The serialized message (a copy of the buffer)."""
        return bytes(self._buffer)


class ClockEncoder:
    """A serialized rosgraph_msgs/Clock (12 bytes)."""

    def __init__(self):
        self._buffer = bytearray(b'\x00\x01\x00\x00' + bytes(8))

    def encode(self, sec: int, nanosec: int) -> bytes:
        """The serialized Clock at (sec, nanosec)."""
        _STAMP.pack_into(self._buffer, HEADER, sec, nanosec)
        return bytes(self._buffer)
