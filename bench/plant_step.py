"""The plant FMU against PyBullet: the FMU's doStep of 1 ms in C (bench/plant_step.c, the
FMU's own sources and flags, per sub-step count); one step of each plant from Python
(vic.cosim.fmu_plant, vic.plant.arm); the give_water loop on each plant, with its log and
without; and a sweep on each (obstacle_offset's sideways axis, both laws, the ball a ghost:
26 runs, in-process), whole and its runs alone (as bench/sweep.py times Dask's). Side by
side in one run, alternated; ratios are medians of the per-round ratios (issue 24's targets:
doStep under 3 us, the loop and the sweep at least 5 and 4 times as fast on the plant FMU).

    python bench/plant_step.py [STEPS] [ROUNDS] [--markdown]    (default 100 000 C steps, 5 rounds)

With its log on, a loop faster than the log's writer process waits for it once the ring of
chunks it may be ahead is full (docs/log.md), so the logged loop on the plant FMU runs at the
writer's pace; the rows written nowhere are what a sweep's runs do.
"""

import dataclasses
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from report import Table, arguments, emit, ratios, samples, spread

from vic.controller.export import CFLAGS, GENERATED_CFLAGS
from vic.model.arm import model_of
from vic.model.robots import WAM
from vic.plant.export import PLANT, export_plant, plant_sources

ROOT = Path(__file__).resolve().parents[1]
PY_STEPS = 11_000
PLANTS = ("pybullet", "fmu")
SWEEP = """
name = "plants"
base = "{base}"
metrics = ["clearance.ball", "tracking_rms_pos"]
[set]
"obstacles[0].solid" = false
[plant]
kind = "{kind}"
[[axes]]
key = "obstacles[0].position[1]"
linspace = [-0.06, 0.06, 13]
[[axes]]
key = "controller.avoid_arm"
values = [false, true]
"""


def build(folder: Path) -> Path:
    """The benchmark executable of the plant FMU's C, built in `folder`."""
    src = plant_sources()
    objects = []
    names = [n for n in PLANT.model] + list(PLANT.generated)
    for path in (*(src / n for n in names), ROOT / "bench" / "plant_step.c"):
        obj = folder / (path.stem + ".o")
        flags = GENERATED_CFLAGS if path.parent.name == "generated" else CFLAGS
        subprocess.run(["cc", *flags, f"-I{src}", "-c", str(path), "-o", str(obj)], check=True)
        objects.append(str(obj))
    exe = folder / "plant_step"
    subprocess.run(["cc", "-o", str(exe), *objects, "-lm"], check=True)
    return exe


def python_steps(folder: Path, rounds: int) -> Table:
    """us per step of each plant under gravity compensation, from Python, alternated
    (PY_STEPS steps a round)."""
    from vic.cosim.fmu_plant import FmuPlant
    from vic.plant.arm import ArmPlant

    model = model_of(WAM)
    q0 = np.array(WAM.ready)
    tau = np.array(model.gravity(q0)).ravel()
    fmu = export_plant(folder / "plant.fmu", 3)
    times = {"plant FMU (FmuPlant.step)": [], "PyBullet (ArmPlant.step)": []}
    for _ in range(rounds):
        for name in times:
            plant = (FmuPlant(fmu, 3, q0, model.peak_torque, time_step=1e-3)
                     if name.startswith("plant") else ArmPlant(q0=q0))
            started = time.perf_counter()
            for _ in range(PY_STEPS):
                plant.state_vector()
                plant.step(tau)
            times[name].append((time.perf_counter() - started) / PY_STEPS * 1e6)
            plant.close()
    table = Table("one step of the plant, from Python", "us", "PyBullet / plant FMU")
    fmu_us, pybullet = times["plant FMU (FmuPlant.step)"], times["PyBullet (ArmPlant.step)"]
    table.add("plant FMU (FmuPlant.step)", spread(fmu_us, "", 2), ratios(pybullet, fmu_us))
    table.add("PyBullet (ArmPlant.step)", spread(pybullet, "", 2), "")
    return table


class Nowhere:
    """A sink that keeps no row (a sweep's runs keep none either, but tally them)."""

    def __init__(self, width: int):
        self._rows = np.zeros((500, width))

    def rows(self):
        return self._rows

    def commit(self, n=1):
        pass


def loops(folder: Path, rounds: int) -> Table:
    """give_water (11 s) on each plant: the runner's loop with its log, the whole run (the
    log finished), and the loop writing its rows nowhere."""
    from vic.cosim import runner
    from vic.cosim.row import layout
    from vic.scenario import load
    from vic.workflows.run import run

    times = {(plant, what): [] for plant in PLANTS for what in ("loop", "run", "bare")}
    for _ in range(rounds + 1):  # the first round warms the caches up
        for plant in PLANTS:
            scenario = dataclasses.replace(load("give_water", [f'plant.kind="{plant}"']),
                                           output=folder / f"{plant}.mcap")
            started = time.perf_counter()
            summary = run(scenario)
            times[plant, "run"].append(time.perf_counter() - started)
            times[plant, "loop"].append(summary.wall_time)
            setup = runner.prepare(scenario, 3, scenario.output)
            sink = Nowhere(layout(7).width)
            times[plant, "bare"].append(runner.simulate(setup, sink).wall_time)
    times = {key: values[1:] for key, values in times.items()}
    table = Table("give_water, 11 s at 1 kHz", "PyBullet", "plant FMU", "PyBullet / plant FMU")
    for what, label in (("loop", "runner loop, logging on"),
                        ("run", "whole run: FMUs from the cache, loop, log finished"),
                        ("bare", "runner loop, rows written nowhere")):
        a, b = times["pybullet", what], times["fmu", what]
        table.add(label, spread(a, "s"), spread(b, "s"), ratios(a, b))
    return table


def sweeps(folder: Path, rounds: int) -> Table:
    """The sweep of SWEEP on each plant, in-process: the whole sweep (every run, its tables
    and figures), and its runs alone (no planning, tables or figures)."""
    from sweep import runs_only  # bench/sweep.py's

    from vic import resources
    from vic.sweeps import spec
    from vic.sweeps.run import sweep

    base = resources.shipped_scenarios()["one_obstacle"]
    loaded = {}
    for plant in PLANTS:
        path = folder / f"sweep-{plant}.toml"
        path.write_text(SWEEP.format(base=base, kind=plant))
        loaded[plant] = spec.load(path)
        sweep(loaded[plant], folder / f"warm-{plant}", in_process=True, progress=False)
    whole, alone = ({plant: [] for plant in PLANTS} for _ in range(2))
    for k in range(rounds):
        for plant in PLANTS:
            started = time.perf_counter()
            sweep(loaded[plant], folder / f"{plant}{k}", in_process=True, progress=False)
            whole[plant].append(time.perf_counter() - started)
            alone[plant].append(runs_only(loaded[plant], folder / f"{plant}-runs{k}")[0])
    table = Table(f"sweep of {len(loaded['fmu'].points)} runs, in-process", "PyBullet",
                  "plant FMU", "PyBullet / plant FMU")
    for name, times in (("whole sweep", whole), ("its runs alone", alone)):
        table.add(name, spread(times["pybullet"], "s", 2), spread(times["fmu"], "s", 2),
                  ratios(times["pybullet"], times["fmu"]))
    return table


def do_steps(exe: Path, steps: str) -> Table:
    """The plant FMU's doStep in C, per sub-step count."""
    table = Table("sub-steps per 1 ms doStep", "us per doStep", "us per sub-step")
    for subs, us in samples(subprocess.run([str(exe), steps], check=True, capture_output=True,
                                           text=True).stdout).items():
        table.add(subs, spread(us, "", 2), spread([u / int(subs) for u in us], "", 2))
    return table


def main(argv: list[str]) -> None:
    markdown, (steps, rounds) = arguments(argv, "100000", "5")
    rounds = int(rounds)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        tables = [do_steps(build(tmp), steps), python_steps(tmp, rounds), loops(tmp, rounds),
                  sweeps(tmp, rounds)]
    emit(__file__, __doc__, tables, markdown)


if __name__ == "__main__":
    main(sys.argv[1:])
