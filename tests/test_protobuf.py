"""The hand-made protobuf encoding of the every-step messages (vic/logs/protobuf.py) against
the Foxglove SDK's own encoding of the same messages: the same bytes."""

import numpy as np
import pytest
from foxglove import messages as fm
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

from vic.logs import protobuf
from vic.model import robot

NAMES = list(robot.JOINT_NAMES)
TIMES = [0, 7, 999_999_999, 1_000_000_000, 1_000_000_001, 120_000_000_000, 123_456_789_012]


def _stamp(ns):
    return fm.Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)


@pytest.mark.parametrize("seed", range(3))
def test_joint_states_are_the_sdks_bytes(seed):
    rng = np.random.default_rng(seed)
    q, dq, tau = rng.normal(size=(3, len(TIMES), 7)) * 10.0 ** rng.integers(-5, 5, (3, 1, 7))
    q[0] = 0.0  # zeros are written, as the SDK writes them
    dq[1, 3] = -0.0
    rows = protobuf.joint_states(NAMES).table(
        {f"{name}{j}": values[:, j] for name, values in (("q", q), ("dq", dq), ("tau", tau))
         for j in range(7)})
    for i, ns in enumerate(TIMES):
        sdk = fm.JointStates(timestamp=_stamp(ns), joints=[
            fm.JointState(name=n, position=a, velocity=b, effort=c)
            for n, a, b, c in zip(NAMES, q[i], dq[i], tau[i])]).encode()
        assert protobuf.timestamp_field(ns) + rows[i].tobytes() == sdk


def _message_class(schema):
    """A protobuf message class from a schema's FileDescriptorSet (Google's protobuf)."""
    files = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    pool = descriptor_pool.DescriptorPool()
    for f in files.file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))


def test_poses_are_the_sdks_bytes_or_decode_equal():
    """The SDK leaves zero components of a Vector3 or Quaternion out (they are not optional
    fields); writing them decodes to the same message."""
    decode = _message_class(fm.PoseInFrame.get_schema()).FromString
    rng = np.random.default_rng(5)
    values = rng.normal(size=(len(TIMES), 7))
    values[2] = 0.0
    rows = protobuf.pose_in_frame("wam_base").table(
        dict(zip(("x", "y", "z", "qw", "qx", "qy", "qz"), values.T)))
    for i, ns in enumerate(TIMES):
        x, y, z, qw, qx, qy, qz = values[i]
        sdk = fm.PoseInFrame(timestamp=_stamp(ns), frame_id="wam_base", pose=fm.Pose(
            position=fm.Vector3(x=x, y=y, z=z),
            orientation=fm.Quaternion(w=qw, x=qx, y=qy, z=qz))).encode()
        mine = protobuf.timestamp_field(ns) + rows[i].tobytes()
        assert decode(mine) == decode(sdk)
        assert (mine == sdk) == bool(np.all(values[i] != 0))


def test_frame_transforms_decode_as_the_sdks():
    decode = _message_class(fm.FrameTransforms.get_schema()).FromString
    rng = np.random.default_rng(9)
    links = ["wam_link1", "wam_link2", "wam_tool"]
    frames = rng.normal(size=(len(TIMES), len(links), 7))
    frames[1, 0, :3] = 0.0  # a frame at the origin: the SDK leaves its zeros out
    bodies = [protobuf.frame_transform("wam_base", link).table(dict(zip(
        ("x", "y", "z", "qw", "qx", "qy", "qz"), frames[:, j, :].T))) for j, link in
        enumerate(links)]
    messages = {}
    for start, stop, stamps in protobuf.timestamp_runs(np.array(TIMES)):
        table = protobuf.frame_transforms(stamps, [b[start:stop] for b in bodies])
        messages.update({start + k: row.tobytes() for k, row in enumerate(table)})
    for i, ns in enumerate(TIMES):
        mine = messages[i]
        sdk = fm.FrameTransforms(transforms=[fm.FrameTransform(
            timestamp=_stamp(ns), parent_frame_id="wam_base", child_frame_id=link,
            translation=fm.Vector3(x=f[0], y=f[1], z=f[2]),
            rotation=fm.Quaternion(w=f[3], x=f[4], y=f[5], z=f[6]))
            for link, f in zip(links, frames[i])]).encode()
        assert decode(mine) == decode(sdk)
        assert (mine == sdk) == (i != 1)


def test_controller_is_googles_encoding_of_its_schema():
    """vic.Controller against Google's protobuf, from the schema the log carries: the same
    bytes where no field is zero (Google leaves zeros out; written, they decode the same)."""
    from vic.logs import topics as T

    fields = [(name, kind, part.stop - part.start)
              for name, kind, part in T.controller_columns(7)]
    schema = type("Schema", (), {"name": protobuf.CONTROLLER_MESSAGE,
                                 "data": protobuf.controller_schema(fields)})
    cls = _message_class(schema)
    rng = np.random.default_rng(3)
    n = 4
    columns = {"time": rng.uniform(0, 20, n)}
    for name, kind, width in fields:
        columns[name] = (rng.integers(0, 2, n) if kind == "bool" else
                         rng.normal(size=(n, width)) if kind == "doubles" else rng.normal(size=n))
    columns["saturated"][:3] = columns["paused"][:3] = 1
    columns["time"][3], columns["tau"][3, 2] = 0.0, 0.0
    for mode in (2, 0):
        rows = [r.tobytes() for r in protobuf.controller(fields, mode).table(columns)]
        for i, body in enumerate(rows):
            google = cls(time=columns["time"][i], mode=mode, **{
                name: (columns[name][i].tolist() if kind == "doubles" else
                       bool(columns[name][i]) if kind == "bool" else columns[name][i])
                for name, kind, _ in fields})
            assert cls.FromString(body) == google
            assert (body == google.SerializeToString()) == (i < 3 and mode != 0)


@pytest.mark.parametrize("n", [0, 1, 100])
def test_a_line_strip_decodes_as_the_sdks(n):
    decode = _message_class(fm.SceneUpdate.get_schema()).FromString
    points = np.random.default_rng(n).normal(size=(n, 3))
    ns = 12_345_000_000
    mine = protobuf.line_strip(protobuf.timestamp_field(ns), "wam_base", "/ee/trail", points,
                               (1.0, 0.55, 0.0), 4.0)
    sdk = fm.SceneUpdate(entities=[fm.SceneEntity(
        timestamp=_stamp(ns), frame_id="wam_base", id="/ee/trail", frame_locked=False,
        lines=[fm.LinePrimitive(
            type=fm.LinePrimitiveLineType.LineStrip, thickness=4.0, scale_invariant=True,
            pose=fm.Pose(position=fm.Vector3(x=0.0, y=0.0, z=0.0),
                         orientation=fm.Quaternion(w=1.0, x=0.0, y=0.0, z=0.0)),
            points=[fm.Point3(x=x, y=y, z=z) for x, y, z in points.tolist()],
            color=fm.Color(r=1.0, g=0.55, b=0.0, a=1.0))])]).encode()
    assert decode(mine) == decode(sdk)


def test_timestamp_runs_are_the_sdks_timestamps():
    """A chunk's timestamp fields at once (the log's every-step messages), against the SDK's
    field of each time: a JointStates with no joints is its timestamp alone."""
    ns = np.array(sorted({*TIMES, *range(998_000_000, 1_003_000_000, 1_000_000),
                          *range(0, 2**28 + 10**6, 2**20)}), np.int64)
    fields, starts = {}, []
    for start, stop, run in protobuf.timestamp_runs(ns):
        starts.append(start)
        assert len({len(r) for r in run}) == 1 and stop > start
        fields.update({start + k: row.tobytes() for k, row in enumerate(run)})
    assert starts[0] == 0 and sorted(fields) == list(range(len(ns)))
    for i, t in enumerate(ns.tolist()):
        sdk = fm.JointStates(timestamp=_stamp(t), joints=[]).encode()
        assert fields[i] == sdk
        assert protobuf.timestamp_field(t) == sdk  # one time, in Python
