"""Start-up cost of vic-run: `vic-run --help`, and a whole warm `vic-run run give_water`
(schedule and FMU from the cache), each against a bare `python -c pass`, interleaved.

    python bench/startup.py [REPEATS]      (default 9)

Runs in a temporary folder (the run's log goes to its runs/), with vic-run beside this
Python. Prints the median wall time of each command and its median ratio to the bare
interpreter, per interleaved round.
"""

import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

VIC_RUN = str(Path(sys.executable).with_name("vic-run"))
COMMANDS = {
    "python -c pass": [sys.executable, "-c", "pass"],
    "vic-run --help": [VIC_RUN, "--help"],
    "vic-run run give_water (warm)": [VIC_RUN, "run", "give_water"],
}


def _time(command, cwd) -> float:
    start = time.perf_counter()
    subprocess.run(command, cwd=cwd, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def main(repeats: str = "9") -> None:
    folder = tempfile.mkdtemp(prefix="vic-startup-")
    try:
        _time(COMMANDS["vic-run run give_water (warm)"], folder)  # fills the caches
        times = {name: [] for name in COMMANDS}
        for _ in range(int(repeats)):
            for name, command in COMMANDS.items():
                times[name].append(_time(command, folder))
        bare = times["python -c pass"]
        print(f"| command (median of {repeats}) | wall time | ratio to python -c pass |")
        print("|---|---|---|")
        for name, values in times.items():
            ratio = statistics.median(v / b for v, b in zip(values, bare))
            print(f"| {name} | {statistics.median(values):.3f} s | {ratio:.1f} |")
    finally:
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main(*sys.argv[1:])
