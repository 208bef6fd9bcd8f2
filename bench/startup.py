"""Start-up cost of vic-run: `vic-run --help`, and whole warm runs (schedule and FMU from the
cache, 11 s simulated, the log finished) of give_water, of give_water_panda and of a user's
URDF (a copy of the Panda's, mode 0), each a fresh process from a temporary folder, against
a bare `python -c pass`, REPEATS interleaved rounds; the ratio is per round.

    python bench/startup.py [REPEATS] [--markdown]      (default 9)

`vic-run --help` loads click and vic's command table only; a run's process imports no
CasADi, SciPy or matplotlib backend (the cached schedule, start configuration and links'
frame function come from vic's cache; the log's writer process loads CasADi).
"""

import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from report import Table, arguments, emit, ratios, spread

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


def main(argv: list[str]) -> None:
    markdown, (repeats,) = arguments(argv, "9")
    folder = tempfile.mkdtemp(prefix="vic-startup-")
    try:
        _user_scenario(folder)
        for name, command in COMMANDS.items():  # fills the caches
            _time(command, folder)
        times = {name: [] for name in COMMANDS}
        for _ in range(int(repeats)):
            for name, command in COMMANDS.items():
                times[name].append(_time(command, folder))
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    table = Table("command", "wall time", "ratio to python -c pass")
    for name, values in times.items():
        table.add(name, spread(values, "s"), ratios(values, times["python -c pass"], 1))
    emit(__file__, __doc__, [table], markdown)


if __name__ == "__main__":
    main(sys.argv[1:])
