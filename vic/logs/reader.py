"""Read a run's MCAP log back into arrays (topics in docs/log.md)."""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import orjson
from mcap.decoder import DecoderFactory
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory

from vic.controller.contract import N_JOINTS
from vic.errors import InputError
from vic.logs import topics as T
from vic.logs.recover import state


class LogError(InputError):
    """A file that is not a readable vic log."""


class _Json(DecoderFactory):
    def decoder_for(self, message_encoding, schema):
        return orjson.loads if message_encoding == "json" else None


@dataclass
class Run:
    path: Path
    metadata: dict
    counts: dict  # topic -> number of messages
    times: dict  # topic -> (n,) log times, s
    q: np.ndarray = field(repr=False, default=None)  # (n, N), N the robot's joints
    dq: np.ndarray = field(repr=False, default=None)
    tau: np.ndarray = field(repr=False, default=None)
    ee_pos: np.ndarray = field(repr=False, default=None)  # (n, 3)
    ee_quat: np.ndarray = field(repr=False, default=None)  # (n, 4) w, x, y, z
    ref_pos: np.ndarray = field(repr=False, default=None)
    ref_quat: np.ndarray = field(repr=False, default=None)
    controller: dict = field(repr=False, default_factory=dict)  # key -> (n, ...) array
    stiffness: dict = field(repr=False, default_factory=dict)
    obstacles: list = field(repr=False, default_factory=list)  # [(t, {id: (centre, radius)})]
    pushes: list = field(repr=False, default_factory=list)  # the /pushes messages
    # /arm_clearance: time (m,), obstacles (names), distance (m, k) m, part [[name]], active
    arm_clearance: dict = field(repr=False, default_factory=dict)
    contacts: dict = field(repr=False, default_factory=dict)  # /contacts: time, obstacles, force
    frames: dict = field(repr=False, default_factory=dict)  # link -> (k, 7) position, w,x,y,z
    # /stiffness/ellipsoid: centre (k, 3) m, orientation (k, 4) w, x, y, z, diameters (k, 3) m
    ellipsoids: dict = field(repr=False, default_factory=dict)
    urdf: str = ""

    @property
    def t(self) -> np.ndarray:
        return self.times.get(T.JOINT_STATES, np.zeros(0))


def _pose(msg):
    p, o = msg.pose.position, msg.pose.orientation
    return [p.x, p.y, p.z], [o.w, o.x, o.y, o.z]


def _repeated(field) -> bool:
    try:
        return field.is_repeated  # protobuf's newer versions; older ones have only the label
    except AttributeError:
        return field.label == field.LABEL_REPEATED


def _as_dicts(messages: list) -> list[dict]:
    """Messages as JSON gives them: a protobuf message's fields by name, a repeated one as a
    list (vic.Controller; /controller was JSON before 2026-12-17, and such logs read the
    same)."""
    if not messages or isinstance(messages[0], dict):
        return messages
    fields = [(f.name, _repeated(f)) for f in messages[0].DESCRIPTOR.fields]
    return [{name: list(getattr(m, name)) if repeated else getattr(m, name)
             for name, repeated in fields} for m in messages]


def read(path: str | Path) -> Run:
    """Read a vic log; LogError if the file is missing, unfinished, not MCAP, or not a vic
    log."""
    path = Path(path)
    raw: dict[str, list] = {}
    times: dict[str, list] = {}
    try:
        if state(path) == "unfinished":
            raise LogError(f"{path}: an unfinished log (its run was killed, or a write "
                           f"failed): `vic-run recover {path} -o FIXED.mcap` finishes it")
        with path.open("rb") as f:
            reader = make_reader(f, decoder_factories=[ProtobufDecoderFactory(), _Json()])
            metadata = {}
            for record in reader.iter_metadata():  # the last record has the last word
                if record.name == T.METADATA:
                    metadata.update(record.metadata)
            for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
                raw.setdefault(channel.topic, []).append(decoded)
                times.setdefault(channel.topic, []).append(message.log_time * 1e-9)
    except (OSError, McapError, ValueError, EOFError, struct.error, KeyError) as exc:
        raise LogError(f"{path}: cannot read the log: {exc}") from None
    if not metadata:
        raise LogError(f"{path}: no '{T.METADATA}' metadata: not a vic log (or it was cut short)")
    for key in ("summary",):
        if key in metadata:
            metadata[key] = json.loads(metadata[key])
    run = Run(path, metadata, {k: len(v) for k, v in raw.items()},
              {k: np.array(v) for k, v in times.items()})
    js = raw.get(T.JOINT_STATES, [])
    n = len(js[0].joints) if js else N_JOINTS  # the robot's joints
    run.q = np.array([[j.position for j in m.joints] for m in js]).reshape(-1, n)
    run.dq = np.array([[j.velocity for j in m.joints] for m in js]).reshape(-1, n)
    run.tau = np.array([[j.effort for j in m.joints] for m in js]).reshape(-1, n)
    for topic, pos, quat in ((T.EE_POSE, "ee_pos", "ee_quat"),
                             (T.EE_REFERENCE, "ref_pos", "ref_quat")):
        poses = [_pose(m) for m in raw.get(topic, [])]
        setattr(run, pos, np.array([p for p, _ in poses]).reshape(-1, 3))
        setattr(run, quat, np.array([o for _, o in poses]).reshape(-1, 4))
    for topic, target in ((T.CONTROLLER, run.controller), (T.STIFFNESS, run.stiffness)):
        messages = _as_dicts(raw.get(topic, []))
        for key in (messages[0] if messages else {}):
            target[key] = np.array([m[key] for m in messages])
    for t, update in zip(times.get(T.OBSTACLES, []), raw.get(T.OBSTACLES, [])):
        run.obstacles.append((t, {e.id: (np.array([s.pose.position.x, s.pose.position.y,
                                                   s.pose.position.z]), s.size.x / 2)
                                  for e in update.entities for s in e.spheres}))
    spheres = [update.entities[0].spheres[0] for update in raw.get(T.STIFFNESS_ELLIPSOID, [])]
    run.ellipsoids = {
        "time": np.array(times.get(T.STIFFNESS_ELLIPSOID, []), float),
        "centre": np.array([[s.pose.position.x, s.pose.position.y, s.pose.position.z]
                            for s in spheres]).reshape(-1, 3),
        "orientation": np.array([[s.pose.orientation.w, s.pose.orientation.x,
                                  s.pose.orientation.y, s.pose.orientation.z]
                                 for s in spheres]).reshape(-1, 4),
        "size": np.array([[s.size.x, s.size.y, s.size.z] for s in spheres]).reshape(-1, 3)}
    run.pushes = raw.get(T.PUSHES, [])
    contacts = raw.get(T.CONTACTS, [])
    run.contacts = {"time": np.array(times.get(T.CONTACTS, []), float),
                    "obstacles": contacts[0]["obstacles"] if contacts else [],
                    "force": np.array([m["force"] for m in contacts], float)}
    clearance = raw.get(T.ARM_CLEARANCE, [])
    run.arm_clearance = {
        "time": np.array(times.get(T.ARM_CLEARANCE, []), float),
        "obstacles": clearance[0]["obstacles"] if clearance else [],
        "distance": np.array([m["distance"] for m in clearance], float),
        "part": [m["part"] for m in clearance],
        "active": np.array([m["active"] for m in clearance], bool)}
    for message in raw.get(T.TF, []):
        for tf in message.transforms:
            p, r = tf.translation, tf.rotation
            run.frames.setdefault(tf.child_frame_id, []).append([p.x, p.y, p.z, r.w, r.x, r.y, r.z])
    run.frames = {name: np.array(rows) for name, rows in run.frames.items()}
    descriptions = raw.get(T.ROBOT_DESCRIPTION, [])
    run.urdf = descriptions[0]["data"] if descriptions else ""
    return run


def payloads(path: str | Path) -> list[tuple[str, int, bytes]]:
    """(topic, log time ns, raw bytes) of every message, in file order."""
    with Path(path).open("rb") as f:
        reader = make_reader(f)
        return [(channel.topic, message.log_time, message.data)
                for _, channel, message in reader.iter_messages(log_time_order=False)]
