"""Record a run: the control loop fills numeric rows, a writer process turns them into MCAP.

The loop only copies each step's numbers into a row of a ring of chunks in memory shared
with a second process (vic.logs.writer_process), forked before the FMU and PyBullet are
loaded, which encodes them on the other core. Handing over a chunk is a short message naming
its slot, so the loop never waits for the encoding unless the writer falls a whole ring
(RING * CHUNK steps) behind. Closing (also after a signal or an error) hands over what is
left and the metadata, and waits until the file is finished. A failed write reaches the
loop at its next hand-over, so within one ring of steps.
"""

from __future__ import annotations

import mmap
import multiprocessing
import multiprocessing.util
from dataclasses import asdict
from pathlib import Path

import numpy as np

from vic.cosim.row import layout
from vic.errors import RunError
from vic.logs.writer_process import serve

CHUNK = 500  # steps per hand-over to the writer process
RING = 8  # chunks the loop may be ahead of the writer



class LogWriteError(RunError):
    """The log could not be written; the message names the file and the cause."""


class Recorder:
    """Main-process side, a sink for vic.cosim.runner.simulate: `row()` is the row
    (vic.cosim.row) of the next step, `rows()` those to the chunk's end; fill them, then
    `commit(n)`. `init` carries what the writer
    needs besides the rows (vic/workflows/run.py), including `script(start, stop)`, the
    obstacles' centres and activity of those steps; `metadata` is what the log's metadata
    holds however the run ends. `on_chunk(start, rows)` sees every chunk of rows as it is
    handed over. `tally` (vic.cosim.summary.Tally), if given, adds every chunk, in the writer
    process if `tally_in_writer` (off the loop) or else in this one, and close() returns its
    summary."""

    def __init__(self, path: Path, init: dict, metadata: dict, on_chunk=None, tally=None,
                 tally_in_writer: bool = False):
        self.width = layout(len(init["joint_names"])).width
        self._path = path
        self._tally = None if tally_in_writer else tally  # this process's, or None
        self._init = dict(init, path=str(path), metadata=metadata,
                          tally=tally if tally_in_writer else None)
        # Anonymous shared memory: the forked writer sees the same pages, and nothing is
        # left behind to clean up, whatever way the run ends.
        self._memory = mmap.mmap(-1, RING * CHUNK * self.width * 8)
        self._ring = np.frombuffer(self._memory, float).reshape(RING, CHUNK, self.width)
        # fork: no re-import of the caller's __main__, and the child inherits the ring; the
        # runner creates the recorder before it loads the FMU or PyBullet, so the child
        # inherits no simulation state.
        ctx = multiprocessing.get_context("fork")
        self._conn, child = ctx.Pipe()
        self._process = ctx.Process(target=serve, args=(child, self._conn, self._init,
                                                         self._ring), daemon=True)
        self._process.start()
        child.close()  # the writer's end: the writer alone holds it, so it sees our death
        # A recorder never closed (dropped, or the interpreter exits): our end closed, so the
        # writer finishes the file and exits, before multiprocessing's exit joins it (it
        # ignores the terminate() that would precede the join: the interpreter would hang).
        self._release = multiprocessing.util.Finalize(self, self._conn.close, exitpriority=10)
        self._on_chunk = on_chunk
        self._chunks = self._acked = 0  # chunks handed over / encoded by the writer
        self._start = self._count = 0
        self._rows = self._ring[0]
        self._failure = ""  # the writer's report of a failed write

    def row(self) -> np.ndarray:
        return self._rows[self._count]

    def rows(self) -> np.ndarray:
        """The next rows to fill, to the end of the present chunk (at least one)."""
        return self._rows[self._count:]

    def commit(self, n: int = 1) -> None:
        """End the next n rows (at most those `rows()` gave)."""
        self._count += n
        if self._count == CHUNK:
            self._hand_over()

    def flush(self) -> None:
        """Hand over the steps committed since the last full chunk (close() also does)."""
        try:
            self._hand_over()
        except LogWriteError:
            pass  # close() says why

    def _hand_over(self) -> None:
        n = self._count
        if n:  # the counts move first: a chunk is never handed over twice
            message = ("chunk", self._start, self._chunks % RING, n)
            if self._tally is not None:
                self._tally.add(self._start, self._rows[:n])
            if self._on_chunk is not None:
                self._on_chunk(self._start, self._rows[:n])
            self._chunks += 1
            self._start, self._count = self._start + n, 0
            self._send(message)
        while self._chunks - self._acked >= RING or self._poll():  # replies; a slot to use
            self._receive()
        if self._failure:
            raise LogWriteError(self._failure)
        self._rows = self._ring[self._chunks % RING]

    def _died(self) -> LogWriteError:
        return LogWriteError(f"{self._init['path']}: the log writer died")

    def _poll(self) -> bool:
        try:
            return self._conn.poll()
        except OSError:
            raise self._died() from None

    def _send(self, message) -> None:
        try:
            self._conn.send(message)
        except OSError:
            raise self._died() from None

    def _receive(self):
        """The writer's next reply: "encoded", ("failed", why) or ("closed", why)."""
        try:
            message = self._conn.recv()
        except (OSError, EOFError):
            raise self._died() from None
        if message == "encoded" or message[0] == "failed":
            self._acked += 1
        if message[0] == "failed":
            self._failure = message[1]
        return message

    def close(self, metadata: dict, wall_time: float = 0.0):
        """Hand over the rest and the metadata and wait for the writer to finish the file.
        With a tally: its summary of the run (metadata's stop_reason, the loop's `wall_time`
        s), which the metadata holds too; else None. LogWriteError if a write failed."""
        try:
            self._hand_over()
        except LogWriteError:
            pass  # the writer's last reply says it again
        error, summary = "", None
        if self._tally is not None:  # else the writer's, if it has one
            summary = self._tally.summary(self._path, metadata["stop_reason"], wall_time)
            metadata = dict(metadata, summary=asdict(summary))
        try:
            self._send(("close", metadata, wall_time))
            while (message := self._receive()) == "encoded" or message[0] != "closed":
                pass
            _, error, written = message
            summary = summary or written
        except LogWriteError as exc:
            error = str(exc)
        self._process.join()
        self._release()  # our end of the pipe closed
        if error:
            raise LogWriteError(error)
        return summary
