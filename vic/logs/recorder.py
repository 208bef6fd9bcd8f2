"""Record a run: the control loop fills numeric rows, a writer process turns them into MCAP.

The loop only copies each step's numbers into a row of a ring of chunks in memory shared
with a second process, forked before the FMU and PyBullet are loaded, which encodes them
on the other core. Handing over a chunk is a short message naming its slot, so the loop
never waits for the encoding unless the writer falls a whole ring (RING * CHUNK steps)
behind. Closing (also after Ctrl-C or an error) hands over what is left and the metadata,
and waits until the file is finished.
"""

from __future__ import annotations

import mmap
import multiprocessing
import signal
from pathlib import Path

import numpy as np

from vic.cosim.row import layout
from vic.errors import RunError
from vic.logs import topics as T

CHUNK = 500  # steps per hand-over to the writer process
RING = 8  # chunks the loop may be ahead of the writer


class LogWriteError(RunError):
    """The log could not be written; the message names the file and the cause."""


class Recorder:
    """Main-process side, a sink for vic.cosim.runner.simulate: `row()` is the row
    (vic.cosim.row) of the next step; fill it, then `commit()`. `init` carries what the writer
    needs besides the rows (vic/workflows/run.py), including `script(start, stop)`, the
    obstacles' centres and activity of those steps. `on_chunk(start, rows)` sees every
    chunk of rows as it is handed over."""

    def __init__(self, path: Path, init: dict, on_chunk=None):
        self.width = layout().width
        self._init = dict(init, path=str(path))
        # Anonymous shared memory: the forked writer sees the same pages, and nothing is
        # left behind to clean up, whatever way the run ends.
        self._memory = mmap.mmap(-1, RING * CHUNK * self.width * 8)
        self._ring = np.frombuffer(self._memory, float).reshape(RING, CHUNK, self.width)
        # fork: no re-import of the caller's __main__, and the child inherits the ring; the
        # runner creates the recorder before it loads the FMU or PyBullet, so the child
        # inherits no simulation state.
        ctx = multiprocessing.get_context("fork")
        self._conn, child = ctx.Pipe()
        self._process = ctx.Process(target=_serve, args=(child, self._init, self._ring),
                                    daemon=True)
        self._process.start()
        self._on_chunk = on_chunk
        self._chunks = self._acked = 0  # chunks handed over / encoded by the writer
        self._start = self._count = 0
        self._rows = self._ring[0]

    def row(self) -> np.ndarray:
        return self._rows[self._count]

    def commit(self) -> None:
        self._count += 1
        if self._count == CHUNK:
            self._hand_over()

    def flush(self) -> None:
        """Hand over the steps committed since the last full chunk (close() also does)."""
        try:
            self._hand_over()
        except LogWriteError:
            pass  # the writer died: close() says so

    def _hand_over(self) -> None:
        n = self._count
        if n:  # the counts move first: a chunk is never handed over twice
            message = ("chunk", self._start, self._chunks % RING, n)
            if self._on_chunk is not None:
                self._on_chunk(self._start, self._rows[:n])
            self._chunks += 1
            self._start, self._count = self._start + n, 0
            self._send(message)
        while self._chunks - self._acked >= RING:  # the next slot is still being encoded
            self._receive()
        self._rows = self._ring[self._chunks % RING]

    def _send(self, message) -> None:
        try:
            self._conn.send(message)
        except OSError:
            raise LogWriteError(f"the log writer for {self._init['path']} died") from None

    def _receive(self):
        try:
            message = self._conn.recv()
        except (OSError, EOFError):
            raise LogWriteError(f"the log writer for {self._init['path']} died") from None
        if message == "encoded":
            self._acked += 1
        return message

    def close(self, metadata: dict) -> None:
        """Hand over the rest and the metadata; wait for the writer to finish the file."""
        try:
            self._hand_over()
            self._send(("close", metadata))
            while (message := self._receive()) == "encoded":
                pass
            error = message[1]
        except LogWriteError:
            error = "the writer process died"
        self._process.join()
        if error:
            raise LogWriteError(f"writing {self._init['path']} failed: {error}")


def _serve(conn, init: dict, ring: np.ndarray) -> None:
    """Writer process: encode every chunk it is handed into the MCAP file."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the main process's to handle
    from vic.logs.writer import LogWriter

    error, metadata = "", {}
    writer = LogWriter(init["path"])
    writer.robot_description(init["urdf"])
    push_state = [False] * len(init["pushes"])
    while True:
        message = conn.recv()
        if message[0] == "close":
            metadata = message[1]
            break
        _, start, slot, n = message
        if not error:  # after a failure keep acknowledging, so the main process never blocks
            try:
                _encode(writer, init, start, ring[slot, :n], push_state)
            except Exception as exc:  # reported to the main process, which raises it
                error = repr(exc)
        conn.send("encoded")
    writer.close(metadata)
    conn.send(("closed", error))


def _encode(writer, init: dict, start: int, rows: np.ndarray, push_state: list) -> None:
    """Encode rows (n, width) of steps start .. start + n - 1."""
    step_ns, step, mode = init["step_ns"], init["step"], init["mode"]
    names, links = init["obstacles"], init["links"]
    if names:
        centres, active, _ = init["script"](start, start + len(rows))
    sl = layout()
    q, dq, applied = sl["q"], sl["dq"], sl["applied"]
    ee, ref = sl.span("ee_pos", "ee_quat"), sl.span("ref_pos", "ref_quat")  # 7 floats each
    saturated, paused = sl["saturated"].start, sl["paused"].start
    stiffness_pos, stiffness_ori = sl["stiffness_pos"], sl["stiffness_ori"]
    controller = [(name, sl[name] if count > 1 else sl[name].start)
                  for name, count in T.controller_fields()]
    # /tf as robot_state_publisher makes it: the URDF's forward kinematics of the logged q
    tf_rows = [i for i in range(len(rows)) if (start + i) % T.TF_EVERY == 0]
    frames = _link_frames(init, rows[tf_rows, q]) if tf_rows else []
    frames = dict(zip(tf_rows, frames))
    for i, row in enumerate(rows.tolist()):  # plain floats: far cheaper than numpy scalars
        k = start + i
        ns, t = k * step_ns, k * step
        tau = row[applied]
        message = {"time": t, "mode": mode, "tau": tau}
        message.update((name, row[at]) for name, at in controller)
        message["saturated"], message["paused"] = bool(row[saturated]), bool(row[paused])
        writer.step(ns, row[q], row[dq], tau, row[ee], row[ref], message)
        if k % T.STIFFNESS_EVERY == 0:
            writer.stiffness(ns, t, row[stiffness_pos], row[stiffness_ori])
        if i in frames:
            writer.frames(ns, dict(zip(links, frames[i])))
        if names and k % T.OBSTACLES_EVERY == 0:
            writer.obstacles(ns, [(name, centres[i, j], radius, bool(active[i, j]))
                                  for j, (name, radius) in enumerate(names)])
        for j, p in enumerate(init["pushes"]):
            now = p["start"] <= t < p["start"] + p["duration"]
            if now != push_state[j]:
                writer.push(ns, t, p["link"], p["force"], p["torque"], now)
                push_state[j] = now


def _link_frames(init: dict, q: np.ndarray) -> list:
    """Per row of q (n, 7): the links' frames, a list of L lists of 7 floats, in one call."""
    n, links = len(q), len(init["links"])
    frames = np.array(init["link_frames"].map(n)(q.T))  # (7, n L)
    return frames.T.reshape(n, links, 7).tolist()
