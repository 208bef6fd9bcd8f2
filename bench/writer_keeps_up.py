"""Does the log writer keep up with the loop? give_water at 10 s and 120 s, each run twice,
interleaved: the loop writing every step to the log (until the log is finished) against the
same loop writing its rows nowhere.

    python bench/writer_keeps_up.py [REPEATS]      (default 3)

The ratio is logged / bare per pair, median over the pairs: 1.0 means logging costs the run
nothing; the target is at most 1.1 at 120 s.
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
from vic.logs.recorder import Recorder
from vic.model import cached, robot
from vic.scenario import load


class Nowhere:
    """A sink that keeps no row."""

    def __init__(self):
        self._row = np.zeros(layout().width)

    def row(self):
        return self._row

    def commit(self):
        pass


def logged(setup, out: Path) -> float:
    scenario, (links, link_frames) = setup.scenario, cached.link_frames()
    recorder = Recorder(out, {
        "urdf": robot.URDF_PATH.read_text(), "step_ns": int(round(scenario.step * 1e9)),
        "step": scenario.step, "mode": scenario.mode,
        "links": links, "link_frames": link_frames,
        "obstacles": [], "script": Script(scenario).steps, "pushes": []},
        {"step": repr(scenario.step)}, on_chunk=Tally(scenario, Script(scenario)).add)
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


if __name__ == "__main__":
    main(*sys.argv[1:])
