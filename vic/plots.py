"""Figures (PNG, matplotlib without a display)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from vic import outputs
from vic.learning.schedule import Schedule


def _save(fig, path: Path, *inputs) -> None:
    with outputs.writing(path, inputs) as partial:
        fig.savefig(partial, dpi=120)


def stiffness_norms(schedules: dict[str, Schedule], out: str | Path) -> Path:
    """The paper's Fig. 5: Euclidean norm of each column of K_P over time, position (N/m)
    and orientation (Nm/rad) side by side; several schedules (label -> schedule) overlaid,
    solid, dashed, dotted."""
    fig = Figure(figsize=(11, 3.8), constrained_layout=True)
    axes = fig.subplots(1, 2)
    styles = ("-", "--", ":", "-.")
    for ax, block, unit, title in ((axes[0], slice(0, 3), "N/m", "position"),
                                   (axes[1], slice(3, 6), "Nm/rad", "orientation")):
        for k, (label, schedule) in enumerate(schedules.items()):
            norms = np.linalg.norm(schedule.kp[:, block, block], axis=1)
            for i, axis in enumerate("xyz"):
                name = f"column {axis}" + (f", {label}" if len(schedules) > 1 else "")
                ax.plot(schedule.t, norms[:, i], styles[k % len(styles)], color=f"C{i}",
                        label=name)
        ax.set(title=f"K_P {title}", xlabel="t (s)", ylabel=f"column norm ({unit})")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7 if len(schedules) > 1 else None)
    _save(fig, out)
    return Path(out)


def _obstacle_tracks(run) -> dict[str, tuple[np.ndarray, np.ndarray, float]]:
    """name -> (times (k,), centres (k, 3), radius) from the /obstacles updates."""
    tracks: dict[str, list] = {}
    for t, entities in run.obstacles:
        for name, (centre, radius) in entities.items():
            tracks.setdefault(name, []).append((t, centre, radius))
    return {name: (np.array([x[0] for x in v]), np.array([x[1] for x in v]), v[0][2])
            for name, v in tracks.items()}


def run_figures(run, folder: str | Path) -> list[Path]:
    """Write the figures of a run (vic.logs.reader.Run) into `folder`; return their paths."""
    folder = outputs.folder(folder)
    paths = []
    obstacles = _obstacle_tracks(run)

    if run.stiffness:
        fig = Figure(figsize=(11, 3.8), constrained_layout=True)
        axes = fig.subplots(1, 2)
        t = run.stiffness["time"]
        for ax, key, unit in ((axes[0], "position_column_norms", "N/m"),
                              (axes[1], "orientation_column_norms", "Nm/rad")):
            for i, label in enumerate("xyz"):
                ax.plot(t, run.stiffness[key][:, i], label=f"column {label}")
            ax.set(title=f"K_P {key.split('_')[0]} (Fig. 5)", xlabel="t (s)",
                   ylabel=f"column norm ({unit})")
            ax.grid(alpha=0.3)
            ax.legend()
        paths.append(folder / "stiffness.png")
        _save(fig, paths[-1], run.path)

    fig = Figure(figsize=(12, 4.5), constrained_layout=True)
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax3.plot(*run.ref_pos.T, "k-", lw=1, label="reference")
    ax3.plot(*run.ee_pos.T, "b-", lw=1, label="performed")
    u, v = np.mgrid[0:2 * np.pi:20j, 0:np.pi:10j]
    for name, (_, centres, radius) in obstacles.items():
        c = centres[len(centres) // 2]
        ax3.plot_wireframe(c[0] + radius * np.cos(u) * np.sin(v), c[1] + radius * np.sin(u) * np.sin(v),
                           c[2] + radius * np.cos(v), color="r", lw=0.4)
    ax3.set(xlabel="x (m)", ylabel="y (m)", zlabel="z (m)", title="TCP path (Figs. 6-7)")
    points = np.vstack([run.ref_pos, run.ee_pos])
    centre, half = points.mean(axis=0), max(np.ptp(points, axis=0).max() / 2, 0.05)
    ax3.set(xlim=(centre[0] - half, centre[0] + half), ylim=(centre[1] - half, centre[1] + half),
            zlim=(centre[2] - half, centre[2] + half))
    ax3.set_box_aspect((1, 1, 1))
    ax3.legend()
    for i, label in enumerate("xyz"):
        ax = fig.add_subplot(3, 2, 2 * i + 2)
        ax.plot(run.t, run.ref_pos[:, i], "k-", lw=1)
        ax.plot(run.t, run.ee_pos[:, i], "b-", lw=1)
        for name, (times, centres, radius) in obstacles.items():
            ax.fill_between(times, centres[:, i] - radius, centres[:, i] + radius, color="r",
                            alpha=0.2, lw=0)
        ax.set_ylabel(f"{label} (m)")
        ax.grid(alpha=0.3)
    ax.set_xlabel("t (s)")
    paths.append(folder / "path.png")
    _save(fig, paths[-1], run.path)

    if obstacles:
        fig = Figure(figsize=(8, 3.2), constrained_layout=True)
        ax = fig.subplots()
        for name, (times, centres, radius) in obstacles.items():
            ee = np.array([np.interp(times, run.t, run.ee_pos[:, i]) for i in range(3)]).T
            ax.plot(times, np.linalg.norm(ee - centres, axis=1) - radius, label=name)
        ax.axhline(0, color="r", lw=0.8)
        ax.set(xlabel="t (s)", ylabel="clearance (m)", title="TCP distance to the obstacle surface")
        ax.grid(alpha=0.3)
        ax.legend()
        paths.append(folder / "clearance.png")
        _save(fig, paths[-1], run.path)

    if "port_power" in run.controller:  # logs from before the energy tank have no such field
        fig = Figure(figsize=(8, 3.2), constrained_layout=True)
        ax = fig.subplots()
        dt = np.diff(run.t, prepend=run.t[0])
        ax.plot(run.t, np.cumsum(run.controller["port_power"] * dt),
                label="put in by the varying K_P (integral of port_power)")
        tank = np.asarray(run.controller["tank_energy"])
        if np.ptp(tank) > 0:  # passivity = 1
            ax.plot(run.t, tank, label="energy tank")
        ax.set(xlabel="t (s)", ylabel="energy (J)", title="Energy of the variable stiffness")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        paths.append(folder / "energy.png")
        _save(fig, paths[-1], run.path)

    fig = Figure(figsize=(8, 3.5), constrained_layout=True)
    ax = fig.subplots()
    for j in range(run.tau.shape[1]):
        ax.plot(run.t, run.tau[:, j], lw=0.8, label=f"J{j + 1}")
    ax.set(xlabel="t (s)", ylabel="torque (N m)", title="Applied joint torques")
    ax.grid(alpha=0.3)
    ax.legend(ncol=run.tau.shape[1], fontsize=7)
    paths.append(folder / "torques.png")
    _save(fig, paths[-1], run.path)
    return paths
