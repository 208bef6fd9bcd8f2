"""Benchmark the plant FMU: its doStep of 1 ms in C (bench/plant_step.c, the FMU's own sources
and flags), and, side by side in one run, one step of each plant as the runner makes it from
Python: the plant FMU through ctypes (vic.cosim.fmu_plant) and PyBullet (vic.plant.arm).

    python bench/plant_step.py [STEPS]    (default 100 000 C steps per case and round)
"""

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from vic.controller.export import CFLAGS, GENERATED_CFLAGS
from vic.model.arm import model_of
from vic.model.robots import WAM
from vic.plant.export import PLANT, export_plant, plant_sources

ROOT = Path(__file__).resolve().parents[1]
PY_STEPS, ROUNDS = 11_000, 5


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


def python_steps(folder: Path) -> str:
    """us per step of each plant under gravity compensation, from Python, alternated."""
    from vic.cosim.fmu_plant import FmuPlant
    from vic.plant.arm import ArmPlant

    model = model_of(WAM)
    q0 = np.array(WAM.ready)
    tau = np.array(model.gravity(q0)).ravel()
    fmu = export_plant(folder / "plant.fmu", 3)
    times = {"plant FMU (FmuPlant.step)": [], "PyBullet (ArmPlant.step)": []}
    for _ in range(ROUNDS):
        for name in times:
            plant = (FmuPlant(fmu, 3, q0, model.peak_torque, time_step=1e-3)
                     if name.startswith("plant") else ArmPlant(q0=q0))
            started = time.perf_counter()
            for _ in range(PY_STEPS):
                plant.state_vector()
                plant.step(tau)
            times[name].append((time.perf_counter() - started) / PY_STEPS * 1e6)
            plant.close()
    lines = [f"| one runner step of the plant, from Python | us (median of {ROUNDS}) | range |",
             "| --- | --- | --- |"]
    for name, us in times.items():
        lines.append(f"| {name} | {statistics.median(us):.2f} | {min(us):.2f}-{max(us):.2f} |")
    pybullet = statistics.median(times["PyBullet (ArmPlant.step)"])
    fmu_us = statistics.median(times["plant FMU (FmuPlant.step)"])
    lines.append(f"\nPyBullet / plant FMU: {pybullet / fmu_us:.2f}x ({PY_STEPS} steps a round)")
    return "\n".join(lines)


def main(steps: str = "100000") -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        exe = build(tmp)
        print(subprocess.run([str(exe), steps], check=True, capture_output=True,
                             text=True).stdout)
        print(python_steps(tmp))


if __name__ == "__main__":
    main(*sys.argv[1:])
