"""The numeric signals of a run's log, named `topic.field` (docs/compare.md).

Signals come in groups that share a topic's time stamps, so they compare as one array.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vic.logs import topics as T
from vic.logs.reader import Run


@dataclass
class Group:
    topic: str
    t: np.ndarray  # (n,) s
    names: list[str]  # k signal names
    values: np.ndarray  # (n, k)


def _indexed(prefix: str, values: np.ndarray) -> tuple[list[str], np.ndarray]:
    values = np.asarray(values, float)
    if values.ndim == 1:
        return [prefix], values[:, None]
    return [f"{prefix}[{i}]" for i in range(values.shape[1])], values


def _group(topic: str, t, parts: list[tuple[str, np.ndarray]]) -> Group:
    names, columns = [], []
    for name, values in parts:
        n, v = _indexed(f"{topic}.{name}", values)
        names += n
        columns.append(v)
    return Group(topic, np.asarray(t, float), names, np.hstack(columns))


def groups(run: Run) -> list[Group]:
    """Every numeric signal of the run, grouped by topic (and by obstacle and frame)."""
    out = []
    if T.JOINT_STATES in run.times:
        out.append(_group(T.JOINT_STATES, run.times[T.JOINT_STATES], [
            ("position", run.q), ("velocity", run.dq), ("effort", run.tau)]))
    for topic, pos, quat in ((T.EE_POSE, run.ee_pos, run.ee_quat),
                             (T.EE_REFERENCE, run.ref_pos, run.ref_quat)):
        if topic in run.times:
            out.append(_group(topic, run.times[topic], [
                *((f"position.{a}", pos[:, i]) for i, a in enumerate("xyz")),
                *((f"orientation.{a}", quat[:, i]) for i, a in enumerate("wxyz"))]))
    for topic, fields in ((T.CONTROLLER, run.controller), (T.STIFFNESS, run.stiffness)):
        if topic in run.times and fields:
            out.append(_group(topic, run.times[topic], [
                (key, np.asarray(v, float)) for key, v in fields.items() if key != "time"]))
    if T.TF in run.times:
        for frame, values in run.frames.items():
            out.append(_group(f"{T.TF}.{frame}", run.times[T.TF], [
                *((f"translation.{a}", values[:, i]) for i, a in enumerate("xyz")),
                *((f"rotation.{a}", values[:, 3 + i]) for i, a in enumerate("wxyz"))]))
    if T.OBSTACLES in run.times:
        names = sorted({name for _, entities in run.obstacles for name in entities})
        t = run.times[T.OBSTACLES]
        for name in names:  # an inactive obstacle reads as NaN-free zeros with active = 0
            rows = [(*entities[name][0], entities[name][1], 1.0) if name in entities
                    else (0.0, 0.0, 0.0, 0.0, 0.0) for _, entities in run.obstacles]
            rows = np.array(rows)
            out.append(_group(f"{T.OBSTACLES}.{name}", t, [
                *((f"centre.{a}", rows[:, i]) for i, a in enumerate("xyz")),
                ("radius", rows[:, 3]), ("active", rows[:, 4])]))
    if T.ARM_CLEARANCE in run.times:  # per obstacle, the whole arm's clearance
        clearance = run.arm_clearance
        out.append(_group(T.ARM_CLEARANCE, clearance["time"], [
            (f"distance.{name}", clearance["distance"][:, k])
            for k, name in enumerate(clearance["obstacles"])]))
    if T.CONTACTS in run.times:
        contacts = run.contacts
        out.append(_group(T.CONTACTS, contacts["time"], [
            (f"force.{name}", contacts["force"][:, k])
            for k, name in enumerate(contacts["obstacles"])]))
    if T.PUSHES in run.times:
        pushes = run.pushes
        out.append(_group(T.PUSHES, run.times[T.PUSHES], [
            ("active", np.array([float(p["active"]) for p in pushes])),
            ("force", np.array([p["force"] for p in pushes])),
            ("torque", np.array([p["torque"] for p in pushes]))]))
    return out
