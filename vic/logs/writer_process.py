"""The log's writer process: it encodes every chunk of rows it is handed into the MCAP file
(vic.logs.writer), adds it to the run summary's tally if it was given one, and acknowledges
it (vic.logs.recorder is the runner's side).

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
from dataclasses import asdict
from pathlib import Path

import numpy as np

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
    except OSError as exc:  # the first writes failed
        error = writer.failure if writer is not None and writer.failure else exc
        failure = f"{path}: writing the log failed: {_cause(error)}"
    push_state = [False] * len(init["pushes"])
    metadata, steps, tally, summary = dict(init["metadata"]), 0, init.get("tally"), None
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
            if tally is not None and not failure:
                try:
                    summary = tally.summary(Path(path), metadata["stop_reason"], message[2])
                    metadata["summary"] = asdict(summary)
                except Exception as exc:  # a bug: the file is finished all the same
                    failure = f"{path}: the run's summary failed: {exc!r}"
            break
        _, start, slot, n = message
        if not failure:
            try:
                encode(writer, init, start, ring[slot, :n], push_state, behind=conn.poll())
            except Exception as exc:  # a bug: the steps before it still make a finished log
                failure = f"{path}: encoding step {start} and on failed: {exc!r}"
            if writer.failure is not None:
                failure = f"{path}: writing the log failed: {_cause(writer.failure)}"
            elif not failure:
                steps += n
        if tally is not None:  # every chunk handed over, whatever became of the file
            try:
                tally.add(start, ring[slot, :n])
            except Exception as exc:  # a bug: the summary would be wrong, so there is none
                failure = failure or f"{path}: the summary's tally of step {start} failed: {exc!r}"
                tally = None
        _reply(conn, ("failed", failure) if failure else "encoded")
    metadata["complete_steps"] = str(steps)
    if writer is not None:
        writer.close(metadata)
        if writer.failure is not None:
            failure = f"{path}: writing the log failed: {_cause(writer.failure)}; {_held(init)}"
    _reply(conn, ("closed", failure, summary))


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


def encode(writer, init: dict, start: int, rows: np.ndarray, push_state: list,
           behind: bool = False) -> None:
    """Encode rows (n, width) of steps start .. start + n - 1: one chunk of the file.
    `behind`: the next chunk is waiting already, so the chunk is compressed and written in
    the file's thread while the next is encoded. Not otherwise: a loop busy on the other
    core (PyBullet's) would lose that core's share to the thread."""
    n = len(rows)
    sl = layout(len(init["joint_names"]))
    steps = np.arange(start, start + n)
    ns_array = steps * init["step_ns"]
    ns, times = ns_array.tolist(), (steps * init["step"]).tolist()
    joints, ee_poses, references = writer.encode(
        rows[:, sl["q"]], rows[:, sl["dq"]], rows[:, sl["applied"]],
        rows[:, sl.span("ee_pos", "ee_quat")], rows[:, sl.span("ref_pos", "ref_quat")])
    controller = writer.encode_controller(init["mode"], _controller_columns(rows, sl, times))
    writer.steps(ns_array, joints, ee_poses, references, controller)
    _stiffness(writer, start, rows, sl, ns, times)
    # /tf as robot_state_publisher makes it: the URDF's forward kinematics of the logged q
    tf_rows = _every(start, n, T.TF_EVERY)
    if tf_rows:
        writer.frames(ns_array[tf_rows], init["links"], _link_frames(init, rows[tf_rows, sl["q"]]))
    for i, points in _trail(init, start, rows, sl).items():
        writer.polyline(ns[i], T.TRAIL, points, TRAIL_COLOR)
    _ellipsoids(writer, init, start, rows, sl, ns)
    if init["obstacles"]:
        _obstacle_topics(writer, init, start, rows, sl, ns, times)
    _push_topics(writer, init, ns, times, push_state)
    writer.end_chunk(background=behind)


def _every(start: int, n: int, period: int) -> list[int]:
    """The rows of steps start .. start + n - 1 whose step is a multiple of `period`."""
    return list(range((-start) % period, n, period))


def _stiffness(writer, start, rows, sl, ns, times) -> None:
    """/stiffness of a chunk's rows (the K_P blocks and their column norms)."""
    k_rows = _every(start, len(rows), T.STIFFNESS_EVERY)
    if k_rows:
        blocks = [rows[k_rows, sl[b]] for b in ("stiffness_pos", "stiffness_ori")]
        norms = [np.linalg.norm(b.reshape(-1, 3, 3), axis=1).tolist() for b in blocks]
        for k, i in enumerate(k_rows):
            writer.stiffness(ns[i], times[i], blocks[0][k].tolist(), blocks[1][k].tolist(),
                             norms[0][k], norms[1][k])


def _ellipsoids(writer, init, start, rows, sl, ns) -> None:
    """/stiffness/ellipsoid of a chunk's rows."""
    e_rows = _every(start, len(rows), T.ELLIPSOID_EVERY)
    if e_rows:
        shapes = stiffness_ellipsoids(rows[e_rows, sl["stiffness_pos"]].reshape(-1, 3, 3),
                                      init["ellipsoid_scale"])
        for i, quat, size in zip(e_rows, *shapes):
            writer.ellipsoid(ns[i], rows[i, sl["ee_pos"]], quat, size)


def _push_topics(writer, init, ns, times, push_state) -> None:
    """/pushes: a message where a push starts or ends (push_state: each push's on or off at
    the chunk's start, updated)."""
    for j, p in enumerate(init["pushes"]):
        for i, t in enumerate(times):
            now = p["start"] <= t < p["start"] + p["duration"]
            if now != push_state[j]:
                writer.push(ns[i], t, p["link"], p["force"], p["torque"], now)
                push_state[j] = now


def _controller_columns(rows: np.ndarray, sl, times: list) -> dict:
    """/controller's columns from the rows (writer.encode_controller)."""
    columns = {"time": times}
    for name, kind, part in T.controller_columns(sl.n_joints):
        if kind == "doubles":
            columns[name] = rows[:, part]
        else:
            columns[name] = rows[:, part.start] != 0 if kind == "bool" else rows[:, part.start]
    return columns


def _obstacle_topics(writer, init, start, rows, sl, ns, times) -> None:
    """/arm_clearance, /contacts and /obstacles of a chunk's rows."""
    names = init["obstacles"]
    centres, active, _ = init["script"](start, start + len(rows))
    obstacle_names = [name for name, _ in names]
    k = len(names)
    # the whole arm's clearance, for the rows that log it, at once
    c_rows = _every(start, len(rows), T.CLEARANCE_EVERY)
    if init.get("clearance") is not None and c_rows:
        distance, part = init["clearance"].measure(rows[c_rows, sl["q"]], centres[c_rows, :k])
        for j, i in enumerate(c_rows):
            writer.arm_clearance(ns[i], times[i], obstacle_names, distance[j],
                                 [init["clearance"].names[p] for p in part[j]], active[i, :k])
    # /contacts: the steps with a contact force, and the one after each (its end)
    contact = slice(sl["contact"].start, sl["contact"].start + k)
    touching = np.any(rows[:, contact] > 0, axis=1)
    touching_before = np.concatenate([[init.get("touching", False)], touching[:-1]])
    init["touching"] = bool(touching[-1])  # for the next chunk
    for i in np.flatnonzero(touching | touching_before).tolist():
        writer.contacts(ns[i], times[i], obstacle_names, rows[i, contact])
    for i in _every(start, len(rows), T.OBSTACLES_EVERY):
        writer.obstacles(ns[i], [(name, centres[i, j], radius, bool(active[i, j]))
                                 for j, (name, radius) in enumerate(names)])


def _trail(init: dict, start: int, rows: np.ndarray, sl) -> dict:
    """Row index -> the TCP's trail to that row (m, (<= TRAIL_POINTS, 3)): the positions
    every TRAIL_STEP steps, one every TRAIL_EVERY steps. The points so far wait in `init`."""
    points = init.setdefault("trail", collections.deque(maxlen=T.TRAIL_POINTS))
    trails = {}
    for i in range((-start) % T.TRAIL_STEP, len(rows), T.TRAIL_STEP):
        points.append(rows[i, sl["ee_pos"]].copy())  # a copy: the ring slot is reused
        if (start + i) % T.TRAIL_EVERY == 0 and len(points) > 1:
            trails[i] = np.array(points)
    return trails


def _link_frames(init: dict, q: np.ndarray) -> np.ndarray:
    """Per row of q (n, N): the links' frames (n, L, 7: position, quaternion), in one call of
    the model's link_frames (given serialized: the runner need not import CasADi) mapped over
    n rows, through CasADi's buffers (with a DM result, 50 rows took 290 us against 62,
    timed by hand). The map and its buffers are built once per n."""
    if "frames_function" not in init:
        import casadi

        init["frames_function"] = casadi.Function.deserialize(init["link_frames"])
        init["frames_maps"] = {}
    n, links = len(q), len(init["links"])
    maps = init["frames_maps"]
    if n not in maps:
        buffer, call = init["frames_function"].map(n).buffer()
        arg, res = np.empty((n, q.shape[1])), np.empty((n, links, 7))
        buffer.set_arg(0, memoryview(arg))  # column-major (N, n): row-major (n, N)
        buffer.set_res(0, memoryview(res))  # column-major (7, n L): row-major (n, L, 7)
        maps[n] = (buffer, call, arg, res)
    _, call, arg, res = maps[n]
    arg[:] = q
    call()
    return res.copy()
