"""Start-up cost of vic-run: `vic-run --help`, and whole warm runs (schedule and FMU from the
cache) of give_water, of give_water_panda and of a user's URDF (a copy of the Panda's, mode 0,
11 s), each against a bare `python -c pass`, interleaved.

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
    "vic-run run give_water_panda (warm)": [VIC_RUN, "run", "give_water_panda"],
    "vic-run run of a user's URDF, mode 0 (warm)": [VIC_RUN, "run", "user.toml"],
}


def _user_scenario(folder: str) -> None:
    """user.toml: the Panda's URDF as a user would bring it (a file of their own)."""
    from vic.model.robots import PANDA

    (Path(folder) / "user.urdf").write_text(PANDA.urdf.read_text())
    (Path(folder) / "user.toml").write_text(
        'duration = 11.0\n[robot]\nurdf = "user.urdf"\nbase_link = "panda_link0"\n'
        f'tool_link = "panda_tcp"\nready = {list(PANDA.ready)}\n[controller]\nmode = 0\n')


def _time(command, cwd) -> float:
    start = time.perf_counter()
    subprocess.run(command, cwd=cwd, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def main(repeats: str = "9") -> None:
    folder = tempfile.mkdtemp(prefix="vic-startup-")
    try:
        _user_scenario(folder)
        for name, command in COMMANDS.items():  # fills the caches
            _time(command, folder)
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
