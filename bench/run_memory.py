"""Peak memory of a run against its length: one_obstacle for 5 s and for 120 s at 1 kHz,
logging on, each run a fresh process (so each peak is its own), the schedule and the FMU
from the cache: the peak resident set size of the run's process and of its log writer
process (the largest child it waited for). One run each.

    python bench/run_memory.py [--markdown]

A run's memory should not grow with its length: the loop keeps a ring of chunks of rows and
the writer a chunk at a time.
"""

import subprocess
import sys
from pathlib import Path

from report import Table, arguments, emit

ROOT = Path(__file__).resolve().parents[1]
CHILD = """
import dataclasses, resource, sys, tempfile
from pathlib import Path
from vic.workflows.run import run
from vic.scenario import load
scenario = load(Path(sys.argv[1]))
with tempfile.TemporaryDirectory() as tmp:
    run(dataclasses.replace(scenario, duration=float(sys.argv[2]), output=Path(tmp) / "m.mcap"))
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
      resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024)
"""


def peak_mb(duration: float) -> tuple[float, float]:
    done = subprocess.run([sys.executable, "-c", CHILD, str(ROOT / "scenarios" / "one_obstacle.toml"),
                           str(duration)], capture_output=True, text=True, check=True)
    run_mb, writer_mb = done.stdout.split()[-2:]
    return float(run_mb), float(writer_mb)


def main(argv: list[str]) -> None:
    markdown, _ = arguments(argv)
    peak_mb(1.0)  # fills the caches
    table = Table("one_obstacle run, logging on", "peak RSS, run", "peak RSS, log writer")
    for label, duration in (("5 s (5 000 steps)", 5.0), ("120 s (120 000 steps)", 120.0)):
        run_mb, writer_mb = peak_mb(duration)
        table.add(label, f"{run_mb:.0f} MB", f"{writer_mb:.0f} MB")
    emit(__file__, __doc__, [table], markdown)


if __name__ == "__main__":
    main(sys.argv[1:])
