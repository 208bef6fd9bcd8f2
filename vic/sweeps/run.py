"""A sweep from start to end: plan the runs, execute them, write the tables and figures."""

from __future__ import annotations

import sys
import time as clock
from dataclasses import dataclass
from pathlib import Path

from vic import outputs
from vic.sweeps import engine, figures, results
from vic.sweeps.spec import Sweep


@dataclass
class Outcome:
    rows: list[dict]  # the table, in point order
    executed: int  # runs done by this call
    skipped: int  # runs found finished in the folder


class Progress:
    """Runs done, total and time left: a bar on a terminal, plain lines otherwise."""

    def __init__(self, name: str, total: int, done: int, stream=sys.stderr):
        self.name, self.total, self.done, self.stream = name, total, done, stream
        self.first, self.started = done, clock.monotonic()
        self.bar = None
        if stream.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=done, desc=name, unit="run", file=stream,
                            dynamic_ncols=True)

    def row(self, row: dict) -> None:
        self.done += 1
        if self.bar is not None:
            self.bar.update()
            return
        rate = (clock.monotonic() - self.started) / max(self.done - self.first, 1)
        left = rate * (self.total - self.done)
        status = f"error: {row['error'][:60]}" if row.get("error") else "ok"
        print(f"{self.name}: {self.done}/{self.total} runs, {left:.0f} s left "
              f"(point {row['point']} {status})", file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def sweep(spec: Sweep, folder: Path, *, scheduler: str | None = None,
          workers: int | None = None, keep_logs: bool = False, in_process: bool = False,
          progress: bool = True, stop=None) -> Outcome:
    """Run every point of `spec` not finished in `folder`; write the tables, the figures and
    index.html, also when a signal (vic.stop.Stopped; `stop`, a vic.stop.StopRequest, lets
    the in-process runs stop at a step boundary) or Ctrl-C stopped it."""
    points = list(spec.points)  # each point checked: a bad one is refused before any write
    folder = outputs.folder(folder, what="sweep's folder")
    with engine.lock(folder):
        return _sweep(spec, points, folder, scheduler, workers, keep_logs, in_process,
                      progress, stop)


def _sweep(spec, points, folder, scheduler, workers, keep_logs, in_process, progress,
           stop) -> Outcome:
    plan = engine.plan(spec, folder, keep_logs, points)
    if plan.warning:
        print(f"Warning: {plan.warning}", file=sys.stderr, flush=True)
    store = engine.Store(folder)
    skipped = len(plan.done)
    bar = Progress(spec.name, len(spec.points), skipped) if progress else None
    stopped = ""
    try:
        if plan.tasks:
            on_row = bar.row if bar else (lambda row: None)
            if in_process:
                engine.run_here(plan, store, on_row, stop)
            else:
                with engine.client(scheduler, workers) as dask:
                    engine.run_dask(plan, store, on_row, dask)
    except BaseException as exc:  # a signal or Ctrl-C: keep what finished, then go on stopping
        stopped = type(exc).__name__
        raise
    finally:
        if bar:
            bar.close()
        rows = results.table(spec, store.read())
        if rows or not stopped:  # a sweep that never ran (no cluster) leaves no tables
            note = f"Stopped early ({stopped}): {len(rows)} runs finished." if stopped else ""
            results.write(spec, rows, folder)
            results.index(spec, rows, figures.draw(spec, rows, folder), folder, note)
    return Outcome(rows, plan.executed, skipped)
