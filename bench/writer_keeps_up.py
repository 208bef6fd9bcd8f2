"""Does the log writer keep up with the loop? give_water at 10 s and 120 s, each run twice,
interleaved: the loop writing every step to the log (until the log is finished) against the
same loop writing its rows nowhere.

    python bench/writer_keeps_up.py [REPEATS]      (default 3)

The ratio is logged / bare per pair, median over the pairs: 1.0 means logging costs the run
nothing; the target is at most 1.1 at 120 s. Last, what the writer process spends encoding a
step (vic.logs.writer_process.encode on the rows of the 10 s run, in this process) beside
what the bare loop spends on it.
"""

import dataclasses
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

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
                        on_chunk=Tally(scenario, Script(scenario)).add)
    start = time.perf_counter()
    outcome = runner.simulate(setup, recorder)
    recorder.close({"stop_reason": outcome.stop_reason})
    return time.perf_counter() - start, outcome.wall_time


def main(repeats: str = "3") -> None:
    print("| run | loop, no log | loop, logged, to the log's end | ratio (median of pairs) |")
    print("|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for duration in (10.0, 120.0):
            scenario = dataclasses.replace(load("give_water"), duration=duration)
            setup = runner.prepare(scenario, 3, Path(tmp) / "run.mcap")
            bare, full, ratios = [], [], []
            for k in range(int(repeats)):
                b = runner.simulate(setup, Nowhere()).wall_time
                f, _ = logged(setup, Path(tmp) / f"log{k}.mcap")
                bare.append(b)
                full.append(f)
                ratios.append(f / b)
            print(f"| {duration:.0f} s | {statistics.median(bare):.2f} s | "
                  f"{statistics.median(full):.2f} s | {statistics.median(ratios):.2f} "
                  f"({min(ratios):.2f} to {max(ratios):.2f}) |")
            if duration == 10.0:
                rows, loop_us = Keep(10_000), statistics.median(bare) / 10_000 * 1e6
                runner.simulate(setup, rows)
                encode_us = statistics.median(_encoding(setup, rows.kept, Path(tmp))
                                              for _ in range(int(repeats)))
        print(f"\nencoding a step in the writer: {encode_us:.1f} us (median of {repeats}); "
              f"the bare loop's step: {loop_us:.1f} us")


def _encoding(setup, rows: np.ndarray, folder: Path) -> float:
    """us a step that vic.logs.writer_process.encode takes on `rows`, chunk by chunk."""
    writer = LogWriter(folder / "encode.mcap")
    init = writer_init(setup.scenario, Script(setup.scenario))
    start = time.perf_counter()
    for k in range(0, len(rows), CHUNK):
        encode(writer, init, k, rows[k:k + CHUNK], [])
    seconds = time.perf_counter() - start
    writer.close({})
    return seconds / len(rows) * 1e6


if __name__ == "__main__":
    main(*sys.argv[1:])
