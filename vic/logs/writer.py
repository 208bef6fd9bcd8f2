"""Write a run's MCAP log: Foxglove's own schemas where one exists (foxglove.messages), vic's
where none does, into an MCAP file written a chunk at a time (vic.logs.mcap_file)."""

from __future__ import annotations

import contextlib
import json
from pathlib import Path

import numpy as np
import orjson
from foxglove import messages as fm

import vic
from vic.logs import protobuf
from vic.logs import topics as T
from vic.logs.mcap_file import McapFile
from vic.model import robot


def _stamp(ns: int) -> fm.Timestamp:
    return fm.Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)


class LogWriter:
    """One MCAP file. Call the topic methods with integer log times in ns, end each of the
    runner's chunks with end_chunk(), then close(). `failure` is the first write that
    failed (the file then holds the chunks before it)."""

    def __init__(self, path: str | Path, joint_names=robot.JOINT_NAMES, frame: str = T.FRAME):
        self.path = Path(path)
        self.frame = frame  # the robot's base link: the frame of every pose and scene
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = McapFile(self.path, f"vic {vic.__version__}")
        self._schemas, self._ids = {}, {}  # schema name -> id, topic -> channel id
        self._topics = {}  # topic -> (message encoding, schema name, encoding, data)
        for topic, kind in ((T.JOINT_STATES, fm.JointStates), (T.EE_POSE, fm.PoseInFrame),
                            (T.EE_REFERENCE, fm.PoseInFrame), (T.TF, fm.FrameTransforms),
                            *((t, fm.SceneUpdate) for t in (T.REFERENCE_PATH, T.TRAIL,
                                                            T.OBSTACLES, T.STIFFNESS_ELLIPSOID))):
            schema = kind.get_schema()
            self._topics[topic] = ("protobuf", schema.name, schema.encoding, schema.data)
        for topic, schema in ((T.STIFFNESS, T.STIFFNESS_SCHEMA), (T.PUSHES, T.PUSH_SCHEMA),
                              (T.ARM_CLEARANCE, T.ARM_CLEARANCE_SCHEMA),
                              (T.CONTACTS, T.CONTACTS_SCHEMA),
                              (T.ROBOT_DESCRIPTION, T.ROBOT_DESCRIPTION_SCHEMA)):
            name = ("vic" + topic.replace("/", ".") if topic != T.ROBOT_DESCRIPTION
                    else T.ROBOT_DESCRIPTION_SCHEMA_NAME)
            self._topics[topic] = ("json", name, "jsonschema", json.dumps(schema).encode())
        self._controller_fields = [(name, kind, part.stop - part.start) for name, kind, part
                                   in T.controller_columns(len(joint_names))]
        self._topics[T.CONTROLLER] = ("protobuf", protobuf.CONTROLLER_MESSAGE, "protobuf",
                                      protobuf.controller_schema(self._controller_fields))
        self._controller_layouts = {}  # mode -> its vic.Controller layout
        # the every-step topics are encoded a chunk at a time (vic.logs.protobuf)
        self._joint_layout = protobuf.joint_states(list(joint_names))
        self._pose_layout = protobuf.pose_in_frame(frame)
        self._tf_layouts = {}  # link -> its FrameTransform layout

    def _channel(self, topic: str) -> int:
        """The topic's channel id, registered (with its schema) at its first message: a
        log holds the topics that have messages."""
        channel = self._ids.get(topic)
        if channel is None:
            message_encoding, name, encoding, data = self._topics[topic]
            if name not in self._schemas:
                self._schemas[name] = self._file.schema(name, encoding, data)
            channel = self._ids[topic] = self._file.channel(topic, message_encoding,
                                                            self._schemas[name])
        return channel

    def _message(self, topic: str, ns: int, data: bytes) -> None:
        self._file.message(self._channel(topic), ns, data)

    def robot_description(self, urdf: str) -> None:
        self._message(T.ROBOT_DESCRIPTION, 0, orjson.dumps({"data": urdf}))
        self._file.attachment("wam7.urdf", "application/xml", urdf.encode())

    def encode(self, q, dq, tau, ee, ref) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The bodies (all but the timestamp; (n, size) bytes each) of a chunk's
        /joint_states, /ee/pose and /ee/reference messages: q, dq, tau (n, N); ee, ref (n, 7)
        position then w, x, y, z."""
        joints = {f"{name}{j}": values[:, j] for name, values in (("q", q), ("dq", dq),
                                                                  ("tau", tau))
                  for j in range(q.shape[1])}
        poses = [self._pose_layout.table(dict(zip(("x", "y", "z", "qw", "qx", "qy", "qz"),
                                                  pose.T))) for pose in (ee, ref)]
        return self._joint_layout.table(joints), *poses

    def encode_controller(self, mode: int, columns: dict) -> np.ndarray:
        """A chunk's /controller messages ((n, size) bytes): `columns` holds time (n,) and
        every field of T.controller_columns ((n,) or (n, width); a bool as 0 or 1)."""
        if mode not in self._controller_layouts:
            self._controller_layouts[mode] = protobuf.controller(self._controller_fields, mode)
        return self._controller_layouts[mode].table(columns)

    def steps(self, ns: np.ndarray, joints, ee, ref, controller) -> None:
        """The every-step topics of a chunk's steps at ns (n,), from the bodies `encode` and
        `encode_controller` made (/controller's carry their own time)."""
        for start, stop, stamps in protobuf.timestamp_runs(ns):
            for topic, bodies in ((T.JOINT_STATES, joints), (T.EE_POSE, ee),
                                  (T.EE_REFERENCE, ref)):
                self._file.messages(self._channel(topic), ns[start:stop],
                                    np.concatenate([stamps, bodies[start:stop]], axis=1))
        self._file.messages(self._channel(T.CONTROLLER), ns, controller)

    def end_chunk(self, background: bool = False) -> None:
        """The messages so far into the file, as one chunk; `background`: compressed and
        written in the file's thread while the caller goes on (vic.logs.mcap_file)."""
        self._file.end_chunk(background)

    def stiffness(self, ns: int, time: float, k_pos: list, k_ori: list, pos_norms: list,
                  ori_norms: list) -> None:
        """The K_P blocks in use (9 floats each, row-major) and their column norms (3 each)."""
        self._message(T.STIFFNESS, ns, orjson.dumps({
            "time": time, "position": k_pos, "orientation": k_ori,
            "position_column_norms": pos_norms, "orientation_column_norms": ori_norms}))

    def frames(self, ns: np.ndarray, links: list[str], frames: np.ndarray) -> None:
        """/tf at ns (n,): frames (n, L, 7) holds per link its origin, then w, x, y, z, in
        the base frame (vic.logs.protobuf)."""
        bodies = []
        for j, link in enumerate(links):
            if link not in self._tf_layouts:
                self._tf_layouts[link] = protobuf.frame_transform(self.frame, link)
            bodies.append(self._tf_layouts[link].table(dict(zip(
                ("x", "y", "z", "qw", "qx", "qy", "qz"), frames[:, j, :].T))))
        for start, stop, stamps in protobuf.timestamp_runs(ns):
            self._file.messages(self._channel(T.TF), ns[start:stop], protobuf.frame_transforms(
                stamps, [body[start:stop] for body in bodies]))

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
        self._message(T.OBSTACLES, ns, fm.SceneUpdate(deletions=deletions,
                                                      entities=entities).encode())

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
        self._message(T.STIFFNESS_ELLIPSOID, ns, fm.SceneUpdate(entities=[fm.SceneEntity(
            timestamp=_stamp(ns), frame_id=self.frame, id="stiffness", frame_locked=False,
            spheres=[sphere])]).encode())

    def polyline(self, ns: int, topic: str, points, color: tuple) -> None:
        """The line through `points` (n, 3) m on `topic` (T.REFERENCE_PATH or T.TRAIL; a later
        one replaces it), 4 px wide (vic.logs.protobuf.line_strip)."""
        self._message(topic, ns, protobuf.line_strip(
            protobuf.timestamp_field(ns), self.frame, topic, points, color, 4.0))

    def push(self, ns: int, time: float, link: str, force, torque, active: bool) -> None:
        self._message(T.PUSHES, ns, orjson.dumps({
            "time": time, "link": link, "active": active, "force": list(map(float, force)),
            "torque": list(map(float, torque))}))

    def arm_clearance(self, ns: int, time: float, names: list, distance, part: list,
                      active) -> None:
        self._message(T.ARM_CLEARANCE, ns, orjson.dumps({
            "time": time, "obstacles": names, "distance": [float(d) for d in distance],
            "part": part, "active": [bool(a) for a in active]}))

    def contacts(self, ns: int, time: float, names: list, force) -> None:
        self._message(T.CONTACTS, ns, orjson.dumps({
            "time": time, "obstacles": names, "force": [float(f) for f in force]}))

    def metadata(self, metadata: dict) -> None:
        """A `vic` metadata record (strings, or JSON for anything else); a later one adds to
        and overrides an earlier one (vic.logs.reader)."""
        self._file.metadata(T.METADATA, {k: v if isinstance(v, str) else json.dumps(v)
                                         for k, v in metadata.items()})

    @property
    def failure(self) -> OSError | None:
        return self._file.error

    def close(self, metadata: dict) -> None:
        """Record the metadata (strings, or JSON for anything else) and finish the file. After
        a failed write only the file is closed: what it holds stays recoverable."""
        with contextlib.suppress(OSError):  # kept in `failure`
            if self.failure is None:
                self.metadata(metadata)
        with contextlib.suppress(OSError):
            self._file.close()
