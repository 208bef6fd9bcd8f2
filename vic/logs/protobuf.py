"""Foxglove's protobuf messages that the log writes every step, encoded a chunk at a time.

The Foxglove SDK builds a Python object per message, field and joint: about half of the
writer's time. These messages have a fixed layout but for the timestamp (doubles are fixed
64-bit fields; names and frame ids are constant), so a chunk of them is one numpy
structured array whose double columns are filled at once, cut into rows, each behind its
timestamp field. The bytes equal the SDK's own encoding, except that a pose component that
is exactly zero is written where the SDK leaves it out (it decodes the same; tested), and
the SDK's schemas describe them (foxglove.messages.X.get_schema()).

Wire format: a field is a tag, (number << 3) | type, then its value: type 0 a varint, 1 a
64-bit little-endian double, 2 a varint length and that many bytes (a string or a message).
"""

from __future__ import annotations

import numpy as np

DOUBLE, LENGTH, VARINT = 1, 2, 0


def _tag(number: int, kind: int) -> bytes:
    return bytes([number << 3 | kind])


def _varint(value: int) -> bytes:
    out = bytearray()
    while True:
        byte, value = value & 0x7F, value >> 7
        if value:
            out.append(byte | 0x80)
        else:
            out.append(byte)
            return bytes(out)


def _length(number: int, size: int) -> bytes:
    return _tag(number, LENGTH) + _varint(size)


def _string(number: int, text: str) -> bytes:
    data = text.encode()
    return _length(number, len(data)) + data


_NANOS: dict[int, bytes] = {}  # nanos -> its field: a run's steps repeat them every second


def timestamp_field(ns: int) -> bytes:
    """Field 1: a google.protobuf.Timestamp of `ns` nanoseconds (seconds, nanos; a zero one
    left out, as the SDK does)."""
    seconds, nanos = divmod(ns, 1_000_000_000)
    part = _NANOS.get(nanos)
    if part is None:
        part = _NANOS[nanos] = b"\x10" + _varint(nanos) if nanos else b""
        if len(_NANOS) > 100_000:
            _NANOS.clear()
    body = (b"\x08" + _varint(seconds) if seconds else b"") + part
    return b"\x0a" + bytes((len(body),)) + body  # a body is never 128 bytes long


class Layout:
    """A message's constant bytes with double fields between them: `parts` alternate a
    constant (bytes) and the name of a double column."""

    def __init__(self, parts: list):
        fields, self.constants, self.columns = [], {}, []
        for k, part in enumerate(parts):
            if isinstance(part, bytes):
                fields.append((f"c{k}", f"S{len(part)}"))
                self.constants[f"c{k}"] = part
            else:
                fields.append((part, "<f8"))
                self.columns.append(part)
        self.dtype = np.dtype(fields)

    def rows(self, values: dict) -> list[bytes]:
        """One message body per row of the (n,) columns in `values`."""
        n = len(next(iter(values.values())))
        table = np.empty(n, self.dtype)
        for name, constant in self.constants.items():
            table[name] = constant
        for name in self.columns:
            table[name] = values[name]
        blob, size = table.tobytes(), self.dtype.itemsize
        return [blob[k:k + size] for k in range(0, n * size, size)]


def _double(number: int, column: str) -> list:
    return [_tag(number, DOUBLE), column]


def _merge(parts: list) -> list:
    """Adjacent constants joined (numpy's S fields must not be empty)."""
    out = []
    for part in parts:
        if isinstance(part, bytes) and out and isinstance(out[-1], bytes):
            out[-1] += part
        else:
            out.append(part)
    return out


def joint_states(names: list[str]) -> Layout:
    """foxglove.JointStates without its timestamp: per joint (field 2) its name (1),
    position (2), velocity (3) and effort (5), columns q{j}, dq{j}, tau{j}."""
    parts = []
    for j, name in enumerate(names):
        joint = [_string(1, name), *_double(2, f"q{j}"), *_double(3, f"dq{j}"),
                 *_double(5, f"tau{j}")]
        size = len(joint[0]) + 3 * 9
        parts += [_length(2, size), *joint]
    return Layout(_merge(parts))


def frame_transform(parent: str, child: str) -> Layout:
    """foxglove.FrameTransform without its timestamp: parent (2) and child (3) frame ids,
    translation (4) and rotation (5), columns x, y, z and qx, qy, qz, qw."""
    translation = [*_double(1, "x"), *_double(2, "y"), *_double(3, "z")]
    rotation = [*_double(1, "qx"), *_double(2, "qy"), *_double(3, "qz"), *_double(4, "qw")]
    return Layout(_merge([_string(2, parent), _string(3, child), _length(4, 3 * 9),
                          *translation, _length(5, 4 * 9), *rotation]))


def frame_transforms(stamp: bytes, bodies: list[bytes]) -> bytes:
    """foxglove.FrameTransforms: one transform (field 1) per body, each behind `stamp`."""
    return b"".join(_length(1, len(stamp) + len(body)) + stamp + body for body in bodies)


def pose_in_frame(frame: str) -> Layout:
    """foxglove.PoseInFrame without its timestamp: frame id (2) and pose (3), columns
    x, y, z (position) and qx, qy, qz, qw (orientation)."""
    position = [*_double(1, "x"), *_double(2, "y"), *_double(3, "z")]
    orientation = [*_double(1, "qx"), *_double(2, "qy"), *_double(3, "qz"), *_double(4, "qw")]
    pose = [_length(1, 3 * 9), *position, _length(2, 4 * 9), *orientation]
    size = 2 + 3 * 9 + 2 + 4 * 9
    return Layout(_merge([_string(2, frame), _length(3, size), *pose]))
