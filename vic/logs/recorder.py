"""Record a run: the control loop fills numeric rows, a writer process turns them into MCAP.

The loop only copies numbers (a few microseconds a step); encoding the messages runs in a
second process, on the other core, fed in chunks through a pipe. Closing (also after Ctrl-C
or an error) sends what is left and the metadata, and waits until the file is finished.
"""

from __future__ import annotations

import multiprocessing
import signal
from pathlib import Path

import numpy as np

from vic.logs import topics as T

CHUNK = 500  # steps per message to the writer process
Q, DQ, TAU = slice(0, 7), slice(7, 14), slice(14, 21)
OUT = 21  # the FMU's Float64 outputs follow, in vic.cosim.fmu.REAL_OUTPUTS order
WIDTH_FLAGS = 2  # saturated, paused


class Recorder:
    """Main-process side. `row(k)` is the (width,) buffer for step k; fill it, then `commit()`."""

    def __init__(self, path: Path, init: dict, n_outputs: int, n_obstacles: int):
        self.width = OUT + n_outputs + WIDTH_FLAGS
        self._init = dict(init, path=str(path), width=self.width, n_outputs=n_outputs)
        self._n_obstacles = n_obstacles
        # fork: no re-import of the caller's __main__; the runner creates the recorder before
        # it loads the FMU or PyBullet, so the child inherits no simulation state.
        ctx = multiprocessing.get_context("fork")
        self._conn, child = ctx.Pipe()
        self._process = ctx.Process(target=_serve, args=(child, self._init), daemon=True)
        self._process.start()
        self._done: list[np.ndarray] = []
        self._reset(0)

    def rows_done(self) -> np.ndarray:
        """All committed rows so far (n, width), for the run's summary."""
        return np.vstack([*self._done, self._rows[:self._count]])

    def _reset(self, start: int) -> None:
        self._start, self._count = start, 0
        self._rows = np.zeros((CHUNK, self.width))
        self._centres = np.zeros((CHUNK, self._n_obstacles, 3))
        self._active = np.zeros((CHUNK, self._n_obstacles), bool)
        self._frames: list[tuple[int, np.ndarray]] = []

    def row(self) -> np.ndarray:
        return self._rows[self._count]

    def obstacles(self, centres: np.ndarray, active: np.ndarray) -> None:
        self._centres[self._count] = centres
        self._active[self._count] = active

    def frames(self, k: int, frames: np.ndarray) -> None:
        """Link frames (L, 7): position and quaternion w,x,y,z, at step k."""
        self._frames.append((k, frames))

    def commit(self) -> None:
        self._count += 1
        if self._count == CHUNK:
            self._send()

    def _send(self) -> None:
        n = self._count
        if n:
            try:
                self._conn.send({"start": self._start, "rows": self._rows[:n],
                                 "centres": self._centres[:n], "active": self._active[:n],
                                 "frames": self._frames})
            except OSError:
                raise RuntimeError(f"the log writer for {self._init['path']} died") from None
            self._done.append(self._rows[:n])
        self._reset(self._start + n)

    def close(self, metadata: dict) -> None:
        """Send the rest and the metadata; wait for the writer to finish the file."""
        try:
            self._send()
            self._conn.send({"close": metadata})
            error = self._conn.recv()
        except (OSError, EOFError):
            error = "the writer process died"
        self._process.join()
        if error:
            raise RuntimeError(f"writing {self._init['path']} failed: {error}")


def _serve(conn, init: dict) -> None:
    """Writer process: encode every chunk it is sent into the MCAP file."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the main process's to handle
    from vic.logs.writer import LogWriter

    error, metadata = "", {}
    writer = LogWriter(init["path"])
    writer.robot_description(init["urdf"])
    push_state = [False] * len(init["pushes"])
    while True:
        message = conn.recv()
        if "close" in message:
            metadata = message["close"]
            break
        if not error:  # after a failure keep draining, so the main process never blocks
            try:
                _encode(writer, init, message, push_state)
            except Exception as exc:  # reported to the main process, which raises it
                error = repr(exc)
    writer.close(metadata)
    conn.send(error)


def _encode(writer, init: dict, chunk: dict, push_state: list) -> None:
    step_ns, step, mode = init["step_ns"], init["step"], init["mode"]
    names, links = init["obstacles"], init["links"]
    sl = init["slices"]
    frames = dict(chunk["frames"])
    for i, row in enumerate(chunk["rows"]):
        k = chunk["start"] + i
        ns, t = k * step_ns, k * step
        out = row[OUT:]
        tau = row[TAU]
        saturated, paused = bool(row[-2]), bool(row[-1])
        writer.step(ns, row[Q], row[DQ], tau, out[sl["ee_pos"]], out[sl["ee_quat"]],
                    out[sl["ref_pos"]], out[sl["ref_quat"]], {
                        "time": t, "phase": float(out[sl["phase"]][0]), "mode": mode,
                        "tau": tau.tolist(), "wrench": out[sl["wrench"]].tolist(),
                        "tau_null": out[sl["tau_null"]].tolist(),
                        "lambda": out[sl["lambda"]].tolist(), "alpha": out[sl["alpha"]].tolist(),
                        "saturated": saturated, "paused": paused})
        if k % T.STIFFNESS_EVERY == 0:
            writer.stiffness(ns, t, out[sl["stiffness_pos"]], out[sl["stiffness_ori"]])
        if k in frames:
            writer.frames(ns, {name: (f[:3], f[3:]) for name, f in zip(links, frames[k])})
        if names and k % T.OBSTACLES_EVERY == 0:
            writer.obstacles(ns, [(name, chunk["centres"][i, j], radius, bool(chunk["active"][i, j]))
                                  for j, (name, radius) in enumerate(names)])
        for j, p in enumerate(init["pushes"]):
            now = p["start"] <= t < p["start"] + p["duration"]
            if now != push_state[j]:
                writer.push(ns, t, p["link"], p["force"], p["torque"], now)
                push_state[j] = now
