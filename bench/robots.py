"""The Panda against the WAM, side by side in one run (issue 21): the controller step in C of
each robot's own generated sources (bench/fmu_step.c, alternating, ROUNDS rounds), the time to
generate and compile a new robot's controller (a copy of the Panda's URDF that no cache
holds), and a warm mode-0 run of each.

    python bench/robots.py [STEPS] [ROUNDS]    (default 50 000 steps per case, 5 rounds)
"""

import re
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from fmu_step import build, schedule

from vic import resources
from vic.controller.export import export, robot_sources
from vic.model.robots import PANDA

EXE = Path(sys.executable).with_name("vic-run")


def _table(text: str) -> dict[str, float]:
    """configuration -> us per step, from fmu_step's table."""
    return {m.group(1): float(m.group(2))
            for m in re.finditer(r"^\| ([^|]+?) \| ([0-9.]+) \|", text, re.M)}


def step_times(folder: Path, steps: str, rounds: int) -> dict[str, dict[str, list[float]]]:
    exes = {"wam": build(resources.fmu_sources(), folder / "wam"),
            "panda": build(robot_sources(PANDA), folder / "panda")}
    s = schedule(folder)
    out = {name: {} for name in exes}
    for _ in range(rounds):
        for name, exe in exes.items():
            text = subprocess.run([str(exe), str(s), steps], check=True, capture_output=True,
                                  text=True).stdout
            for case, us in _table(text).items():
                out[name].setdefault(case, []).append(us)
    return out


def new_robot_build(folder: Path) -> float:
    """s to generate and compile the controller FMU of a URDF no cache holds."""
    urdf = folder / "panda_copy.urdf"  # another hand mass: other numbers in the generated C
    hand = f'<mass value="0.73{time.time_ns() % 10**6:06d}"/>'
    urdf.write_text(PANDA.urdf.read_text().replace('<mass value="0.73"/>', hand))
    robot = replace(PANDA, name="panda_copy", urdf=urdf)
    started = time.perf_counter()
    export(schedule(folder), folder / "new.fmu", 3, robot=robot)
    return time.perf_counter() - started


def warm_run(folder: Path, robot: str) -> float:
    path = folder / f"{robot}.toml"
    path.write_text(f'duration = 2.0\n[robot]\nname = "{robot}"\n[controller]\nmode = 0\n')
    started = time.perf_counter()
    subprocess.run([str(EXE), "run", str(path), "-o", str(folder / f"{robot}.mcap")],
                   check=True, capture_output=True)
    return time.perf_counter() - started


def main(steps: str = "50000", rounds: str = "5") -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        times = step_times(tmp, steps, int(rounds))
        print(f"| configuration | WAM us/step | Panda us/step | Panda / WAM |  (medians of "
              f"{rounds} alternating rounds, {steps} steps)")
        print("| --- | --- | --- | --- |")
        for case in times["wam"]:
            w, p = (statistics.median(times[n][case]) for n in ("wam", "panda"))
            print(f"| {case} | {w:.3f} | {p:.3f} | {p / w:.2f} |")
        print(f"new robot's FMU generated and compiled: {new_robot_build(tmp):.1f} s")
        for robot in ("wam", "panda"):
            warm_run(tmp, robot)  # the first run fills the caches
        runs = {robot: [warm_run(tmp, robot) for _ in range(3)] for robot in ("wam", "panda")}
        print("warm vic-run run of a 2 s mode-0 scenario: " + ", ".join(
            f"{robot} {statistics.median(t):.2f} s" for robot, t in runs.items()))


if __name__ == "__main__":
    main(*sys.argv[1:])
