"""One controller step in C as doStep runs it (schedule interpolation, the torque law,
limits, phase update), bench/fmu_step.c built from the FMU's own sources with its compiler
flags, on a schedule fitted from the shipped demonstrations: every configuration, 7
interleaved rounds of STEPS steps; the ratio is to the mode-2 step with two obstacles, per
round (issue 25's targets: that step under 1.0 us, the dynamic projector's at most 1.8 us).

    python bench/fmu_step.py [STEPS] [--markdown]    (default 100 000 steps per case and round)

While no obstacle beyond the first two slots is active, mode 2 runs the law of those two
(vic_law2_few, the same numbers); otherwise all 8 slots are evaluated. The dynamically consistent
projector adds M(q) (composite rigid bodies), its Cholesky factor, J M^-1 J^T and the
guarded solves; computing the stiffness online adds Eqs. 12-13 every step, which the paper
avoided by precomputing them at T = 0.1 s; whole-arm avoidance costs per active obstacle
(each link capsule's closest point, Eq. 22 and the force) and once a step (the pushes' sum
kept out of the task). A 1 kHz loop has 1000 us a step.
"""

import subprocess
import sys
import tempfile
from pathlib import Path

from report import Table, emit, arguments, ratios, samples, spread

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


REFERENCE = "mode 2, 2 obstacles, schedule K_P"


def step_times(exe: Path, schedule_file: Path, steps: str) -> dict[str, list[float]]:
    """configuration -> us per step of each round."""
    return samples(subprocess.run([str(exe), str(schedule_file), steps], check=True,
                                  capture_output=True, text=True).stdout)


def main(argv: list[str]) -> None:
    markdown, (steps,) = arguments(argv, "100000")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        times = step_times(build(resources.fmu_sources(), tmp / "wam"), schedule(tmp), steps)
    table = Table("configuration", "us per step", f"ratio to {REFERENCE}")
    for case, us in times.items():
        table.add(case, spread(us), ratios(us, times[REFERENCE]))
    emit(__file__, __doc__, [table], markdown)


if __name__ == "__main__":
    main(sys.argv[1:])
