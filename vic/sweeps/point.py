"""One run of a sweep, where it executes: a Dask worker process or the sweep's own process.

A task carries the checked scenario, the start configuration and the digests of the FMU and
schedule files; the files themselves come once per worker (vic.sweeps.plugin.Files) and are
kept in the machine's vic cache, so a worker imports, writes and builds nothing per run
beyond the run itself. The PyBullet client is made here, in the process that runs the loop.
"""

from __future__ import annotations

import concurrent.futures
import math
import os
import shutil
import signal
import tempfile
import time as clock
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vic import cache
from vic.cosim import runner
from vic.cosim.row import layout
from vic.cosim.script import Script
from vic.logs.recorder import CHUNK
from vic.scenario import Scenario
from vic.stop import StopRequest
from vic.sweeps.metrics import Accumulator, Metrics, measure

# Test-only: the path of a marker file. The first run that creates it kills its own process
# (SIGKILL) mid-run, as Dask's nanny or the OOM killer would.
KILL_ONCE = "VIC_SWEEP_TEST_KILL_ONCE"


@dataclass(frozen=True)
class Task:
    index: int
    id: str
    scenario: Scenario
    q0: np.ndarray  # (N_JOINTS,) rad
    fmi: int
    fmu: str  # sha256 of the FMU's bytes
    schedule: str  # sha256 of the schedule's bytes
    metrics: Metrics
    keep_log: bool
    plant_fmu: str | None = None  # sha256 of the plant FMU's bytes ([plant] kind = "fmu")


class RowSink:
    """The runner's sink (vic.cosim.runner.simulate) when no log is kept: chunks of CHUNK rows,
    as the log's recorder hands them over, so the numbers add up in the same order. With
    `beside`, each full chunk is added by one helper thread while the loop fills the other
    of two buffers: the plant FMU's blocks run in C without the GIL, so the summary's tally
    takes the machine's other core (PyBullet's calls keep the GIL: there it would only
    wait). The chunks are added in order, one at a time, either way; `close` waits for the
    last and raises what adding one raised."""

    def __init__(self, width: int, on_chunk, beside: bool = False):
        self._buffers = [np.zeros((CHUNK, width)) for _ in range(2 if beside else 1)]
        self._adding = [None] * len(self._buffers)  # the helper's future per buffer
        self._helper = concurrent.futures.ThreadPoolExecutor(1) if beside else None
        self._on_chunk, self._start, self._count, self._at = on_chunk, 0, 0, 0

    def rows(self) -> np.ndarray:
        return self._buffers[self._at][self._count:]

    def commit(self, n: int = 1) -> None:
        self._count += n
        if self._count == CHUNK:
            self.flush()

    def flush(self) -> None:
        if not self._count:
            return
        rows = self._buffers[self._at][:self._count]
        if self._helper is None:
            self._on_chunk(self._start, rows)
        else:
            self._adding[self._at] = self._helper.submit(self._on_chunk, self._start, rows)
            self._at = (self._at + 1) % len(self._buffers)
            self._wait(self._at)  # the buffer handed out next is added already
        self._start, self._count = self._start + self._count, 0

    def close(self) -> None:
        """Flush, and wait until every chunk is added."""
        try:
            self.flush()
            for at in range(len(self._buffers)):
                self._wait(at)
        finally:
            if self._helper is not None:
                self._helper.shutdown(cancel_futures=True)

    def _wait(self, at: int) -> None:
        adding, self._adding[at] = self._adding[at], None
        if adding is not None:
            adding.result()


def local_file(digest: str) -> Path:
    """Where the file of these bytes is kept in this machine's vic cache."""
    return cache.folder("sweep-files") / digest[:32]


def install(files: dict[str, bytes]) -> None:
    """Write each file (digest -> bytes) into this machine's vic cache, once, atomically."""
    for digest, data in files.items():
        path = local_file(digest)
        if not path.exists():
            partial = path.with_name(f"{path.name}.{os.getpid()}.partial")
            partial.write_bytes(data)
            partial.replace(path)


def extracted(digest: str) -> Path:
    """The folder of the FMU with this digest, extracted once into this machine's vic cache
    (into a temporary folder first, then renamed: a half-extracted FMU is never used)."""
    folder = local_file(digest).with_suffix(".d")
    if not folder.exists():
        partial = Path(tempfile.mkdtemp(prefix=f"{folder.name}.", dir=folder.parent))
        with zipfile.ZipFile(local_file(digest)) as fmu:
            fmu.extractall(partial)
        try:
            partial.rename(folder)
        except OSError:  # another process got there first
            shutil.rmtree(partial, ignore_errors=True)
    return folder


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return get_worker().address  # the machine and process that ran it
    except (ImportError, ValueError):
        return "in-process"


def _kill_hook():
    marker = os.environ.get(KILL_ONCE)
    if not marker:
        return None

    def progress(steps: int) -> None:
        if steps > CHUNK:
            try:
                os.close(os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
            except FileExistsError:
                return
            os.kill(os.getpid(), signal.SIGKILL)
    return progress


def run_task(task: Task, stop: StopRequest | None = None) -> dict:
    """Run one point; return its row: id, metrics, error ("" if none), wall_time_s (the
    whole task), loop_time_s (the co-simulation loop alone), worker and, when kept, the
    log's bytes. Errors become the row's error: a sweep never loses a row to one run. A
    signal in `stop` (in the sweep's own process) ends the run at a step boundary."""
    started = clock.perf_counter()
    row = {"point": task.index, "id": task.id, "error": "", "worker": _worker_name(),
           "metrics": {name: math.nan for name in task.metrics.names}, "log": None,
           "loop_time_s": math.nan}
    try:
        # the log's metadata hashes the FMU file; a run without a log loads it extracted
        fmu = local_file(task.fmu) if task.keep_log else extracted(task.fmu)
        plant = None if task.plant_fmu is None else extracted(task.plant_fmu)
        setup = runner.Setup(task.scenario, task.fmi, local_file(task.schedule), fmu, task.q0,
                             plant)
        scenario = setup.scenario
        row_layout = layout(len(scenario.robot.joint_names))
        signals = Accumulator(task.metrics, scenario.step, row_layout)
        if task.keep_log:
            from vic.workflows.run import record

            with tempfile.TemporaryDirectory(prefix="vic-sweep-") as folder:
                log = Path(folder) / f"{task.id}.mcap"
                summary = record(setup, log, progress=_kill_hook(), stop=stop,
                                 on_chunk=signals.add)
                row["log"] = log.read_bytes()
        else:
            tally = setup.tally(Script(scenario))

            def chunk(start, rows):
                tally.add(start, rows)
                signals.add(start, rows)
            sink = RowSink(row_layout.width, chunk, beside=plant is not None)
            try:
                outcome = runner.simulate(setup, sink, progress=_kill_hook(), stop=stop)
            finally:
                sink.close()
            summary = tally.summary(Path(f"{task.id}.mcap"), outcome.stop_reason,
                                    outcome.wall_time)
        row["metrics"] = measure(task.metrics, summary, signals)
        row["loop_time_s"] = summary.wall_time
        if summary.stop_reason != "completed":
            row["error"] = summary.stop_reason
    except Exception as exc:  # noqa: BLE001 - any failure of one run is that run's row
        row["error"] = f"{type(exc).__name__}: {exc}"
    row["wall_time_s"] = clock.perf_counter() - started
    return row
