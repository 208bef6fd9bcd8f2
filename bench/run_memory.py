"""Peak memory of a run against its length: one_obstacle for 5 s and for 120 s at 1 kHz.

    python bench/run_memory.py

Each run is a fresh process (so each peak is its own), logging on; the schedule and the FMU
come from the cache. Prints the peak resident set size of the run's process and of its log
writer process (the largest child it waited for).
"""

import subprocess
import sys
from pathlib import Path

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


def main() -> None:
    peak_mb(1.0)  # fills the caches
    short, long = peak_mb(5.0), peak_mb(120.0)
    print("| one_obstacle run, logging on | peak RSS, run | peak RSS, log writer |\n|---|---|---|")
    for label, (run_mb, writer_mb) in (("5 s (5 000 steps)", short), ("120 s (120 000 steps)", long)):
        print(f"| {label} | {run_mb:.0f} MB | {writer_mb:.0f} MB |")


if __name__ == "__main__":
    main()
