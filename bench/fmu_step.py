"""Benchmark one controller step in C (bench/fmu_step.c), with the FMU's own compiler flags.

    python bench/fmu_step.py [STEPS]    (default 100 000 steps per case and round)

Fits a schedule from the shipped demonstrations, compiles the controller with the same
sources and flags as the FMU, and prints a table of microseconds per step.
"""

import subprocess
import sys
import tempfile
from pathlib import Path

from vic import resources
from vic.controller.export import CFLAGS, GENERATED, GENERATED_CFLAGS, HAND_WRITTEN
from vic.demos.trajectory import load_folder
from vic.learning.fit import fit_schedule
from vic.learning.options import FitOptions
from vic.learning.schedule import save

ROOT = Path(__file__).resolve().parents[1]


def schedule(folder: Path) -> Path:
    """The give-water schedule, fitted into `folder` conditioned on the shipped mouth (its
    mouth gains G(t) then are not 0: the mouth row moves the reference)."""
    options = FitOptions(mouth=(0.55, 0.0, 0.50))
    return save(fit_schedule(load_folder(ROOT / "scenarios" / "demos" / "give_water"), options),
                folder / "s.vics")


def build(src: Path, folder: Path) -> Path:
    """The benchmark executable of the controller sources in `src`, built in `folder`."""
    folder.mkdir(parents=True, exist_ok=True)
    objects = []
    for path in (*(src / n for n in (*HAND_WRITTEN, *GENERATED)), ROOT / "bench" / "fmu_step.c"):
        obj = folder / (path.stem + ".o")
        flags = GENERATED_CFLAGS if path.name in [Path(g).name for g in GENERATED] else CFLAGS
        subprocess.run(["cc", *flags, f"-I{src}", "-c", str(path), "-o", str(obj)], check=True)
        objects.append(str(obj))
    exe = folder / "fmu_step"
    subprocess.run(["cc", "-o", str(exe), *objects, "-lm"], check=True)
    return exe


def main(steps: str = "100000") -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        exe = build(resources.fmu_sources(), tmp / "wam")
        print(subprocess.run([str(exe), str(schedule(tmp)), steps], check=True,
                             capture_output=True, text=True).stdout)


if __name__ == "__main__":
    main(*sys.argv[1:])
