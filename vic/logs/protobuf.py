"""The protobuf messages that the log writes every step, encoded a chunk at a time:
Foxglove's, and vic's own /controller (vic.Controller, its schema built here).

The Foxglove SDK builds a Python object per message, field and joint: about half of the
writer's time. These messages have a fixed layout but for the timestamp (doubles are fixed
64-bit fields; names and frame ids are constant), so a chunk of them is one numpy
structured array whose double columns are filled at once, cut into rows, each behind its
timestamp field. The bytes equal the SDK's own encoding, except that a pose component that
is exactly zero is written where the SDK leaves it out (it decodes the same; tested), and
the SDK's schemas describe them (foxglove.messages.X.get_schema()). vic.Controller is all
fixed fields too: doubles, packed arrays of doubles of a fixed length, bools (one byte).

Wire format: a field is a tag, (number << 3) | type, then its value: type 0 a varint, 1 a
64-bit little-endian double, 2 a varint length and that many bytes (a string or a message).
"""

from __future__ import annotations

import functools

import numpy as np
from google.protobuf import descriptor_pb2

DOUBLE, LENGTH, VARINT = 1, 2, 0


def _tag(number: int, kind: int) -> bytes:
    return _varint(number << 3 | kind)


def _varint(value: int) -> bytes:
    out = bytearray()
    while True:
        byte, value = value & 0x7F, value >> 7
        if value:
            out.append(byte | 0x80)
        else:
            out.append(byte)
            return bytes(out)


@functools.lru_cache(maxsize=1024)
def _length(number: int, size: int) -> bytes:
    return _tag(number, LENGTH) + _varint(size)


def _string(number: int, text: str) -> bytes:
    data = text.encode()
    return _length(number, len(data)) + data


_VARINT_STARTS = np.array([1 << (7 * k) for k in range(10)], np.uint64)  # 1, 128, 16384, ...


def _varint_lengths(values: np.ndarray) -> np.ndarray:
    """Bytes of each value's varint (n,), 0 for a zero (a field the SDK leaves out)."""
    return np.searchsorted(_VARINT_STARTS, values, side="right")


def _varints(values: np.ndarray, length: int) -> np.ndarray:
    """The varints (n, length) uint8 of values that take `length` bytes each."""
    shifts = np.arange(length, dtype=np.uint64) * np.uint64(7)
    out = ((values[:, None] >> shifts) & np.uint64(0x7F)).astype(np.uint8)
    out[:, :-1] |= 0x80
    return out


def timestamp_runs(ns: np.ndarray):
    """timestamp_field of each of ns (n,) ascending, in runs of one length: (start, stop,
    fields (stop - start, length) uint8) for ns[start:stop]."""
    seconds, nanos = np.divmod(ns.astype(np.uint64), np.uint64(1_000_000_000))
    lengths = np.column_stack([_varint_lengths(seconds), _varint_lengths(nanos)])
    cuts = np.flatnonzero(np.any(lengths[1:] != lengths[:-1], axis=1)) + 1
    for start, stop in zip([0, *cuts], [*cuts, len(ns)]):
        parts = []
        for (tag, values), length in zip(((0x08, seconds), (0x10, nanos)), lengths[start]):
            if length:
                parts += [np.full((stop - start, 1), tag, np.uint8),
                          _varints(values[start:stop], int(length))]
        body = sum(p.shape[1] for p in parts)
        head = np.tile(np.array([0x0A, body], np.uint8), (stop - start, 1))
        yield start, stop, np.concatenate([head, *parts], axis=1)


def timestamp_field(ns: int) -> bytes:
    """Field 1: a google.protobuf.Timestamp of `ns` nanoseconds (seconds, nanos; a zero one
    left out, as the SDK does). One time, in Python: timestamp_runs of one time took 35
    times as long in numpy's calls (57 against 1.6 us, timed by hand; the trail's messages,
    one every 100 steps, paid 0.6 us a step for it)."""
    seconds, nanos = divmod(int(ns), 1_000_000_000)
    body = (b"\x08" + _varint(seconds) if seconds else b"") + \
        (b"\x10" + _varint(nanos) if nanos else b"")
    return _length(1, len(body)) + body


class Layout:
    """A message's constant bytes with fixed-size fields between them: `parts` alternate a
    constant (bytes) and a column: the name of a double, or (name, numpy dtype) for any
    other fixed size (("tau", ("<f8", 7)): seven doubles; ("paused", "u1"): one byte)."""

    def __init__(self, parts: list):
        fields, self.constants, self.columns = [], {}, []
        for k, part in enumerate(parts):
            if isinstance(part, bytes):
                fields.append((f"c{k}", f"S{len(part)}"))
                self.constants[f"c{k}"] = part
            else:
                name, kind = (part, "<f8") if isinstance(part, str) else part
                fields.append((name, *kind) if isinstance(kind, tuple) else (name, kind))
                self.columns.append(name)
        self.dtype = np.dtype(fields)

    def blob(self, values: dict) -> bytes:
        """The messages of the columns in `values` ((n,), or (n, k) for an array of k), one
        after another."""
        n = len(next(iter(values.values())))
        table = np.empty(n, self.dtype)
        for name, constant in self.constants.items():
            table[name] = constant
        for name in self.columns:
            table[name] = values[name]
        return table.tobytes()

    def table(self, values: dict) -> np.ndarray:
        """The messages of `blob` as rows (n, size) of bytes (uint8)."""
        return np.frombuffer(self.blob(values), np.uint8).reshape(-1, self.dtype.itemsize)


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


def frame_transforms(stamps: np.ndarray, bodies: list[np.ndarray]) -> np.ndarray:
    """foxglove.FrameTransforms (n, size) bytes: one transform (field 1) per body (each
    (n, its size)), each behind its row's timestamp field (stamps (n, length), one length)."""
    parts = []
    for body in bodies:
        head = np.frombuffer(_length(1, stamps.shape[1] + body.shape[1]), np.uint8)
        parts += [np.broadcast_to(head, (len(body), len(head))), stamps, body]
    return np.concatenate(parts, axis=1)


def pose_in_frame(frame: str) -> Layout:
    """foxglove.PoseInFrame without its timestamp: frame id (2) and pose (3), columns
    x, y, z (position) and qx, qy, qz, qw (orientation)."""
    position = [*_double(1, "x"), *_double(2, "y"), *_double(3, "z")]
    orientation = [*_double(1, "qx"), *_double(2, "qy"), *_double(3, "qz"), *_double(4, "qw")]
    pose = [_length(1, 3 * 9), *position, _length(2, 4 * 9), *orientation]
    size = 2 + 3 * 9 + 2 + 4 * 9
    return Layout(_merge([_string(2, frame), _length(3, size), *pose]))


CONTROLLER_MESSAGE = "vic.Controller"
_PROTO = descriptor_pb2.FieldDescriptorProto
_KINDS = {"double": (_PROTO.TYPE_DOUBLE, _PROTO.LABEL_OPTIONAL),
          "doubles": (_PROTO.TYPE_DOUBLE, _PROTO.LABEL_REPEATED),
          "bool": (_PROTO.TYPE_BOOL, _PROTO.LABEL_OPTIONAL),
          "int32": (_PROTO.TYPE_INT32, _PROTO.LABEL_OPTIONAL)}


def _controller_fields(fields: list[tuple[str, str, int]]) -> list[tuple[int, str, str, int]]:
    """(number, name, kind, width) of vic.Controller's fields: time (1) and mode (2, an
    int32), then `fields` (name, kind: double, doubles or bool, width) from 3 on."""
    return [(1, "time", "double", 1), (2, "mode", "int32", 1),
            *((k + 3, name, kind, width) for k, (name, kind, width) in enumerate(fields))]


def controller_schema(fields: list[tuple[str, str, int]]) -> bytes:
    """vic.Controller's FileDescriptorSet (proto3; the arrays packed, as proto3 has them)."""
    message = descriptor_pb2.DescriptorProto(name=CONTROLLER_MESSAGE.split(".")[1])
    for number, name, kind, _ in _controller_fields(fields):
        kind, label = _KINDS[kind]
        message.field.add(name=name, number=number, type=kind, label=label)
    files = descriptor_pb2.FileDescriptorSet()
    files.file.add(name="vic/Controller.proto", package="vic", syntax="proto3",
                   message_type=[message])
    return files.SerializeToString()


def controller(fields: list[tuple[str, str, int]], mode: int) -> Layout:
    """vic.Controller with its mode fixed: columns time, then each field's name (a double,
    `width` doubles, or a byte 0 or 1 for a bool). Every field is written, a zero too (it
    decodes the same)."""
    parts = []
    for number, name, kind, width in _controller_fields(fields):
        if kind == "int32":
            parts.append(_tag(number, VARINT) + _varint(mode))
        elif kind == "double":
            parts += _double(number, name)
        elif kind == "doubles":
            parts += [_length(number, 8 * width), (name, ("<f8", (width,)))]
        else:
            parts += [_tag(number, VARINT), (name, "u1")]
    return Layout(_merge(parts))


_POINT = Layout(_merge([_length(5, 27), *_double(1, "x"), *_double(2, "y"), *_double(3, "z")]))


def line_strip(stamp: bytes, frame: str, name: str, points: np.ndarray, color: tuple,
               thickness: float) -> bytes:
    """foxglove.SceneUpdate of one entity `name` (its timestamp field `stamp`, in `frame`)
    with one line strip through `points` (n, 3) m, `thickness` px, scale invariant, at the
    identity pose, in `color` (r, g, b; opaque). The points, a fixed layout each, are
    encoded at once."""
    points = np.asarray(points, float)
    body = _POINT.blob(dict(zip("xyz", points.T))) if len(points) else b""
    pose = _length(1, 0) + _length(2, 9) + _tag(4, DOUBLE) + np.float64(1.0).tobytes()
    rgba = b"".join(_tag(k + 1, DOUBLE) + np.float64(v).tobytes()
                    for k, v in enumerate((*color, 1.0)))
    line = (_length(2, len(pose)) + pose + _tag(3, DOUBLE) + np.float64(thickness).tobytes()
            + _tag(4, VARINT) + b"\x01" + body + _length(6, len(rgba)) + rgba)
    entity = stamp + _string(2, frame) + _string(3, name) + _length(11, len(line)) + line
    return _length(2, len(entity)) + entity
