"""Write a run's MCAP log with the Foxglove SDK (Foxglove's own schemas where one exists)."""

from __future__ import annotations

import json
from pathlib import Path

import foxglove
import numpy as np
import orjson
from foxglove import messages as fm
from foxglove.channels import SceneUpdateChannel
from foxglove.mcap import MCAPWriteOptions

from vic.logs import protobuf
from vic.logs import topics as T
from vic.model import robot


def _stamp(ns: int) -> fm.Timestamp:
    return fm.Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)


class File:
    """The MCAP file as the SDK writes it. The SDK only logs a failed write and goes on, so
    this keeps the first failure (`error`) for the writer to stop at."""

    def __init__(self, path: Path):
        self._file = path.open("wb", buffering=1 << 20)
        self.error: OSError | None = None

    def _guard(self, call, *args):
        try:
            return call(*args)
        except OSError as exc:
            if self.error is None:
                self.error = exc
            raise

    def write(self, data) -> int:
        return self._guard(self._file.write, data)

    def flush(self) -> None:
        self._guard(self._file.flush)

    def seek(self, offset: int, whence: int = 0) -> int:
        return self._guard(self._file.seek, offset, whence)

    def close(self) -> None:
        try:
            self._guard(self._file.close)
        except OSError:
            pass  # kept in `error`


class LogWriter:
    """One MCAP file. Call the topic methods with integer log times in ns, then close().
    `failure` is the first write that failed (the file then holds what came before)."""

    def __init__(self, path: str | Path, joint_names=robot.JOINT_NAMES, frame: str = T.FRAME):
        self.path = Path(path)
        self.frame = frame  # the robot's base link: the frame of every pose and scene
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._context = foxglove.Context()
        self._file = File(self.path)
        # zstd in this process's thread (more threads would take the control loop's core), at
        # level 1: as small as the default level on these logs, and faster
        options = MCAPWriteOptions(compression_threads=0, compression_level=1)
        self._mcap = foxglove.open_mcap(self._file, context=self._context,
                                        writer_options=options)
        ctx = self._context
        # the every-step topics are encoded a chunk at a time (vic.logs.protobuf)
        self._joints, self._ee, self._ref = (
            foxglove.Channel(topic, schema=kind.get_schema(), message_encoding="protobuf",
                             context=ctx)
            for topic, kind in ((T.JOINT_STATES, fm.JointStates), (T.EE_POSE, fm.PoseInFrame),
                                (T.EE_REFERENCE, fm.PoseInFrame)))
        # the SDK's own log calls, past its Python wrapper's type checks (bytes are given)
        self._log_step = [channel.base.log for channel in (self._joints, self._ee, self._ref)]
        self._joint_layout = protobuf.joint_states(list(joint_names))
        self._pose_layout = protobuf.pose_in_frame(frame)
        self._tf = foxglove.Channel(T.TF, schema=fm.FrameTransforms.get_schema(),
                                    message_encoding="protobuf", context=ctx)
        self._log_tf, self._tf_layouts = self._tf.base.log, {}
        self._obstacles = SceneUpdateChannel(T.OBSTACLES, context=ctx)
        self._ellipsoid = SceneUpdateChannel(T.STIFFNESS_ELLIPSOID, context=ctx)
        self._controller_fields = [(name, kind, part.stop - part.start) for name, kind, part
                                   in T.controller_columns(len(joint_names))]
        self._controller_layouts = {}  # mode -> its vic.Controller layout
        self._controller = foxglove.Channel(
            T.CONTROLLER, message_encoding="protobuf", context=ctx, schema=foxglove.Schema(
                name=protobuf.CONTROLLER_MESSAGE, encoding="protobuf",
                data=protobuf.controller_schema(self._controller_fields)))
        self._json = {topic: foxglove.Channel(topic, schema=schema, message_encoding="json",
                                              context=ctx)
                      for topic, schema in ((T.STIFFNESS, T.STIFFNESS_SCHEMA),
                                            (T.PUSHES, T.PUSH_SCHEMA),
                                            (T.ARM_CLEARANCE, T.ARM_CLEARANCE_SCHEMA),
                                            (T.CONTACTS, T.CONTACTS_SCHEMA))}
        self._json[T.ROBOT_DESCRIPTION] = foxglove.Channel(
            T.ROBOT_DESCRIPTION, message_encoding="json", context=ctx,
            schema=foxglove.Schema(name=T.ROBOT_DESCRIPTION_SCHEMA_NAME, encoding="jsonschema",
                                   data=json.dumps(T.ROBOT_DESCRIPTION_SCHEMA).encode()))
        self._lines = {topic: foxglove.Channel(topic, schema=fm.SceneUpdate.get_schema(),
                                               message_encoding="protobuf", context=ctx).base.log
                       for topic in (T.REFERENCE_PATH, T.TRAIL)}
        self._log_step.append(self._controller.base.log)
        self._log_stiffness = self._json[T.STIFFNESS].base.log

    def robot_description(self, urdf: str) -> None:
        self._json[T.ROBOT_DESCRIPTION].log({"data": urdf}, log_time=0)
        self._mcap.attach(log_time=0, create_time=0, name="wam7.urdf",
                          media_type="application/xml", data=urdf.encode())

    def encode(self, q, dq, tau, ee, ref) -> tuple[list, list, list]:
        """The bodies (all but the timestamp) of a chunk's /joint_states, /ee/pose and
        /ee/reference messages: q, dq, tau (n, 7); ee, ref (n, 7) position then w, x, y, z."""
        joints = {f"{name}{j}": values[:, j] for name, values in (("q", q), ("dq", dq),
                                                                  ("tau", tau))
                  for j in range(q.shape[1])}
        poses = [self._pose_layout.rows(dict(zip(("x", "y", "z", "qw", "qx", "qy", "qz"),
                                                 pose.T))) for pose in (ee, ref)]
        return self._joint_layout.rows(joints), *poses

    def encode_controller(self, mode: int, columns: dict) -> list[bytes]:
        """A chunk's /controller messages: `columns` holds time (n,) and every field of
        T.controller_columns ((n,) or (n, width); a bool as 0 or 1)."""
        if mode not in self._controller_layouts:
            self._controller_layouts[mode] = protobuf.controller(self._controller_fields, mode)
        return self._controller_layouts[mode].rows(columns)

    def steps(self, ns: list[int], joints: list, ee: list, ref: list, controller: list,
              after: dict) -> None:
        """The every-step topics of a chunk, from the bodies `encode` and `encode_controller`
        made; after step i, the calls in after[i] (the other topics' messages of that step,
        so the file keeps the steps in order). This runs 1000 times a simulated second."""
        log_joints, log_ee, log_ref, log_controller = self._log_step
        stamp = protobuf.timestamp_field
        for i, (t, j, e, r, c) in enumerate(zip(ns, joints, ee, ref, controller)):
            head = stamp(t)
            log_joints(head + j, t)
            log_ee(head + e, t)
            log_ref(head + r, t)
            log_controller(c, t)
            if i in after:
                for call in after[i]:
                    call()

    def stiffness(self, ns: int, time: float, k_pos: list, k_ori: list, pos_norms: list,
                  ori_norms: list) -> None:
        """The K_P blocks in use (9 floats each, row-major) and their column norms (3 each)."""
        self._log_stiffness(orjson.dumps({
            "time": time, "position": k_pos, "orientation": k_ori,
            "position_column_norms": pos_norms, "orientation_column_norms": ori_norms}), ns)

    def encode_frames(self, links: list[str], frames: np.ndarray) -> list[list[bytes]]:
        """Per row of frames (n, L, 7: per link its origin, then w, x, y, z in the base frame)
        the bodies of its /tf transforms (vic.logs.protobuf)."""
        bodies = []
        for j, link in enumerate(links):
            if link not in self._tf_layouts:
                self._tf_layouts[link] = protobuf.frame_transform(self.frame, link)
            bodies.append(self._tf_layouts[link].rows(dict(zip(
                ("x", "y", "z", "qw", "qx", "qy", "qz"), frames[:, j, :].T))))
        return [list(row) for row in zip(*bodies)]

    def frames(self, ns: int, bodies: list[bytes]) -> None:
        """/tf: the links' frames, from the bodies `encode_frames` made."""
        self._log_tf(protobuf.frame_transforms(protobuf.timestamp_field(ns), bodies), ns)

    def obstacles(self, ns: int, spheres: list[tuple[str, np.ndarray, float, bool]]) -> None:
        """Obstacles as spheres (diameter = 2 radius); inactive ones as deletions."""
        entities, deletions = [], []
        for name, centre, radius, active in spheres:
            if active:
                entities.append(fm.SceneEntity(
                    timestamp=_stamp(ns), frame_id=self.frame, id=name, frame_locked=False,
                    spheres=[fm.SpherePrimitive(
                        pose=fm.Pose(position=fm.Vector3(x=float(centre[0]), y=float(centre[1]),
                                                         z=float(centre[2])),
                                     orientation=fm.Quaternion(w=1.0, x=0.0, y=0.0, z=0.0)),
                        size=fm.Vector3(x=2 * radius, y=2 * radius, z=2 * radius),
                        color=fm.Color(r=0.9, g=0.2, b=0.1, a=0.4))]))
            else:
                deletions.append(fm.SceneEntityDeletion(
                    timestamp=_stamp(ns), type=fm.SceneEntityDeletionType.MatchingId, id=name))
        self._obstacles.log(fm.SceneUpdate(deletions=deletions, entities=entities), log_time=ns)

    def ellipsoid(self, ns: int, centre, quat, size) -> None:
        """The stiffness ellipsoid: a sphere at the TCP `centre` (3,), rotated by `quat` (w, x,
        y, z) and scaled to the diameters `size` (3,) (vic.logs.ellipsoid)."""
        w, x, y, z = map(float, quat)
        sphere = fm.SpherePrimitive(
            pose=fm.Pose(position=fm.Vector3(x=float(centre[0]), y=float(centre[1]),
                                             z=float(centre[2])),
                         orientation=fm.Quaternion(w=w, x=x, y=y, z=z)),
            size=fm.Vector3(x=float(size[0]), y=float(size[1]), z=float(size[2])),
            color=fm.Color(r=0.1, g=0.4, b=0.9, a=0.35))
        self._ellipsoid.log(fm.SceneUpdate(entities=[fm.SceneEntity(
            timestamp=_stamp(ns), frame_id=self.frame, id="stiffness", frame_locked=False,
            spheres=[sphere])]), log_time=ns)

    def polyline(self, ns: int, topic: str, points, color: tuple) -> None:
        """The line through `points` (n, 3) m on `topic` (T.REFERENCE_PATH or T.TRAIL; a later
        one replaces it), 4 px wide (vic.logs.protobuf.line_strip)."""
        self._lines[topic](protobuf.line_strip(protobuf.timestamp_field(ns), self.frame, topic,
                                               points, color, 4.0), ns)

    def push(self, ns: int, time: float, link: str, force, torque, active: bool) -> None:
        self._json[T.PUSHES].log({"time": time, "link": link, "active": active,
                                  "force": list(map(float, force)),
                                  "torque": list(map(float, torque))}, log_time=ns)

    def arm_clearance(self, ns: int, time: float, names: list, distance, part: list,
                      active) -> None:
        self._json[T.ARM_CLEARANCE].log({"time": time, "obstacles": names,
                                         "distance": [float(d) for d in distance], "part": part,
                                         "active": [bool(a) for a in active]}, log_time=ns)

    def contacts(self, ns: int, time: float, names: list, force) -> None:
        self._json[T.CONTACTS].log({"time": time, "obstacles": names,
                                    "force": [float(f) for f in force]}, log_time=ns)

    def metadata(self, metadata: dict) -> None:
        """A `vic` metadata record (strings, or JSON for anything else); a later one adds to
        and overrides an earlier one (vic.logs.reader)."""
        self._mcap.write_metadata(T.METADATA, {k: v if isinstance(v, str) else json.dumps(v)
                                              for k, v in metadata.items()})

    @property
    def failure(self) -> OSError | None:
        return self._file.error

    def close(self, metadata: dict) -> None:
        """Record the metadata (strings, or JSON for anything else) and finish the file. After
        a failed write only the file is closed: what it holds stays recoverable."""
        try:
            if self.failure is None:
                self.metadata(metadata)
            self._mcap.close()
        except RuntimeError:  # the SDK's report of a failed write, kept in `failure`
            if self.failure is None:
                raise
        self._file.close()
