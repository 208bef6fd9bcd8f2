"""Dask worker plugins (imported only when a sweep runs on Dask)."""

from __future__ import annotations

import signal
import threading

from distributed import WorkerPlugin

from vic.sweeps import heap
from vic.sweeps.point import install


class IgnoreInterrupt(WorkerPlugin):
    """Ctrl-C on a terminal reaches every process of its group; the sweep alone acts on it
    (it closes the cluster), so its workers end quietly instead of each printing a traceback."""

    name = "vic-ignore-interrupt"

    def setup(self, worker) -> None:
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)


class Files(WorkerPlugin):
    """The FMUs and schedules of a sweep (digest -> bytes), written into the vic cache of
    every worker as it joins: one that Dask restarts after a death gets them too."""

    def __init__(self, files: dict[str, bytes], name: str):
        self.files, self.name = files, name

    def setup(self, worker) -> None:
        install(self.files)


class PauseProfiler(WorkerPlugin):
    """Dask's statistical profiler samples every thread's stack every 10 ms, and each
    sample waits for the GIL that a run's loop holds: it slowed obstacle_offset's runs on a
    warm 2-worker cluster by about 10 % (4 alternated rounds, docs/sweeps.md). The profiler
    pauses while the sweep's plugins are registered and resumes when they are unregistered
    at the sweep's end (on a cluster by address too)."""

    name = "vic-pause-profiler"
    CALLBACKS = ("profile", "profile-cycle")  # distributed.Worker.periodic_callbacks

    def setup(self, worker) -> None:
        self.paused = [c for name in self.CALLBACKS
                       if (c := worker.periodic_callbacks.get(name)) is not None
                       and c.is_running()]
        for callback in self.paused:
            callback.stop()

    def teardown(self, worker) -> None:
        for callback in self.paused:
            callback.start()


class KeepHeap(WorkerPlugin):
    """glibc keeps what each run frees for the next while the sweep runs (vic.sweeps.heap:
    a nanny's MALLOC_TRIM_THRESHOLD_ had each run's PyBullet world faulted in anew); at the
    sweep's end the thresholds are put back and the memory handed back."""

    name = "vic-keep-heap"

    def setup(self, worker) -> None:
        heap.keep()

    def teardown(self, worker) -> None:
        heap.restore()
