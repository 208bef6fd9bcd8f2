"""Write a run's MCAP log with the Foxglove SDK (Foxglove's own schemas where one exists)."""

from __future__ import annotations

import json
from pathlib import Path

import foxglove
import numpy as np
import orjson
from foxglove import messages as fm
from foxglove.channels import (FrameTransformsChannel, JointStatesChannel, PoseInFrameChannel,
                               SceneUpdateChannel)

import plant
from vic.logs import topics as T


def _stamp(ns: int) -> fm.Timestamp:
    return fm.Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)


def _pose(ns: int, pos, quat) -> fm.PoseInFrame:
    return fm.PoseInFrame(timestamp=_stamp(ns), frame_id=T.FRAME, pose=fm.Pose(
        position=fm.Vector3(x=float(pos[0]), y=float(pos[1]), z=float(pos[2])),
        orientation=fm.Quaternion(w=float(quat[0]), x=float(quat[1]), y=float(quat[2]),
                                  z=float(quat[3]))))


class LogWriter:
    """One MCAP file. Call the topic methods with integer log times in ns, then close()."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._context = foxglove.Context()
        self._mcap = foxglove.open_mcap(self.path, allow_overwrite=True, context=self._context)
        ctx = self._context
        self._joints = JointStatesChannel(T.JOINT_STATES, context=ctx)
        self._ee = PoseInFrameChannel(T.EE_POSE, context=ctx)
        self._ref = PoseInFrameChannel(T.EE_REFERENCE, context=ctx)
        self._tf = FrameTransformsChannel(T.TF, context=ctx)
        self._obstacles = SceneUpdateChannel(T.OBSTACLES, context=ctx)
        self._json = {topic: foxglove.Channel(topic, schema=schema, message_encoding="json",
                                              context=ctx)
                      for topic, schema in ((T.CONTROLLER, T.CONTROLLER_SCHEMA),
                                            (T.STIFFNESS, T.STIFFNESS_SCHEMA),
                                            (T.PUSHES, T.PUSH_SCHEMA),
                                            (T.ROBOT_DESCRIPTION, T.ROBOT_DESCRIPTION_SCHEMA))}
        self._names = list(plant.JOINT_NAMES)

    def robot_description(self, urdf: str) -> None:
        self._json[T.ROBOT_DESCRIPTION].log({"data": urdf}, log_time=0)
        self._mcap.attach(log_time=0, create_time=0, name="wam7.urdf",
                          media_type="application/xml", data=urdf.encode())

    def step(self, ns: int, q, dq, tau, ee_pos, ee_quat, ref_pos, ref_quat, controller: dict):
        """The every-step topics."""
        self._joints.log(fm.JointStates(timestamp=_stamp(ns), joints=[
            fm.JointState(name=n, position=float(a), velocity=float(b), effort=float(c))
            for n, a, b, c in zip(self._names, q, dq, tau)]), log_time=ns)
        self._ee.log(_pose(ns, ee_pos, ee_quat), log_time=ns)
        self._ref.log(_pose(ns, ref_pos, ref_quat), log_time=ns)
        self._json[T.CONTROLLER].log(orjson.dumps(controller), log_time=ns)

    def stiffness(self, ns: int, time: float, k_pos, k_ori) -> None:
        k_pos, k_ori = np.asarray(k_pos).reshape(3, 3), np.asarray(k_ori).reshape(3, 3)
        self._json[T.STIFFNESS].log({
            "time": time, "position": k_pos.ravel().tolist(), "orientation": k_ori.ravel().tolist(),
            "position_column_norms": np.linalg.norm(k_pos, axis=0).tolist(),
            "orientation_column_norms": np.linalg.norm(k_ori, axis=0).tolist()}, log_time=ns)

    def frames(self, ns: int, frames: dict[str, tuple]) -> None:
        """Link frames: name -> (position (3,), quaternion (4,) w,x,y,z) in the base frame."""
        self._tf.log(fm.FrameTransforms(transforms=[
            fm.FrameTransform(timestamp=_stamp(ns), parent_frame_id=T.FRAME, child_frame_id=name,
                              translation=fm.Vector3(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                              rotation=fm.Quaternion(w=float(r[0]), x=float(r[1]), y=float(r[2]),
                                                     z=float(r[3])))
            for name, (p, r) in frames.items()]), log_time=ns)

    def obstacles(self, ns: int, spheres: list[tuple[str, np.ndarray, float, bool]]) -> None:
        """Obstacles as spheres (diameter = 2 radius); inactive ones as deletions."""
        entities, deletions = [], []
        for name, centre, radius, active in spheres:
            if active:
                entities.append(fm.SceneEntity(
                    timestamp=_stamp(ns), frame_id=T.FRAME, id=name, frame_locked=False,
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

    def push(self, ns: int, time: float, link: str, force, torque, active: bool) -> None:
        self._json[T.PUSHES].log({"time": time, "link": link, "active": active,
                                  "force": list(map(float, force)),
                                  "torque": list(map(float, torque))}, log_time=ns)

    def close(self, metadata: dict) -> None:
        """Record the metadata (strings, or JSON for anything else) and finish the file."""
        self._mcap.write_metadata(T.METADATA, {k: v if isinstance(v, str) else json.dumps(v)
                                              for k, v in metadata.items()})
        self._mcap.close()
