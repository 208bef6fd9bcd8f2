"""The two plants side by side (docs/plant-fmu.md): a run on PyBullet against the same run on
the plant FMU, the solid obstacles as ghosts (the FMU models no contact), for the reproduction
report's table."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from vic.logs.reader import Run, read
from vic.scenario import Scenario
from vic.workflows.run import run

TCP_BOUND, CLEARANCE_BOUND = 2e-3, 1e-3  # m: the agreement asked of the plants


@dataclass(frozen=True)
class Agreement:
    run: str
    contacts: int  # steps the arm touched a solid obstacle on PyBullet (then no comparison)
    tcp: float  # m, the largest distance between the two TCP paths
    clearance: float  # m, the largest difference of a minimum clearance, TCP's or arm's

    @property
    def holds(self) -> bool:
        return self.contacts == 0 and self.tcp <= TCP_BOUND and self.clearance <= CLEARANCE_BOUND


def on_fmu(scenario: Scenario) -> Scenario:
    """The scenario on the plant FMU, its solid obstacles as ghost spheres, logged beside."""
    ghosts = tuple(dataclasses.replace(ob, solid=False) for ob in scenario.obstacles)
    return dataclasses.replace(scenario, plant="fmu", obstacles=ghosts,
                               output=scenario.output.with_suffix(".fmu.mcap"))


def compare(name: str, scenario: Scenario, log: Run) -> Agreement:
    """Run `scenario` (whose PyBullet log is `log`) on the plant FMU and compare."""
    mine = run(on_fmu(scenario))
    theirs = log.metadata["summary"]
    fmu_log = read(mine.output)
    tcp = float(np.linalg.norm(log.ee_pos - fmu_log.ee_pos, axis=1).max())
    gaps = [abs(theirs[kind][k] - getattr(mine, kind)[k])
            for kind in ("min_clearance", "min_arm_clearance") for k in theirs[kind]]
    return Agreement(name, sum(theirs["contact_steps"].values()), tcp, max(gaps, default=0.0))


def table(rows: dict[str, list[Agreement]]) -> str:
    """The report's section: per robot and run, how far apart the two plants' runs are."""
    lines = ["## The two plants", "",
             "Each run of the report again on the plant FMU (`--plant fmu`: the arm's "
             "CasADi-generated dynamics, semi-implicit Euler; solid obstacles as ghosts, since "
             "it models no contact), against PyBullet's: the largest distance between the two "
             "TCP paths and the largest difference of a minimum clearance (the TCP's or the "
             f"whole arm's; bounds {1e3 * TCP_BOUND:g} mm and {1e3 * CLEARANCE_BOUND:g} mm).", "",
             "| robot | run | TCP paths apart | clearances apart |", "|---|---|---|---|"]
    for robot, agreements in rows.items():
        for a in agreements:
            lines.append(f"| {robot} | {a.run} | {1e9 * a.tcp:.1f} nm | "
                         f"{1e9 * a.clearance:.1f} nm |")
    return "\n".join(lines) + "\n"
