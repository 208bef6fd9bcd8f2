"""The Panda against the WAM, side by side in one run: the controller step in C of each
robot's own generated sources (bench/fmu_step.c, alternating, ROUNDS rounds of its 7), the
time to generate and compile a new robot's controller (a copy of the Panda's URDF that no
cache holds), and a warm 2 s mode-0 `vic-run run` of each (3 after a first).

    python bench/robots.py [STEPS] [ROUNDS] [--markdown]    (default 50 000 steps per case, 5 rounds)

A robot's generated C has its own numbers but the same operations for the same joint count,
so the steps should take about as long; the new robot's build is CasADi's code generation of
the model and law plus the C compiler.
"""

import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from fmu_step import build, schedule, step_times
from report import Table, emit, arguments, ratios, spread

from vic import resources
from vic.controller.export import export, robot_sources
from vic.model.robots import PANDA

EXE = Path(sys.executable).with_name("vic-run")


def robot_step_times(folder: Path, steps: str, rounds: int) -> dict[str, dict[str, list]]:
    """robot -> configuration -> us per step of every round (rounds alternate the robots)."""
    exes = {"wam": build(resources.fmu_sources(), folder / "wam"),
            "panda": build(robot_sources(PANDA), folder / "panda")}
    s = schedule(folder)
    out = {name: {} for name in exes}
    for _ in range(rounds):
        for name, exe in exes.items():
            for case, us in step_times(exe, s, steps).items():
                out[name].setdefault(case, []).extend(us)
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


def main(argv: list[str]) -> None:
    markdown, (steps, rounds) = arguments(argv, "50000", "5")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        times = robot_step_times(tmp, steps, int(rounds))
        steps_table = Table("configuration", "WAM us/step", "Panda us/step", "Panda / WAM")
        for case in times["wam"]:
            w, p = times["wam"][case], times["panda"][case]
            steps_table.add(case, spread(w), spread(p), ratios(p, w))
        build_s = new_robot_build(tmp)
        for robot in ("wam", "panda"):
            warm_run(tmp, robot)  # the first run fills the caches
        runs = {robot: [warm_run(tmp, robot) for _ in range(3)] for robot in ("wam", "panda")}
    other = Table("measure", "time")
    other.add("a new robot's controller FMU generated and compiled", f"{build_s:.1f} s (1 run)")
    for robot, t in runs.items():
        other.add(f"warm `vic-run run` of a 2 s mode-0 scenario, {robot}", spread(t, "s", 2))
    emit(__file__, __doc__, [steps_table, other], markdown)


if __name__ == "__main__":
    main(sys.argv[1:])
