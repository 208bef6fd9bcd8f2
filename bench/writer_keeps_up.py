"""Does the log writer keep up with the loop? give_water on PyBullet at 10 s and 120 s,
REPEATS interleaved pairs: the loop writing every step to the log (until the log is
finished) against the same loop writing its rows nowhere; the ratio is logged / bare per
pair (1.0: logging costs the run nothing; the target is at most 1.1 at 120 s). Then what
the writer process spends encoding a step (vic.logs.writer_process.encode on the rows of the
10 s run, in this process, to the file closed), also as when it is behind the loop (each
chunk compressed and written by the file's thread, on the other core, while it encodes the
next), beside the bare loop's step.

    python bench/writer_keeps_up.py [REPEATS] [--markdown]      (default 3)

At 10 s the fixed costs (forking the writer, its last chunk, closing the file) weigh more.
"""

import dataclasses
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from report import Table, arguments, emit, ratios, spread

from vic.cosim import runner
from vic.cosim.row import layout
from vic.cosim.script import Script
from vic.cosim.summary import Tally
from vic.logs.recorder import CHUNK, Recorder
from vic.logs.writer import LogWriter
from vic.logs.writer_process import encode
from vic.scenario import load
from vic.workflows.run import writer_init


class Nowhere:
    """A sink that keeps no row."""

    def __init__(self):
        self._rows = np.zeros((500, layout().width))

    def rows(self):
        return self._rows

    def commit(self, n=1):
        pass


class Keep:
    """A sink that keeps every row."""

    def __init__(self, steps: int):
        self.kept, self.count = np.zeros((steps, layout().width)), 0

    def rows(self):
        return self.kept[self.count:]

    def commit(self, n=1):
        self.count += n


def logged(setup, out: Path) -> tuple[float, float]:
    scenario = setup.scenario
    recorder = Recorder(out, writer_init(scenario, Script(scenario)), {"step": repr(scenario.step)},
                        tally=Tally(scenario, Script(scenario)), tally_in_writer=True)  # as vic-run's
    start = time.perf_counter()
    outcome = runner.simulate(setup, recorder)
    recorder.close({"stop_reason": outcome.stop_reason})
    return time.perf_counter() - start, outcome.wall_time


def main(argv: list[str]) -> None:
    markdown, (repeats,) = arguments(argv, "3")
    repeats = int(repeats)
    table = Table("run", "loop, no log", "loop, logged, to the log's end", "logged / no log")
    with tempfile.TemporaryDirectory() as tmp:
        for duration in (10.0, 120.0):
            scenario = dataclasses.replace(load("give_water"), duration=duration)
            setup = runner.prepare(scenario, 3, Path(tmp) / "run.mcap")
            bare, full = [], []
            for k in range(repeats):
                bare.append(runner.simulate(setup, Nowhere()).wall_time)
                full.append(logged(setup, Path(tmp) / f"log{k}.mcap")[0])
            table.add(f"{duration:.0f} s", spread(bare, "s", 2), spread(full, "s", 2),
                      ratios(full, bare))
            if duration == 10.0:
                rows, loop_us = Keep(10_000), [b / 10_000 * 1e6 for b in bare]
                runner.simulate(setup, rows)
                encode_us = {behind: [_encoding(setup, rows.kept, Path(tmp), behind)
                                      for _ in range(repeats)] for behind in (False, True)}
    steps = Table("per step", "us")
    steps.add("the writer encoding a step (10 s run)", spread(encode_us[False], "", 1))
    steps.add("the same, behind: chunks compressed and written in its file's thread",
              spread(encode_us[True], "", 1))
    steps.add("the bare loop's step (10 s run)", spread(loop_us, "", 1))
    emit(__file__, __doc__, [table, steps], markdown)


def _encoding(setup, rows: np.ndarray, folder: Path, behind: bool) -> float:
    """us a step that vic.logs.writer_process.encode takes on `rows`, chunk by chunk, to the
    file closed; `behind` as when the loop waits for the writer."""
    writer = LogWriter(folder / "encode.mcap")
    init = writer_init(setup.scenario, Script(setup.scenario))
    start = time.perf_counter()
    for k in range(0, len(rows), CHUNK):
        encode(writer, init, k, rows[k:k + CHUNK], [], behind=behind)
    writer.close({})  # its thread's last chunk too
    return (time.perf_counter() - start) / len(rows) * 1e6


if __name__ == "__main__":
    main(sys.argv[1:])
