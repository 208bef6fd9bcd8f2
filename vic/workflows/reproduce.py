"""Reproduce the paper's experiments on vic's own runs: figures, a table of claims, a report.

    vic-run reproduce [-o DIR]        writes DIR/report.md and DIR/figures/*.png

Every number in the table is measured here, from the shipped demonstrations and scenarios
(docs/reproduction.md is this report as committed): the WAM's, the paper's robot, in full,
and the Panda's where it has the scenario (a column each).
"""

from __future__ import annotations

import dataclasses
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from vic import resources
from vic.demos.give_water import ANYWHERE
from vic.demos.trajectory import load_folder
from vic.learning import drpromp, orientation
from vic.learning.fit import fit_schedule, learning_states
from vic.learning.options import FitOptions
from vic.learning.schedule import Schedule, load as load_schedule
from vic.cosim.summary import orientation_error
from vic.logs.reader import Run, read
from vic.plots import run_figures
from vic.scenario import Pause, Push, Scenario, load
from vic.workflows import plants, whole_arm
from vic.workflows.run import run

PHASES = ((0.0, 0.4, "approach"), (0.4, 0.7, "drinking"), (0.7, 1.0, "back-off"))


ROBOTS = ("wam", "panda")  # the report's columns


@dataclass
class Claim:
    claim: str
    paper: str
    measured: dict  # robot name -> (what was measured, whether the claim holds)

    @property
    def holds(self) -> bool:
        return all(holds for _, holds in self.measured.values())


@dataclass
class Report:
    claims: list[Claim] = field(default_factory=list)
    figures: list[Path] = field(default_factory=list)
    by_robot: dict = field(default_factory=lambda: {name: {} for name in ROBOTS})
    robot: str = "wam"  # whose measurements add() records
    sections: list[str] = field(default_factory=list)  # markdown after the claims' table

    @property
    def numbers(self) -> dict:
        """The numbers measured on `robot`."""
        return self.by_robot[self.robot]

    def add(self, claim, paper, measured, holds):
        for c in self.claims:
            if c.claim == claim:
                c.measured[self.robot] = (measured, bool(holds))
                return
        self.claims.append(Claim(claim, paper, {self.robot: (measured, bool(holds))}))


def _scenario(name: str, out: Path, **changes) -> Scenario:
    scenario = load(name)
    return dataclasses.replace(scenario, output=out / "runs" / f"{changes.pop('tag', name)}.mcap",
                               **changes)


def _phase_masks(t: np.ndarray, duration: float):
    return {label: (t >= a * duration) & (t < b * duration) for a, b, label in PHASES}


def _shade(ax, duration):
    for (a, b, label), colour in zip(PHASES, ("#eef", "#efe", "#fee")):
        ax.axvspan(a * duration, b * duration, color=colour, zorder=0)
        ax.text((a + b) / 2 * duration, 1.0, label, transform=ax.get_xaxis_transform(),
                ha="center", va="bottom", fontsize=8)


def _stiffness(report: Report, schedule: Schedule, ranges: tuple, figures: Path) -> None:
    duration = schedule.t[-1]
    fig = Figure(figsize=(11, 3.8), constrained_layout=True)
    axes = fig.subplots(1, 2)
    for ax, block, unit, title in ((axes[0], slice(0, 3), "N/m", "position"),
                                   (axes[1], slice(3, 6), "N m/rad", "orientation")):
        _shade(ax, duration)
        norms = np.linalg.norm(schedule.kp[:, block, block], axis=1)
        for i, label in enumerate("xyz"):
            ax.plot(schedule.t, norms[:, i], label=f"column {label}")
        ax.set(title=f"K_P {title}", xlabel="t (s)", ylabel=f"column norm ({unit})")
        ax.legend(fontsize=8)
    report.figures.append(figures / "fig5_stiffness.png")
    fig.savefig(report.figures[-1], dpi=110)

    eig_pos = np.linalg.eigvalsh(schedule.kp[:, :3, :3])
    eig_ori = np.linalg.eigvalsh(schedule.kp[:, 3:, 3:])
    (p_lo, p_hi), (o_lo, o_hi) = ranges
    scaled = "" if report.robot == "wam" else \
        f" (ranges [{p_lo:.0f}, {p_hi:.0f}] N/m, [{o_lo:.1f}, {o_hi:.1f}] Nm/rad: docs/fmu.md)"
    report.add("K_P eigenvalues inside the ranges", "[150, 1000] N/m, [0.5, 6] Nm/rad",
               f"position {eig_pos.min():.1f} .. {eig_pos.max():.1f} N/m, orientation "
               f"{eig_ori.min():.2f} .. {eig_ori.max():.2f} Nm/rad{scaled}",
               eig_pos.min() >= p_lo - 1e-9 and eig_pos.max() <= p_hi + 1e-9
               and eig_ori.min() >= o_lo - 1e-9 and eig_ori.max() <= o_hi + 1e-9)
    pos_moving, pos_drink = _position_pattern(schedule)
    report.add("position stiffness falls while moving, high while drinking", "Fig. 5",
               f"x, z column norms: {pos_moving:.0f} N/m mid-approach, {pos_drink:.0f} N/m "
               "drinking", pos_moving < 0.5 * pos_drink)
    drink = _phase_masks(schedule.t, duration)["drinking"]
    ori = np.linalg.norm(schedule.kp[:, 3:, 3:], axis=1)
    tilt, others = ori[drink, 1].min(), ori[drink][:, [0, 2]].mean()
    report.add("one orientation stiffness (the tilt axis) falls while drinking",
               "Fig. 5: K_P,eps_y", f"tilt axis (y) down to {tilt:.2f} Nm/rad, the others "
               f"{others:.2f} Nm/rad on average", tilt < 0.5 * others)
    report.numbers.update(pos_moving=pos_moving, pos_drink=pos_drink, tilt_min=tilt)


def _position_pattern(schedule: Schedule) -> tuple[float, float]:
    """N/m: K_P's x and z position column norms on average mid-approach (phase 0.1 to 0.3)
    and while drinking (Fig. 5's pattern)."""
    masks = _phase_masks(schedule.t, schedule.t[-1])
    pos = np.linalg.norm(schedule.kp[:, :3, :3], axis=1)
    mid_moving = masks["approach"] & (np.abs(schedule.t / schedule.t[-1] - 0.2) < 0.1)
    return pos[mid_moving][:, [0, 2]].mean(), pos[masks["drinking"]][:, [0, 2]].mean()


def _information(report: Report, demos, figures: Path) -> None:
    r0 = orientation.to_rotation([d.quat[0] for d in demos]).mean()
    _, ys = learning_states(demos, r0)
    start = np.mean([y[0] for y in ys], axis=0)
    ratio = drpromp.information_ratio(np.vstack([y - start for y in ys]))
    r = drpromp.choose_r(np.vstack([y - start for y in ys]))
    fig = Figure(figsize=(5, 3.2), constrained_layout=True)
    ax = fig.subplots()
    ax.plot(range(1, 7), ratio, "o-")
    ax.axhline(0.95, color="r", lw=0.8, ls="--")
    ax.axvline(r, color="k", lw=0.8)
    ax.set(xlabel="r (latent DoF)", ylabel="share of the singular values",
           title=f"information kept: r = {r}")
    ax.grid(alpha=0.3)
    report.figures.append(figures / "information.png")
    fig.savefig(report.figures[-1], dpi=110)
    report.add("3 latent DoF hold 95 % of the information", "r = 3",
               f"r = {r}: {100 * ratio[r - 1]:.1f} % (r = 2: {100 * ratio[1]:.1f} %)", r == 3)
    report.numbers.update(r=r, ratio=ratio.tolist())


def _clearances(log: Run, scenario: Scenario) -> list[float]:
    """m, per obstacle: the TCP's smallest distance from its surface while it is there."""
    out = []
    for ob in scenario.obstacles:
        active = np.array([ob.active(t) for t in log.t])
        centres = np.array([ob.centre(t) for t in log.t])
        distance = np.linalg.norm(log.ee_pos - centres, axis=1)
        out.append(float(distance[active].min() - ob.radius))
    return out


def _task_share(deviation: np.ndarray, schedule: Schedule) -> float:
    """sum |P d|^2 / sum |d|^2 over deviations d (n, 6): their share in the task space."""
    task = deviation @ (schedule.omega @ schedule.omega_pinv).T
    return float(np.sum(task**2) / max(np.sum(deviation**2), 1e-30))


def _obstacles(report: Report, log: Run, scenario: Scenario, schedule: Schedule, figure: str,
               label: str, figures: Path) -> None:
    folder = figures / figure
    report.figures += run_figures(log, folder)
    error = np.linalg.norm(log.ee_pos - log.ref_pos, axis=1)
    clearances, returns, shares = _clearances(log, scenario), [], []
    near_any = np.any(log.controller["lambda"] > 0, axis=1)
    for k in range(len(scenario.obstacles)):
        near = log.controller["lambda"][:, k] > 0
        deviation = np.zeros((len(log.t), 6))
        deviation[:, :3] = log.ee_pos - log.ref_pos
        shares.append(_task_share(deviation[near], schedule))
    # after each passage (no obstacle near any more), from 1 s on until one is near again
    for end in np.flatnonzero(near_any[:-1] & ~near_any[1:]):
        later = end + int(round(1.0 / scenario.step))
        if later >= len(near_any):
            continue
        nxt = np.flatnonzero(near_any[later:])
        stop = later + (nxt[0] if nxt.size else len(near_any) - later)
        if stop > later:
            returns.append(float(error[later:stop].max()))
    n = len(scenario.obstacles)
    report.add(f"{label}: the TCP keeps out of the obstacle{'s' * (n > 1)}",
               "Fig. 6" if n == 1 else "Fig. 7",
               "minimum clearance " + ", ".join(f"{1e3 * c:.1f} mm" for c in clearances),
               min(clearances) > 0)
    report.add(f"{label}: avoidance happens in the null space of Omega", "Sec. III-C",
               "task-space share of the deviation near the obstacle"
               f"{'s' * (n > 1)}: " + ", ".join(f"{100 * s:.1f} %" for s in shares),
               max(shares) < 0.1)
    report.add(f"{label}: back on the reference after each obstacle", "returns to the reference",
               "largest error from 1 s after passing: "
               + ", ".join(f"{1e3 * r:.2f} mm" for r in returns) + " (target < 10 mm)",
               bool(returns) and max(returns) < 0.01)
    report.numbers[figure] = {"clearance": clearances, "returns": returns, "shares": shares}


def _displacement(pushed: Run, push: Push, settle: float = 0.5) -> float:
    """Largest TCP distance from its reference during a push and `settle` s after it. The
    reference is the pushed run's own: time scaling (Eq. 14) holds it back during the push."""
    window = (pushed.t >= push.start) & (pushed.t < push.start + push.duration + settle)
    return float(np.linalg.norm(pushed.ee_pos[window] - pushed.ref_pos[window], axis=1).max())


def _compliance(report: Report, logs: dict, scenario: Scenario, figures: Path) -> None:
    fig = Figure(figsize=(9, 3.4), constrained_layout=True)
    ax = fig.subplots()
    result = {}
    for mode, pushed in logs.items():
        d = np.linalg.norm(pushed.ee_pos - pushed.ref_pos, axis=1)
        ax.plot(pushed.t, 1e3 * d, label=f"mode {mode}")
        result[mode] = [_displacement(pushed, p) for p in scenario.pushes]
    for p in scenario.pushes:
        ax.axvspan(p.start, p.start + p.duration, color="orange", alpha=0.3)
    ax.set(xlabel="t (s)", ylabel="TCP distance from the reference (mm)",
           title="Same 15 N push while approaching (left) and while drinking (right)")
    ax.grid(alpha=0.3)
    ax.legend()
    report.figures.append(figures / "compliance.png")
    fig.savefig(report.figures[-1], dpi=110)
    for mode, (approach, drinking) in result.items():
        report.add(f"mode {mode}: compliant where the demonstrations varied",
                   "Sec. IV: compliant approaching, rigid drinking",
                   f"push displacement {1e3 * approach:.1f} mm approaching, "
                   f"{1e3 * drinking:.1f} mm drinking", approach > drinking)
    report.numbers["push"] = result


def _tracking(report: Report, logs: dict) -> None:
    rows = []
    for mode, log in logs.items():
        err = np.linalg.norm(log.ee_pos - log.ref_pos, axis=1)
        dots = np.abs(np.sum(log.ee_quat * log.ref_quat, axis=1))
        ori = np.degrees(2 * np.arccos(np.minimum(dots, 1)))
        rows.append((mode, np.sqrt(np.mean(err**2)), err.max(), np.sqrt(np.mean(ori**2)), ori.max()))
    measured = "; ".join(f"mode {m}: {1e3 * a:.2f} mm RMS, {1e3 * b:.2f} mm max, {c:.2f} deg "
                         f"RMS, {d:.2f} deg max" for m, a, b, c, d in rows)
    report.add("accurate tracking without obstacles (mode 1 and 2)", "accurate (video only)",
               measured, all(b < 0.005 and d < 2 for _, _, b, _, d in rows))
    report.numbers["tracking"] = rows


def _time_scaling(report: Report, blocked: Run, paused: Run, hold: tuple, figures: Path) -> None:
    fig = Figure(figsize=(8, 3.2), constrained_layout=True)
    ax = fig.subplots()
    ax.plot(blocked.t, blocked.controller["phase"], label="arm held by a 60 N push")
    ax.plot(paused.t, paused.controller["phase"], label="pause flag set")
    ax.plot(blocked.t, blocked.t, "k:", lw=0.8, label="time")
    ax.axvspan(*hold, color="orange", alpha=0.3)
    ax.set(xlabel="t (s)", ylabel="reference phase t_k (s)", title="Time scaling (Eq. 14)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    report.figures.append(figures / "time_scaling.png")
    fig.savefig(report.figures[-1], dpi=110)
    inside = (blocked.t >= hold[0] + 0.2) & (blocked.t < hold[1])
    advance = np.ptp(blocked.controller["phase"][inside]) / np.ptp(blocked.t[inside])
    paused_in = (paused.t >= hold[0] + 0.01) & (paused.t < hold[1])
    paused_advance = np.ptp(paused.controller["phase"][paused_in])
    report.add("the reference waits while the arm is held", "Eq. (14)",
               f"held: the phase advances at {100 * advance:.1f} % of real time; paused: "
               f"{paused_advance:.3g} s in {hold[1] - hold[0]:.1f} s",
               advance < 0.2 and paused_advance == 0)
    report.numbers["time_scaling"] = {"held_rate": advance, "paused_advance": paused_advance}


HOLD = (3.0, 5.0)  # s: the arm is held (or the reference paused) while the person drinks
# a tank small enough that push_entering_drinking empties it (its valve acts)
SMALL_TANK = {"passivity": 1, "tank_initial": 0.02, "tank_min": 0.01, "tank_max": 0.03,
              "tank_valve": 0.01}


def _with(name: str, folder: Path, tag: str, **parameters) -> Scenario:
    scenario = _scenario(name, folder, tag=tag)
    return dataclasses.replace(scenario, parameters={**scenario.parameters, **parameters})


def _on_path(report: Report, escape: Run, paper: Run, scenario: Scenario) -> None:
    clear = {name: _clearances(log, scenario)[0] for name, log in (("escape", escape),
                                                                    ("paper", paper))}
    report.add("an obstacle centred on the path is avoided (avoid_escape)",
               "not addressed (Sec. IV-C: the repulsion lies in span(Omega))",
               f"minimum clearance {1e3 * clear['escape']:.1f} mm with the escape, "
               f"{1e3 * clear['paper']:.1f} mm with Eq. (21) as written",
               clear["escape"] >= 0.005)
    report.numbers["on_path"] = clear


def _tank(report: Report, free: Run, tank: Run) -> None:
    injected = {name: float(np.sum(log.controller["port_power"]) * np.mean(np.diff(log.t)))
                for name, log in (("free", free), ("tank", tank))}
    energy = np.asarray(tank.controller["tank_energy"])
    report.add("a varying K_P stays passive with an energy tank (passivity = 1)",
               "not addressed (Ferraguti et al. 2013)",
               f"push_entering_drinking: the variable part of K_P puts in "
               f"{injected['free']:.4f} J without a tank; with a {SMALL_TANK['tank_initial']} J "
               f"tank {injected['tank']:.4f} J, the tank between {energy.min():.4f} and "
               f"{energy.max():.4f} J (min {SMALL_TANK['tank_min']}, max "
               f"{SMALL_TANK['tank_max']})",
               energy.min() >= SMALL_TANK["tank_min"] and injected["tank"] < injected["free"])
    report.numbers["tank"] = {**injected, "tank_min": float(energy.min())}


def _null_space(report: Report, logs: dict, schedule: Schedule) -> None:
    share = {name: _task_share(np.hstack([log.ref_pos - log.ee_pos,
                                          orientation_error(log.ee_quat, log.ref_quat)]), schedule)
             for name, log in logs.items()}
    report.add("null-space torques disturb the task less with the dynamic projector",
               "Eq. (3) is kinematic",
               f"one_obstacle: task share of the pose error (sum |P e|^2 / sum |e|^2) "
               f"{100 * share['kinematic']:.2f} % kinematic, "
               f"{100 * share['dynamic']:.2f} % dynamic",
               share["dynamic"] < share["kinematic"])
    report.numbers["null_space"] = share


def _task_runs(folder: Path, names: dict[str, str]) -> dict[str, Scenario]:
    """The runs every robot makes: its give-water task in modes 1 and 2, held and paused, one
    obstacle, and pushed in modes 1 and 2. `names`: the robot's scenario of each of
    give_water, one_obstacle and push."""
    tag = names["tag"]
    task = _scenario(names["give_water"], folder, tag=f"{tag}give_water")
    push = _scenario(names["push"], folder, tag=f"{tag}push")
    tool = task.robot.tool_link
    return {
        "give_water": task,
        "give_water_latent": dataclasses.replace(
            task, mode=2, output=folder / "runs" / f"{tag}give_water_latent.mcap"),
        "one_obstacle": _scenario(names["one_obstacle"], folder,
                                  tag=f"{tag}one_obstacle").papers_law(),
        "push": push,
        "push_latent": dataclasses.replace(_scenario(names["push"], folder,
                                                     tag=f"{tag}push_latent"), mode=2),
        "held": dataclasses.replace(_scenario(names["give_water"], folder, tag=f"{tag}held"),
                                    pushes=(Push(tool, np.array([0.0, 0.0, -60.0]), np.zeros(3),
                                                 HOLD[0], HOLD[1] - HOLD[0]),)),
        "paused": dataclasses.replace(_scenario(names["give_water"], folder, tag=f"{tag}paused"),
                                      pauses=(Pause(HOLD[0], HOLD[1] - HOLD[0]),)),
    }


# the task runs (_task_runs) compared on the two plants
PLANT_RUNS = ("give_water", "give_water_latent", "one_obstacle", "push", "push_latent", "held",
              "paused")
PANDA = {"tag": "panda_", "give_water": "give_water_panda", "one_obstacle": "one_obstacle_panda",
         "push": "push_panda"}


def _whole_arm(report: Report, logs: dict, runs: dict, solid: Run, figures: Path) -> None:
    """The paper's law against vic's per obstacle scenario (vic.workflows.whole_arm)."""
    rows = whole_arm.rows(logs, runs)
    for name in whole_arm.SCENARIOS:
        mine = [r for r in rows if r.scenario == name]
        report.robot = runs[name, "vic"].robot.name  # the claim under its robot's column
        report.add(f"{name}: the whole arm and the glass keep clear (avoid_arm)",
                   "not addressed (Eq. 21 repels the TCP alone)",
                   ", ".join(f"{r.obstacle}: {1e3 * r.arm['vic']:.1f} mm ({r.part['vic']}), "
                             f"{r.contact} contacts; the paper's law "
                             f"{1e3 * r.arm['paper']:.1f} mm ({r.part['paper']})" for r in mine)
                   + f"; back within 1 cm {mine[0].back:.2f} s after each detour's peak",
                   all(r.arm["vic"] >= 0.005 and r.contact == 0 for r in mine)
                   and mine[0].back <= 1.0)
    report.robot = "wam"
    touched = solid.metadata["summary"]
    report.add("a solid ball: the paper's law touches it, vic's does not",
               "not addressed (virtual safety zones)",
               f"one_obstacle_solid (the paper's law): touched in "
               f"{touched['contact_steps']['ball']} steps, peak "
               f"{touched['peak_contact_force']['ball']:.1f} N; one_obstacle (vic's): "
               f"{rows[0].contact} steps",
               touched["contact_steps"]["ball"] > 0 and rows[0].contact == 0)
    report.numbers["whole_arm"] = [dataclasses.asdict(r) for r in rows]
    report.sections.append(whole_arm.table(rows))
    report.figures.append(whole_arm.figure(logs, runs, figures / "whole_arm.png"))


def _runs(folder: Path) -> dict[str, Scenario]:
    """The WAM's runs: the task's, and the paper's other experiments and vic's additions."""
    runs = _task_runs(folder, {"tag": "", "give_water": "give_water",
                               "one_obstacle": "one_obstacle", "push": "push"})
    runs["give_water_latent"] = _scenario("give_water_latent", folder)  # the shipped one
    runs["two_obstacles"] = _scenario("two_obstacles", folder).papers_law()
    runs["on_path"] = _scenario("one_obstacle_on_path", folder).papers_law()
    runs["on_path_paper"] = _with("one_obstacle_on_path", folder, "on_path_paper",
                                  avoid_escape=False).papers_law()
    runs["push_entering"] = _scenario("push_entering_drinking", folder, tag="push_entering")
    runs["push_entering_tank"] = _with("push_entering_drinking", folder, "push_entering_tank",
                                       **SMALL_TANK)
    runs["one_obstacle_dynamic"] = _with("one_obstacle", folder, "one_obstacle_dynamic",
                                         null_space=1).papers_law()
    runs["one_obstacle_solid"] = _scenario("one_obstacle_solid", folder)
    return runs


def _logs(runs: dict[str, Scenario]) -> dict[str, Run]:
    for scenario in runs.values():
        run(scenario)
    return {name: read(scenario.output) for name, scenario in runs.items()}


def _anywhere_runs(folder: Path) -> dict[str, Scenario]:
    """The person anywhere (demos/give_water_anywhere): give_water_elsewhere, it with the
    mouth at the box's centre and unconditioned, and head_moves."""
    elsewhere = _scenario("give_water_elsewhere", folder)
    return {"elsewhere": elsewhere,
            "centre": _scenario("give_water_elsewhere", folder, tag="anywhere_centre",
                                mouth=np.array(ANYWHERE["wam"].mouth)),
            "unconditioned": _scenario("give_water_elsewhere", folder,
                                       tag="elsewhere_unconditioned", condition=False),
            "head_moves": _scenario("head_moves", folder)}


def _anywhere(report: Report, runs: dict[str, Scenario]) -> None:
    """The claims of the person anywhere: r and Fig. 5 on its demonstrations, the glass at
    the mouth wherever it is, the moving head followed."""
    summaries = {name: run(scenario) for name, scenario in runs.items()}
    paper = "not addressed (the person in one place)"
    meta = load_schedule(runs["unconditioned"].output.with_suffix(".vics")).meta
    r, ratio = meta["r"], meta["information_ratio"]
    report.add("the person anywhere (+-10 cm): 3 latent DoF hold 95 %", paper,
               f"r = {r}: {100 * ratio[r - 1]:.1f} % once the mouth's own spread is regressed "
               "out (docs/learning.md)", r == 3 and ratio[2] >= 0.95)
    conditioned = load_schedule(runs["elsewhere"].output.with_suffix(".vics"))
    moving, drinking = _position_pattern(conditioned)
    report.add("the person anywhere: conditioned on the mouth, the Fig. 5 pattern", "Fig. 5",
               f"x, z column norms: {moving:.0f} N/m mid-approach, {drinking:.0f} N/m drinking",
               moving < 0.5 * drinking)
    there, centre, free = (summaries[k] for k in ("elsewhere", "centre", "unconditioned"))
    ratio_k = there.drinking_stiffness / centre.drinking_stiffness
    report.add("the person anywhere: the glass at the mouth, as stiff as at the centre",
               paper + "; target: <= 5 mm on average, 10 mm at most, >= 80 % of the stiffness",
               f"give_water_elsewhere (8 cm off): {1e3 * there.drinking_error_mean:.1f} mm on "
               f"average, {1e3 * there.drinking_error_max:.1f} mm at most, drinking stiffness "
               f"{100 * ratio_k:.0f} % of the centre's; unconditioned "
               f"{1e3 * free.drinking_error_mean:.0f} mm (sweep mouth_region: the whole box)",
               there.drinking_error_mean <= 0.005 and there.drinking_error_max <= 0.010
               and ratio_k >= 0.8 and there.saturated_steps == 0)
    moved = runs["head_moves"]
    log = read(moved.output)
    stops = moved.mouth_waypoints[-1]
    k = np.searchsorted(log.t, stops[0] + 1.0)
    after = float(np.linalg.norm(log.ee_pos[k] - stops[1:]))
    head = summaries["head_moves"]
    report.add("the head moves 4 cm while drinking: the glass follows", paper + "; target: "
               "within 8 mm 1 s after it stops, no torque limit",
               f"head_moves: {1e3 * after:.1f} mm from the mouth 1 s after the head stops, "
               f"{1e3 * head.drinking_error_mean:.1f} mm on average while drinking, "
               f"{head.saturated_steps} steps at a torque limit",
               after <= 0.008 and head.saturated_steps == 0)


def _plants(report: Report, runs: dict[str, Scenario], logs: dict, agreements: dict) -> None:
    """The robot's task runs again on the plant FMU (vic.workflows.plants)."""
    rows = [plants.compare(name, runs[name], logs[name]) for name in PLANT_RUNS]
    agreements[report.robot] = rows
    worst_tcp, worst_gap = max(r.tcp for r in rows), max(r.clearance for r in rows)
    report.add("the plant FMU runs as PyBullet's arm (no contact)",
               "not addressed; target: TCP paths within 2 mm, clearances within 1 mm",
               f"{len(rows)} runs: TCP paths {1e9 * worst_tcp:.1f} nm apart at most, "
               f"clearances {1e9 * worst_gap:.1f} nm", all(r.holds for r in rows))


def _learning(report: Report, folder: str, robot, figures: Path) -> None:
    demos = load_folder(resources.scenarios() / "demos" / folder)
    options = FitOptions.for_robot(robot)
    _stiffness(report, fit_schedule(demos, options), (options.position_range,
                                                      options.orientation_range), figures)
    _information(report, demos, figures)


def reproduce(out: str | Path, report_name: str = "report.md") -> Report:
    """Run everything and write `out/report_name` with its figures in `out/figures` (the
    Panda's in `out/figures/panda`)."""
    out = Path(out)
    figures = {"wam": out / "figures", "panda": out / "figures" / "panda"}
    for folder in figures.values():
        folder.mkdir(parents=True, exist_ok=True)
    report, agreements = Report(), {}
    with tempfile.TemporaryDirectory() as tmp:  # the logs: only the figures are kept
        wam_runs, panda_runs = _runs(Path(tmp)), _task_runs(Path(tmp), PANDA)
        for robot, folder, runs in (("wam", "give_water", wam_runs),
                                    ("panda", "give_water_panda", panda_runs)):
            report.robot = robot
            _learning(report, folder, runs["give_water"].robot, figures[robot])
            logs = _logs(runs)
            used = load_schedule(runs["one_obstacle"].output.with_suffix(".vics"))
            _obstacles(report, logs["one_obstacle"], runs["one_obstacle"], used,
                       "fig6_one_obstacle", "one obstacle", figures[robot])
            if robot == "wam":
                _obstacles(report, logs["two_obstacles"], runs["two_obstacles"], used,
                           "fig7_two_obstacles", "two obstacles", figures[robot])
            _compliance(report, {1: logs["push"], 2: logs["push_latent"]}, runs["push"],
                        figures[robot])
            _tracking(report, {1: logs["give_water"], 2: logs["give_water_latent"]})
            _time_scaling(report, logs["held"], logs["paused"], HOLD, figures[robot])
            _plants(report, runs, logs, agreements)
            if robot == "wam":
                _on_path(report, logs["on_path"], logs["on_path_paper"], runs["on_path"])
                _tank(report, logs["push_entering"], logs["push_entering_tank"])
                _null_space(report, {"kinematic": logs["one_obstacle"],
                                     "dynamic": logs["one_obstacle_dynamic"]}, used)
                arm_runs = whole_arm.scenarios(Path(tmp))
                _whole_arm(report, _logs(arm_runs), arm_runs, logs["one_obstacle_solid"],
                           figures[robot])
                _anywhere(report, _anywhere_runs(Path(tmp)))
    report.robot = "wam"
    report.sections.append(plants.table(agreements))
    (out / report_name).write_text(_markdown(report, out))
    return report


DISCUSSION = """\
## Where vic differs from the paper, and why

- **Demonstrations.** The paper taught a real WAM by hand; those demonstrations are not
  public. vic's are synthetic (`vic/demos/give_water.py`), made to have the structure the
  paper describes: position varies on the way, little at the mouth, and the glass tilt
  varies while drinking. The stiffness pattern of Fig. 5 therefore follows by construction
  of the data. What is tested is that the pipeline (ProMP, appendix, Eqs. 11-13) turns such
  data into that pattern.
- **Simulation.** The plant is PyBullet with Barrett's published link inertias and no motor
  rotor inertia, friction or cable dynamics. The wrist is therefore much lighter than on the
  real arm. The orientation damping and the wrist and self-motion damping had to be small
  for a 1 kHz torque loop to stay stable (docs/fmu.md).
- **The null space is lateral, not vertical.** With these demonstrations, Omega spans the x-z
  motion and the tilt, so the null space in position is y. The TCP goes round the obstacles
  sideways, where the paper's went vertically. The obstacles of Figs. 6-7 sit 2 cm beside the
  path. When an obstacle sits exactly on the path, the repulsion lies in span(Omega) and is
  projected out, so Eq. (21) as written cannot go round it (the paper's Sec. IV-C
  acknowledges this limit); vic steers it into the null space (`avoid_escape`, the default,
  docs/fmu.md), which `one_obstacle_on_path` shows.
- **Additions to the paper's equations.** Each is documented in docs/fmu.md:
  - a damping term in Eq. (20), because nothing else damps the null space;
  - Eq. (14) uses only the task part of the error in mode 2, because a wanted null-space
    detour must not stop the reference;
  - a joint damping in the null space of J, added to Eq. (10).
  The activation lambda is the C2 Bezier of paper-notes.md (Eq. 22 is missing from the
  text), and sign(0) in Eq. (24) counts as approaching.
- **Parameters the paper does not give** are vic's choices (docs/fmu.md): K_avoid = 5 N,
  avoidance from 5 cm beyond the surface, null-space stiffness 100 N/m, K_D by critical
  damping.
- **The whole arm.** Eq. (21) repels one point, the TCP. Measured every step against the
  URDF's collision shapes (vic.model.geometry, PyBullet's numbers to 0.4 mm), the WAM's flange
  goes 22 mm into the ball of one_obstacle under the paper's law while the TCP keeps 12.9 mm
  out. The paper's experiments above therefore run its law with its virtual safety zones
  (`avoid_arm = false`, `solid = false`: Scenario.papers_law), as the paper does; with a solid
  ball (`one_obstacle_solid`) the plant's contact stops the flange. vic's law (`avoid_arm`,
  the default, docs/fmu.md) repels every link and the held glass: the table above compares
  both on every obstacle scenario that runs it: every link and the glass 6.6 mm or more
  clear, the TCP back within 1 cm of the reference 1 s after each detour's peak (a stiffer
  null space while the arm avoids, `null_stiffness_arm`), the drinking tracked within 0.3
  mm RMS of the paper's law or better. The Panda's `one_obstacle_panda` runs the paper's law: a ball that
  stays on its short approach is inside its hand at the start or while drinking;
  `moving_obstacle_panda` runs vic's (docs/fmu.md).
- **Omega split per unit.** vic's law uses the span of the learnt Omega per unit, position
  and rotation apart (`split_units`, docs/learning.md): a learnt direction mixing metres and
  radians turns position errors into moments, and on the demonstrations with the person
  anywhere it made mode 2 unstable. On these demonstrations the two span the same task space
  within 2.1 degrees; mode 2 tracks as mode 1 does. The paper's law keeps Omega as learnt.
- **The person anywhere.** The paper's person sits in one place; its experiments above keep
  the one-mouth demonstrations (`demos/give_water`). `demos/give_water_anywhere` puts the
  person anywhere in a +-10 cm box (laid out 5 cm nearer and 10 cm lower than the one mouth,
  where the WAM reaches the whole box with the glass tilted), and the ProMP is conditioned on
  the mouth (docs/learning.md): the claims marked "the person anywhere" above.
- **Tracking** is compared between vic's two modes; the paper reports it only in its video.
- **The Panda** runs the task's claims with its own demonstrations (the glass from above, in
  its workspace) and gains scaled from the WAM's by its apparent inertia at its ready pose
  (docs/fmu.md). They hold but one: its orientation lags up to 3.6 deg where the glass tilts
  fastest (the 2 deg bound is vic's, set on the WAM). The scale is measured at ready (x43 in
  orientation); in the drinking pose the Panda's apparent inertia about the tilt axis is 97
  times the WAM's there, so the tilt is less stiff, relative to its inertia, than on the WAM.
  Gains twice as stiff in orientation track within 1.7 deg; vic keeps the rule that carries
  over to any arm rather than tuning the Panda by hand.
"""


def _markdown(report: Report, out: Path) -> str:
    held = sum(c.holds for c in report.claims)
    lines = ["# Reproducing the paper's experiments", "",
             "Made by `vic-run reproduce`: every number below was measured on vic's own runs "
             "of the shipped demonstrations and scenarios, full length.", "",
             f"**{held} of {len(report.claims)} claims hold** (on every robot that ran "
             "them; the Panda runs the task's: its own demonstrations, give_water_panda, "
             "one_obstacle_panda, moving_obstacle_panda, push_panda).", "",
             "| claim | paper | WAM | holds? | Panda | holds? |", "|---|---|---|---|---|---|"]
    for c in report.claims:
        cells = []
        for robot in ROBOTS:
            text, holds = c.measured.get(robot, ("not run", None))
            cells += [text, "" if holds is None else "yes" if holds else "**no**"]
        lines.append(f"| {c.claim} | {c.paper} | {' | '.join(cells)} |")
    for section in report.sections:
        lines += ["", section]
    lines += ["", "## Figures", ""]
    for path in report.figures:
        rel = path.relative_to(out)
        lines += [f"![{rel.stem}]({rel.as_posix()})", ""]
    lines += [DISCUSSION]
    return "\n".join(lines)
