"""Running a sweep's points: in this process, on a Dask LocalCluster, or on a cluster by address.

Before anything is submitted, each distinct schedule is fitted and its FMU built once, here;
the runs get the files by digest (vic.sweeps.point). Every finished run is appended to
DIR/runs.jsonl at once (flushed and synced), so a sweep stopped by a signal or a crash keeps
every finished row, and a sweep run again into DIR skips the runs it holds (by id).
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import logging
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from vic import outputs
from vic.controller.export import export
from vic.cosim import runner
from vic.errors import InputError, RunError
from vic.stop import Stopped, StopRequest
from vic.sweeps import heap
from vic.sweeps.point import Task, install, run_task
from vic.sweeps.spec import Sweep

RUNS = "runs.jsonl"
RETRIES = 2  # a task that raised (not a run that failed: that is a row) is tried again
CONNECT_TIMEOUT = "10s"  # to reach a scheduler given by address


@dataclass
class Plan:
    tasks: list[Task]  # the runs still to do
    files: dict[str, bytes]  # digest -> FMU or schedule bytes
    done: dict[str, dict]  # id -> row, finished before
    executed: int = 0  # runs done by this call
    warning: str = ""  # lines of runs.jsonl set aside (Store.set_aside)


@contextlib.contextmanager
def lock(folder: Path):
    """Hold DIR/.lock for a whole sweep: a second sweep into DIR is refused (InputError
    naming the process that holds it). The lock is the kernel's (flock): a process that died
    holds none, so its stale lock file is simply taken over."""
    path = folder / ".lock"
    try:
        handle = open(path, "a+")
    except OSError as exc:
        raise RunError(f"{path}: cannot write the sweep's lock: {exc.strerror}") from None
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.seek(0)
        holder = handle.read().strip() or "unknown"
        handle.close()
        raise InputError(f"{folder}: another sweep is writing into this folder (process "
                         f"{holder}, {path}); wait for it to end or give another -o") from None
    try:
        handle.seek(0)
        handle.truncate()
        handle.write(f"{os.getpid()}\n")
        handle.flush()
        yield
    finally:
        handle.close()  # releases the lock


class Store:
    """DIR/runs.jsonl: one JSON row per finished run, appended as runs finish."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.path = folder / RUNS
        self.logs = folder / "logs"

    def _lines(self) -> tuple[list[dict], list[bytes]]:
        """The rows of the file, and its lines that are none (cut short by a crash while
        writing, not UTF-8, not JSON, or a JSON value that is no row)."""
        rows, bad = [], []
        if not self.path.exists():
            return rows, bad
        for line in self.path.read_bytes().splitlines():
            try:
                row = json.loads(line.decode())
            except (UnicodeDecodeError, json.JSONDecodeError):
                row = None
            if isinstance(row, dict) and isinstance(row.get("id"), str):
                rows.append(row)
            elif line.strip():
                bad.append(line)
        return rows, bad

    def read(self) -> dict[str, dict]:
        """id -> row (the last row of an id), the lines that are no row skipped."""
        return {row["id"]: row for row in self._lines()[0]}

    def set_aside(self) -> str:
        """Move the lines that are no row to DIR/runs.rejected-N.jsonl and keep the rows,
        one JSON object a line (their runs then run again); a warning naming the file, or
        '' if every line was a row. The file is rewritten whole or not at all."""
        rows, bad = self._lines()
        if not bad and (not self.path.exists() or self.path.read_bytes().endswith(b"\n")
                        or not self.path.stat().st_size):
            return ""
        rejected = ""
        if bad:
            n = 1
            while (self.folder / f"runs.rejected-{n}.jsonl").exists():
                n += 1
            rejected = self.folder / f"runs.rejected-{n}.jsonl"
            rejected.write_bytes(b"\n".join(bad) + b"\n")
        partial = self.path.with_name(RUNS + ".partial")
        partial.write_text("".join(json.dumps(row, allow_nan=True) + "\n" for row in rows))
        os.replace(partial, self.path)
        if not bad:
            return ""
        return (f"{self.path}: {len(bad)} lines were no run's row (cut short, or not JSON); "
                f"set aside in {rejected}: their runs run again")

    def append(self, row: dict) -> dict:
        log = row.pop("log", None)
        if log is not None:
            self.logs.mkdir(exist_ok=True)
            with outputs.writing(self.logs / f"{row['id']}.mcap") as partial:
                partial.write_bytes(log)
            row["log"] = f"logs/{row['id']}.mcap"
        else:
            row["log"] = ""
        try:
            with open(self.path, "a") as out:
                out.write(json.dumps(row, allow_nan=True) + "\n")
                out.flush()
                os.fsync(out.fileno())
        except OSError as exc:
            raise outputs.OutputError(f"{self.path}: cannot write: {exc.strerror}") from None
        return row


def plan(sweep: Sweep, folder: Path, keep_logs: bool, points=None) -> Plan:
    """The tasks of the points (default: all of the sweep's) not finished in `folder`, with
    the files they need."""
    store = Store(folder)
    warning = store.set_aside()
    done = store.read()
    names = set(sweep.metrics.names)
    finished = {i: r for i, r in done.items()
                if names <= set(r.get("metrics", {})) and (not keep_logs or r.get("log"))}
    builds, files, tasks = {}, {}, []
    with tempfile.TemporaryDirectory(prefix="vic-sweep-build-") as build:
        for point in sweep.points if points is None else points:
            if point.id in finished:
                continue
            scenario = point.scenario
            hold = scenario.schedule is None and scenario.demonstrations is None  # mode 0
            key = (scenario.schedule, scenario.demonstrations, scenario.period, scenario.robot,
                   (scenario.duration, None if scenario.start is None else tuple(scenario.start))
                   if hold else None)  # what the schedule and the FMU are made from
            if key not in builds:  # fitted (once: cached) and built here, not on the workers
                out = Path(build) / f"build{len(builds)}"
                schedule = runner.prepare_schedule(scenario, out.with_suffix(".vics"))
                fmu = export(schedule, out.with_suffix(f".fmi{sweep.fmi}.fmu"), sweep.fmi,
                             robot=scenario.robot)
                digests = []
                for path in (fmu, schedule):
                    data = path.read_bytes()
                    digests.append(hashlib.sha256(data).hexdigest())
                    files[digests[-1]] = data
                builds[key] = (schedule, *digests)
            schedule, fmu_digest, schedule_digest = builds[key]
            plant_digest = None
            if scenario.plant == "fmu":  # one plant FMU per robot
                plant_key = ("plant", scenario.robot)
                if plant_key not in builds:
                    from vic.plant.export import export_plant

                    data = export_plant(Path(build) / f"plant{len(builds)}.fmu", sweep.fmi,
                                        scenario.robot).read_bytes()
                    builds[plant_key] = hashlib.sha256(data).hexdigest()
                    files[builds[plant_key]] = data
                plant_digest = builds[plant_key]
            q0 = runner.start_configuration(scenario, schedule)
            tasks.append(Task(point.index, point.id, scenario, q0, sweep.fmi, fmu_digest,
                              schedule_digest, sweep.metrics, keep_logs, plant_digest))
    return Plan(tasks, files, finished, warning=warning)


def run_here(plan: Plan, store: Store, on_row, stop: StopRequest | None = None) -> None:
    """Every task in this process, one after another. A signal in `stop` ends the run under
    way at a step boundary (it is not stored: it did not finish) and raises Stopped."""
    install(plan.files)
    stop = stop if stop is not None else StopRequest()
    stop.deferred = True  # seen between steps and between runs, never inside a write
    try:
        with heap.kept():  # each run's PyBullet world reuses the memory the last one freed
            for task in plan.tasks:
                if stop.signum:
                    raise Stopped(stop.signum)
                row = run_task(task, stop)
                if stop.signum and row["error"].startswith("interrupted"):
                    raise Stopped(stop.signum)
                on_row(store.append(row))
                plan.executed += 1
            if stop.signum:
                raise Stopped(stop.signum)
    finally:
        stop.deferred = False


@contextlib.contextmanager
def client(scheduler: str | None, workers: int | None):
    """A Dask client: on the scheduler at `scheduler` (or DASK_SCHEDULER_ADDRESS), else on a
    LocalCluster of `workers` processes (default: one per core), one thread each, closed
    (its processes ended) on the way out."""
    from distributed import Client, LocalCluster

    address = scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS")
    if address:
        try:
            dask = Client(address, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"--scheduler {address}: cannot reach the Dask scheduler: "
                             f"{exc}") from None
        with dask:
            _same_vic(dask, address)
            yield dask
        return
    from vic.sweeps.plugin import IgnoreInterrupt

    # CRITICAL: a run's failure is its row's error; what distributed logs at ERROR is its own
    # (a worker's heartbeat to a scheduler already stopped by Ctrl-C printed a traceback)
    with LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                      processes=True, dashboard_address=":0", silence_logs=logging.CRITICAL,
                      plugins={IgnoreInterrupt()}) as cluster, Client(cluster) as dask:
        yield dask


def _vic_version() -> str:
    import vic

    return vic.__version__


def _same_vic(dask, address: str) -> None:
    """Tasks carry vic's objects: a worker with another vic would fail every run."""
    import vic

    others = {w: v for w, v in dask.run(_vic_version).items() if v != vic.__version__}
    if others:
        worker, version = next(iter(others.items()))
        raise RunError(f"--scheduler {address}: worker {worker} has vic {version}, this is vic "
                       f"{vic.__version__} ({len(others)} workers differ): install the same "
                       "vic on every worker")


def run_dask(plan: Plan, store: Store, on_row, dask_client) -> None:
    """Every task on the client's cluster; rows are stored as they arrive. A run whose worker
    died is run again by Dask elsewhere (its row appears once)."""
    from distributed import as_completed

    from vic.sweeps.plugin import Files, KeepHeap, PauseProfiler

    digest = hashlib.sha256("".join(sorted(plan.files)).encode()).hexdigest()[:16]
    files = Files(plan.files, f"vic-files-{digest}")
    plugins = (files, PauseProfiler(), KeepHeap())
    for plugin in plugins:
        dask_client.register_plugin(plugin)
    futures = [dask_client.submit(run_task, task, key=f"vic-run-{task.id}", pure=False,
                                  retries=RETRIES)
               for task in plan.tasks]
    tasks = {f.key: t for f, t in zip(futures, plan.tasks)}
    try:
        for future in as_completed(futures):  # each future once, retried or not
            task = tasks[future.key]
            try:
                row = future.result()
            except Exception as exc:  # noqa: BLE001 - a task Dask gave up on is a row too
                row = {"point": task.index, "id": task.id, "worker": "",
                       "error": f"{type(exc).__name__}: {exc}", "wall_time_s": math.nan,
                       "loop_time_s": math.nan,
                       "metrics": {n: math.nan for n in task.metrics.names}, "log": None}
            row = store.append(row)
            plan.executed += 1
            on_row(row)
    finally:  # stopped or done: nothing is left queued on the cluster, nor kept by it
        dask_client.cancel(futures)
        for plugin in plugins:
            with contextlib.suppress(Exception):  # a cluster going away keeps nothing anyway
                dask_client.unregister_worker_plugin(plugin.name)
