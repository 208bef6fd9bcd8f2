"""Baselines: shortened runs of the shipped scenarios, kept in tests/baselines/ of the checkout,
and of the obstacle scenarios with the paper's law (Scenario.papers_law, without the glass) in
tests/baselines/paper/: vic's whole-arm avoidance must leave the paper's law as it was.

    vic-run baselines            re-records them (after a change that is meant to alter them)

CI runs the same shortened scenarios and compares each with its baseline
(tests/test_baselines.py), with the tolerances in tests/baselines/tolerances.toml.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from vic import resources
from vic.scenario import Scenario, load
from vic.workflows.run import run

FOLDER = Path("tests") / "baselines"  # in the checkout
# long enough for the first push (push: 2.0 to 2.3 s; push_entering_drinking: from 2.8 s),
# for the glass to reach the mouth (give_water_elsewhere: at 4 s) and for the head's move
# (head_moves: 4.6 to 5.4 s)
DURATION = {"push": 2.4, "push_panda": 2.4, "push_entering_drinking": 3.2,
            "give_water_elsewhere": 4.5, "head_moves": 6.0}
DEFAULT_DURATION = 1.5  # s


def short(name: str, output: Path) -> Scenario:
    """The shipped scenario `name`, shortened, logging to `output`."""
    scenario = load(resources.shipped_scenarios()[name])
    return dataclasses.replace(scenario, duration=DURATION.get(name, DEFAULT_DURATION),
                               output=output)


def names() -> list[str]:
    return list(resources.shipped_scenarios())


def paper_names() -> list[str]:
    """The shipped scenarios whose obstacles vic's law treats otherwise than the paper's."""
    return [name for name in names()
            if (s := load(resources.shipped_scenarios()[name])).obstacles
            and s.parameters.get("avoid_arm", True)]


def papers_law(name: str, output: Path) -> Scenario:
    """The shipped scenario `name`, shortened, with the paper's law, without a glass."""
    return dataclasses.replace(short(name, output).papers_law(), glass=None)


def record(folder: str | Path, fmi: int = 3) -> list[Path]:
    """Run every shipped scenario shortened; write NAME.mcap into `folder`, and the paper's
    law's into `folder`/paper."""
    folder = Path(folder)
    (folder / "paper").mkdir(parents=True, exist_ok=True)
    paths = []
    runs = [(short, name, folder) for name in names()]
    runs += [(papers_law, name, folder / "paper") for name in paper_names()]
    for scenario, name, where in runs:
        out = where / f"{name}.mcap"
        run(scenario(name, out), fmi=fmi)
        for side in (out.with_suffix(".vics"), out.with_suffix(f".fmi{fmi}.fmu")):
            side.unlink(missing_ok=True)  # the log is the baseline; these are rebuilt
        paths.append(out)
    return paths
