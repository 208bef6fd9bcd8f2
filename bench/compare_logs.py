"""`vic-run compare` on two 10 s, 1 kHz give_water logs, every signal: reading both logs, and
reading and comparing them, REPEATS times (the second log has a softer online stiffness, so
the comparison has failures to report).

    python bench/compare_logs.py [REPEATS] [--markdown]    (default 5)

Reading is most of it: the MCAP reader decodes every message of both logs.
"""

import dataclasses
import sys
import tempfile
import time
from pathlib import Path

from report import Table, arguments, emit, spread

from vic.compare.tube import compare
from vic.logs.reader import read
from vic.scenario import load
from vic.workflows.run import run


def main(argv: list[str]) -> None:
    markdown, (repeats,) = arguments(argv, "5")
    with tempfile.TemporaryDirectory() as tmp:
        base = dataclasses.replace(load("give_water"), duration=10.0,
                                   output=Path(tmp) / "base.mcap")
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
    table = Table(f"two 10 s, 1 kHz logs, {len(result.verdicts)} signals, "
                  f"{len(result.failures)} failing", "time")
    table.add("read both logs", spread(reads, "s", 2))
    table.add("read and compare", spread(times, "s", 2))
    emit(__file__, __doc__, [table], markdown)


if __name__ == "__main__":
    main(sys.argv[1:])
