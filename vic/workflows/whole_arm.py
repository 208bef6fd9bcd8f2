"""The whole arm against the obstacles of every shipped obstacle scenario that runs vic's
law, for the reproduction report: the paper's law (Eq. 21 at the TCP alone, the obstacles
virtual safety zones: Scenario.papers_law) beside vic's (avoid_arm, solid obstacles, the held
glass; docs/fmu.md). Measured from the logs: the TCP's and the whole arm's clearance (the
glass included), contacts, the time from each detour's peak back to the reference and the
tracking while drinking; a figure of each link's distance from the ball over time."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from vic.cosim.clearance import ArmClearance
from vic.cosim.script import Script
from vic.logs.reader import Run
from vic.model.geometry import distances, link_poses
from vic.scenario import Scenario, load

SCENARIOS = ("one_obstacle", "one_obstacle_on_path", "two_obstacles", "moving_obstacle",
             "moving_obstacle_panda")
LAWS = ("paper", "vic")
DRINKING = (4.5, 7.0)  # s: the person drinks (the reference rests at the mouth)


def scenarios(folder: Path) -> dict[tuple[str, str], Scenario]:
    """(scenario name, law) -> the run, logging into `folder`/runs. Both laws hold the glass,
    so both are measured with it."""
    out = {}
    for name in SCENARIOS:
        vic = load(name)
        for law, scenario in (("paper", vic.papers_law()), ("vic", vic)):
            out[name, law] = dataclasses.replace(
                scenario, output=folder / "runs" / f"whole_arm_{law}_{name}.mcap")
    return out


@dataclass
class Row:
    scenario: str
    obstacle: str
    tcp: dict  # law -> m, the TCP's smallest distance from the obstacle's surface
    arm: dict  # law -> m, the whole arm's (and the glass's)
    part: dict  # law -> the closest link
    contact: int  # steps the arm touched the obstacle with vic's law
    back: float  # s, vic's longest time from a detour's peak back to within 1 cm
    drinking: dict  # law -> m, the position error's RMS while drinking


def back_on_path(log: Run, within: float = 0.01) -> float:
    """s: the longest time from a detour's peak until the TCP is back within `within` (m) of
    the reference; a detour is a stretch where it is further off (the run's end ends one)."""
    deviation = np.linalg.norm(log.ee_pos - log.ref_pos, axis=1)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], (deviation > within).astype(int), [0]])))
    longest = 0.0
    for start, end in zip(edges[::2], edges[1::2]):
        peak = start + np.argmax(deviation[start:end])
        longest = max(longest, float(log.t[end - 1] - log.t[peak]))
    return longest


def _drinking(log: Run) -> float:
    window = (log.t >= DRINKING[0]) & (log.t < DRINKING[1])
    return float(np.sqrt(np.mean(np.sum((log.ee_pos - log.ref_pos)[window] ** 2, axis=1))))


def _tcp(log: Run, scenario: Scenario, k: int) -> float:
    ob = scenario.obstacles[k]
    there = np.array([ob.active(t) for t in log.t])
    centres = np.array([ob.centre(t) for t in log.t[there]])
    return float(np.linalg.norm(log.ee_pos[there] - centres, axis=1).min() - ob.radius)


def rows(logs: dict, runs: dict) -> list[Row]:
    """A row per scenario and obstacle from the logs of both laws."""
    out = []
    for name in SCENARIOS:
        paper, vic = logs[name, "paper"], logs[name, "vic"]
        summaries = {"paper": paper.metadata["summary"], "vic": vic.metadata["summary"]}
        for k, ob in enumerate(runs[name, "vic"].obstacles):
            out.append(Row(
                name, ob.name,
                {law: _tcp(logs[name, law], runs[name, law], k) for law in LAWS},
                {law: s["min_arm_clearance"][ob.name] for law, s in summaries.items()},
                {law: s["arm_clearance_part"][ob.name] for law, s in summaries.items()},
                summaries["vic"]["contact_steps"].get(ob.name, 0), back_on_path(vic),
                {law: _drinking(logs[name, law]) for law in LAWS}))
    return out


def table(rows: list[Row]) -> str:
    """The report's table: both laws side by side, in mm."""
    lines = ["## The whole arm, per scenario", "",
             "The paper's law (Eq. 21 at the TCP; the obstacles virtual) beside vic's "
             "(`avoid_arm`: every link and the held glass; the obstacles solid). Clearances "
             "are measured from the logged joints against the URDF's collision shapes and the "
             "glass; \"back\" is vic's longest time from a detour's peak until the TCP is "
             "within 1 cm of the reference again; drinking: the position error's RMS "
             f"from {DRINKING[0]} to {DRINKING[1]} s.", "",
             "| scenario | obstacle | TCP clearance, paper / vic | arm clearance, paper "
             "(link) / vic (link) | contacts (vic) | back (vic) | drinking RMS, paper / vic |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r.scenario} | {r.obstacle} | {1e3 * r.tcp['paper']:.1f} / "
            f"{1e3 * r.tcp['vic']:.1f} mm | {1e3 * r.arm['paper']:.1f} ({r.part['paper']}) / "
            f"{1e3 * r.arm['vic']:.1f} mm ({r.part['vic']}) | {r.contact} | "
            f"{r.back:.2f} s | {1e3 * r.drinking['paper']:.2f} / "
            f"{1e3 * r.drinking['vic']:.2f} mm |")
    return "\n".join(lines) + "\n"


def link_distances(log: Run, scenario: Scenario, every: int = 10) -> tuple[np.ndarray, dict]:
    """(t (n,), part name -> (n,) m): each link's (and the glass's) distance from the first
    obstacle's surface over time."""
    clearance = ArmClearance(scenario)
    steps = np.arange(0, len(log.t), every)
    centres = Script(scenario).steps(0, len(log.t))[0][steps, :1]
    poses = link_poses(clearance.links, log.q[steps])
    out = {}
    for shape, name in zip(clearance.shapes, clearance.names):
        d, _ = distances([shape], poses, centres, clearance.radii[:1])
        out[name] = np.minimum(out.get(name, np.inf), d[:, 0])
    return log.t[steps], out


def figure(logs: dict, runs: dict, path: Path, name: str = "one_obstacle") -> Path:
    """Each part's distance from the ball over time under both laws (the parts that come
    within 15 cm)."""
    fig = Figure(figsize=(9, 3.4), constrained_layout=True)
    axes = fig.subplots(1, 2, sharey=True)
    for ax, law, title in zip(axes, LAWS, ("the paper's law (Eq. 21 at the TCP)",
                                           "vic's (avoid_arm, the glass held)")):
        t, parts = link_distances(logs[name, law], runs[name, law])
        for part, d in parts.items():
            if d.min() < 0.15:
                ax.plot(t, 1e3 * d, lw=1, label=part)
        ax.axhline(0, color="k", lw=0.8)
        ax.set(xlabel="t (s)", title=f"{name}: {title}", ylim=(-40, 150))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    axes[0].set_ylabel("distance from the ball's surface (mm)")
    fig.savefig(path, dpi=110)
    return path
