"""Benchmark `vic-run compare` on two 10 s, 1 kHz logs, all signals.

    python bench/compare_logs.py [REPEATS]

Makes two give_water logs of 10 s (the second with a softer online stiffness, so the
comparison has failures to report) and times reading both and comparing every signal,
as `vic-run compare` does, REPEATS times.
"""

import dataclasses
import statistics
import sys
import tempfile
import time
from pathlib import Path

from vic.compare.tube import compare
from vic.logs.reader import read
from vic.scenario import load
from vic.workflows.run import run

ROOT = Path(__file__).resolve().parents[1]


def main(repeats: str = "5") -> None:
    scenario = load(ROOT / "scenarios" / "give_water.toml")
    with tempfile.TemporaryDirectory() as tmp:
        base = dataclasses.replace(scenario, duration=10.0, output=Path(tmp) / "base.mcap")
        cand = dataclasses.replace(base, output=Path(tmp) / "cand.mcap", parameters={
            "online_stiffness": True, "k_pos_max": 800.0})
        run(base)
        run(cand)
        times, reads = [], []
        for _ in range(int(repeats)):
            start = time.perf_counter()
            a, b = read(base.output), read(cand.output)
            loaded = time.perf_counter()
            result = compare(a, b)
            times.append(time.perf_counter() - start)
            reads.append(loaded - start)
    print(f"| two 10 s, 1 kHz logs, {len(result.verdicts)} signals, {len(result.failures)} fail "
          f"| median of {repeats} |\n|---|---|")
    print(f"| read both logs | {statistics.median(reads):.2f} s |")
    print(f"| read and compare | {statistics.median(times):.2f} s |")


if __name__ == "__main__":
    main(*sys.argv[1:])
