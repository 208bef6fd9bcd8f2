"""The log's writer process: it encodes every chunk of rows it is handed into the MCAP file
(vic.logs.writer), and acknowledges it (vic.logs.recorder is the runner's side).

It never outlives the runner. It ignores the signals that stop a run (they are the runner's
to handle), does not hold the caller's stdin, stdout or stderr, and notices the runner's
death by EOF on the pipe that only the runner holds open (and, on Linux, by
PR_SET_PDEATHSIG). It then finishes the file with every chunk that was handed over, the
metadata saying that the runner died and how many steps are complete, and exits: a killed
run loses at most the steps of its last, partial chunk (CHUNK - 1). A failed write (disk
full, I/O error, file size limit) stops it at once, and its last reply names the file, the
cause and how much of the run the file holds (`vic-run recover` finishes it).
"""

from __future__ import annotations

import collections
import ctypes
import os
import signal
import sys

import numpy as np
import orjson

from vic.cosim.row import layout
from vic.logs import topics as T
from vic.logs.ellipsoid import stiffness_ellipsoids

PR_SET_PDEATHSIG = 1  # linux/prctl.h
REFERENCE_COLOR, TRAIL_COLOR = (0.1, 0.75, 0.3), (1.0, 0.55, 0.0)  # green, orange
RUNNER_DIED = "the runner died: its log writer finished the log with the steps handed over"


def serve(conn, runner_end, init: dict, ring: np.ndarray) -> None:
    """Writer process: encode every chunk it is handed into the MCAP file."""
    runner_end.close()  # inherited by the fork; the runner's alone, so its death gives EOF
    _detach()
    from vic.logs.writer import LogWriter

    path, runner = init["path"], os.getppid()
    writer, failure = None, ""
    try:
        writer = LogWriter(path, init["joint_names"], init["base_link"])
        writer.robot_description(init["urdf"])
        if init.get("reference_path") is not None:
            writer.polyline(0, T.REFERENCE_PATH, init["reference_path"], REFERENCE_COLOR)
        # at the start too: a log cut short by a crash still says what ran
        writer.metadata(dict(init["metadata"], stop_reason=T.UNFINISHED))
    except (OSError, RuntimeError) as exc:  # the SDK reports a failed first write as either
        error = writer.failure if writer is not None and writer.failure else exc
        failure = f"{path}: writing the log failed: {_cause(error)}"
    push_state = [False] * len(init["pushes"])
    metadata, steps = dict(init["metadata"]), 0
    while True:
        if not conn.poll(0.5):
            if os.getppid() != runner:  # the runner is gone and nothing more is coming
                metadata["stop_reason"] = RUNNER_DIED
                break
            continue
        try:
            message = conn.recv()
        except (EOFError, OSError):  # the runner died
            metadata["stop_reason"] = RUNNER_DIED
            break
        if message[0] == "close":
            metadata.update(message[1])
            break
        _, start, slot, n = message
        if not failure:
            try:
                encode(writer, init, start, ring[slot, :n], push_state)
            except Exception as exc:  # a bug: the steps before it still make a finished log
                failure = f"{path}: encoding step {start} and on failed: {exc!r}"
            if writer.failure is not None:
                failure = f"{path}: writing the log failed: {_cause(writer.failure)}"
            elif not failure:
                steps += n
        _reply(conn, ("failed", failure) if failure else "encoded")
    metadata["complete_steps"] = str(steps)
    if writer is not None:
        writer.close(metadata)
        if writer.failure is not None:
            failure = f"{path}: writing the log failed: {_cause(writer.failure)}; {_held(init)}"
    _reply(conn, ("closed", failure))


def _detach() -> None:
    """The writer process: ignore the signals that stop a run (the runner's to handle: it
    finishes the log), learn of the runner's death from the kernel, and hold none of the
    caller's terminal or pipes."""
    for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(s, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        signal.signal(signal.SIGUSR1, lambda *_: None)  # wakes the writer's poll
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGUSR1)
    with open(os.devnull, "r+b") as null:
        for fd in (0, 1, 2):
            os.dup2(null.fileno(), fd)


def _cause(error: Exception) -> str:
    return (getattr(error, "strerror", None) or str(error)).lower()


def _held(init: dict) -> str:
    """How much of the run a file whose write failed holds, and how to finish it."""
    from vic.logs.recover import salvage

    path = init["path"]
    try:
        steps = salvage(path).count(T.JOINT_STATES)
    except Exception:  # noqa: BLE001 - a file with nothing readable holds nothing
        steps = 0
    return (f"the file holds {steps * init['step']:.3f} s of the run ({steps} steps): "
            f"`vic-run recover {path} -o FIXED.mcap` finishes it")


def _reply(conn, message) -> None:
    try:
        conn.send(message)
    except OSError:
        pass  # the runner is gone: the file is finished all the same


def _json_columns(n_joints: int) -> tuple[list, list]:
    """The row's columns that /controller and /stiffness carry, and per field its name and
    where it sits among those columns (an int for a scalar, a slice for an array)."""
    sl = layout(n_joints)
    fields = [("tau", sl["applied"]), *((name, sl[name]) for name in T.controller_fields()),
              ("saturated", sl["saturated"]), ("paused", sl["paused"]),
              ("stiffness_pos", sl["stiffness_pos"]), ("stiffness_ori", sl["stiffness_ori"])]
    columns, places = [], []
    for name, part in fields:
        first = len(columns)
        columns += range(part.start, part.stop)
        width = part.stop - part.start
        places.append((name, slice(first, first + width) if width > 1 or name == "tau"
                       else first))
    return columns, places


def encode(writer, init: dict, start: int, rows: np.ndarray, push_state: list) -> None:
    """Encode rows (n, width) of steps start .. start + n - 1."""
    step_ns, step, mode = init["step_ns"], init["step"], init["mode"]
    names, links = init["obstacles"], init["links"]
    if names:
        centres, active, _ = init["script"](start, start + len(rows))
    sl = layout(len(init["joint_names"]))
    q = sl["q"]
    # /tf as robot_state_publisher makes it: the URDF's forward kinematics of the logged q
    tf_rows = [i for i in range(len(rows)) if (start + i) % T.TF_EVERY == 0]
    frames = writer.encode_frames(links, _link_frames(init, rows[tf_rows, q])) if tf_rows else []
    frames = dict(zip(tf_rows, frames))
    # the stiffness's column norms, for the rows that log it, at once
    k_rows = [i for i in range(len(rows)) if (start + i) % T.STIFFNESS_EVERY == 0]
    norms = {i: (a, b) for i, a, b in zip(k_rows, *(
        np.linalg.norm(rows[k_rows, sl[block]].reshape(-1, 3, 3), axis=1).tolist()
        for block in ("stiffness_pos", "stiffness_ori")))}
    # the stiffness ellipsoids, for the rows that log them, at once
    e_rows = [i for i in range(len(rows)) if (start + i) % T.ELLIPSOID_EVERY == 0]
    ellipsoids = dict(zip(e_rows, zip(*stiffness_ellipsoids(
        rows[e_rows, sl["stiffness_pos"]].reshape(-1, 3, 3), init["ellipsoid_scale"])))) \
        if e_rows else {}
    joints, ee_poses, references = writer.encode(
        rows[:, q], rows[:, sl["dq"]], rows[:, sl["applied"]],
        rows[:, sl.span("ee_pos", "ee_quat")], rows[:, sl.span("ref_pos", "ref_quat")])
    columns, places = _json_columns(len(init["joint_names"]))
    # the whole arm's clearance, for the rows that log it, at once
    c_rows = [i for i in range(len(rows))
              if init.get("clearance") is not None and (start + i) % T.CLEARANCE_EVERY == 0]
    clearance = {}
    if c_rows:
        distance, part = init["clearance"].measure(rows[c_rows, q], centres[c_rows, :len(names)])
        clearance = {i: (distance[j], part[j]) for j, i in enumerate(c_rows)}
    obstacle_names = [name for name, _ in names]
    # /contacts: the steps with a contact force, and the one after each (its end)
    contact = slice(sl["contact"].start, sl["contact"].start + len(names))
    touching = np.any(rows[:, contact] > 0, axis=1)
    touching_before = np.concatenate([[init.get("touching", False)], touching[:-1]])
    init["touching"] = bool(touching[-1])  # for the next chunk
    trails = _trail(init, start, rows, sl)
    table = rows[:, columns]
    controller = _controller_messages(table, places, start, step, mode)
    _, k_pos = places[-2]
    _, k_ori = places[-1]
    for i in range(len(rows)):
        k = start + i
        ns, t = k * step_ns, k * step
        writer.step(ns, joints[i], ee_poses[i], references[i], controller[i])
        if i in norms:
            row = table[i].tolist()
            writer.stiffness(ns, t, row[k_pos], row[k_ori], *norms[i])
        if i in frames:
            writer.frames(ns, frames[i])
        if i in trails:
            writer.polyline(ns, T.TRAIL, trails[i], TRAIL_COLOR)
        if i in ellipsoids:
            writer.ellipsoid(ns, rows[i, sl["ee_pos"]], *ellipsoids[i])
        if i in clearance:
            distance, part = clearance[i]
            writer.arm_clearance(ns, t, obstacle_names, distance,
                                 [init["clearance"].names[p] for p in part], active[i, :len(names)])
        if names and (touching[i] or touching_before[i]):
            writer.contacts(ns, t, obstacle_names, rows[i, contact])
        if names and k % T.OBSTACLES_EVERY == 0:
            writer.obstacles(ns, [(name, centres[i, j], radius, bool(active[i, j]))
                                  for j, (name, radius) in enumerate(names)])
        for j, p in enumerate(init["pushes"]):
            now = p["start"] <= t < p["start"] + p["duration"]
            if now != push_state[j]:
                writer.push(ns, t, p["link"], p["force"], p["torque"], now)
                push_state[j] = now


def _controller_messages(table: np.ndarray, places: list, start: int, step: float,
                         mode: int) -> list[bytes]:
    """The /controller JSON of each row of `table` (the rows' columns `_json_columns` names),
    built a field at a time: each column becomes plain floats once (far cheaper than numpy
    scalars), each message a dict zipped from them."""
    *fields, (_, saturated), (_, paused), _, _ = places
    keys = ("time", "mode", *(name for name, _ in fields), "saturated", "paused")
    columns = [(np.arange(start, start + len(table)) * step).tolist(), [mode] * len(table),
               *(table[:, at].tolist() for _, at in fields),
               (table[:, saturated] != 0).tolist(), (table[:, paused] != 0).tolist()]
    dumps = orjson.dumps
    return [dumps(dict(zip(keys, values))) for values in zip(*columns)]


def _trail(init: dict, start: int, rows: np.ndarray, sl) -> dict:
    """Row index -> the TCP's trail to that row (m, (<= TRAIL_POINTS, 3)): the positions
    every TRAIL_STEP steps, one every TRAIL_EVERY steps. The points so far wait in `init`."""
    points = init.setdefault("trail", collections.deque(maxlen=T.TRAIL_POINTS))
    trails = {}
    for i in range((-start) % T.TRAIL_STEP, len(rows), T.TRAIL_STEP):
        points.append(rows[i, sl["ee_pos"]])
        if (start + i) % T.TRAIL_EVERY == 0 and len(points) > 1:
            trails[i] = np.array(points)
    return trails


def _link_frames(init: dict, q: np.ndarray) -> np.ndarray:
    """Per row of q (n, N): the links' frames (n, L, 7: position, quaternion), in one call of the model's
    link_frames (given serialized: the runner need not import CasADi)."""
    if "frames_function" not in init:
        import casadi

        init["frames_function"] = casadi.Function.deserialize(init["link_frames"])
    n, links = len(q), len(init["links"])
    frames = np.array(init["frames_function"].map(n)(q.T))  # (7, n L)
    return frames.T.reshape(n, links, 7)
