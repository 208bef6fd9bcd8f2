"""A sweep's figures (PNG): for each plotted metric, a line over one axis, or for two axes a
heat map (a grid) or a scatter (zip, random) coloured by the metric, with a line per value of
the second axis beside it. Failing runs are marked with a cross, runs with an error in grey.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from vic import outputs
from vic.sweeps.labels import Label, key_label, metric_label
from vic.sweeps.spec import Sweep


def _numeric(values) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def _positions(values, label: Label) -> tuple[np.ndarray, list, list]:
    """Plot coordinates of an axis's values (in the label's unit), and tick positions and
    labels for non-numbers."""
    if _numeric(values):
        return label.scale * np.array(values, float), [], []
    levels = list(dict.fromkeys(map(str, values)))
    return np.array([levels.index(str(v)) for v in values], float), list(range(len(levels))), \
        levels


def _file(metric: str) -> str:
    return re.sub(r"[^\w.-]+", "_", metric) + ".png"


def draw(sweep: Sweep, rows: list[dict], folder: Path) -> list[Path]:
    """The figures of the table's rows into `folder`; return their paths."""
    if not rows or len(sweep.plot_axes) == 0:
        return []
    base = sweep.points[0].scenario
    labels = {key: key_label(key, base) for key in sweep.plot_axes}
    paths = []
    for metric in sweep.plot_metrics:
        labels[metric] = metric_label(metric, sweep.metrics.signals)
        fig = Figure(figsize=(11, 4.2) if len(sweep.plot_axes) == 2 else (6.5, 4.2),
                     constrained_layout=True)
        if len(sweep.plot_axes) == 1:
            _line(fig.subplots(), sweep.plot_axes[0], None, metric, rows, labels)
        else:
            left, right = fig.subplots(1, 2)
            _map(fig, left, sweep, metric, rows, labels)
            _line(right, sweep.plot_axes[0], sweep.plot_axes[1], metric, rows, labels)
        fig.suptitle(f"{sweep.name}: {labels[metric].name}")
        paths.append(folder / _file(metric))
        with outputs.writing(paths[-1], [sweep.path]) as partial:
            fig.savefig(partial, dpi=110)
    return paths


def _group(value, label: Label) -> str:
    """A line's legend: the grouping axis's value in its unit."""
    shown = f"{label.scale * value:g}" if _numeric([value]) else str(value)
    return f"{label.name} = {shown}{f' {label.unit}' if label.unit and _numeric([value]) else ''}"


def _line(ax, x_key: str, group_key: str | None, metric: str, rows: list[dict],
          labels: dict[str, Label]) -> None:
    groups = {}
    for r in rows:
        groups.setdefault(_group(r[group_key], labels[group_key]) if group_key else "",
                          []).append(r)
    for label, members in groups.items():
        x, ticks, tick_labels = _positions([r[x_key] for r in members], labels[x_key])
        y = labels[metric].scale * np.array([r[metric] for r in members], float)
        order = np.argsort(x, kind="stable")
        ax.plot(x[order], y[order], marker="o", ms=3, label=label or None)
        bad = np.array([not r["passed"] for r in members])
        if bad.any():
            ax.plot(x[bad], y[bad], "x", color="red", ms=7)
        if ticks:
            ax.set_xticks(ticks, tick_labels)
    ax.set(xlabel=labels[x_key].text, ylabel=labels[metric].text)
    ax.grid(alpha=0.3)
    if group_key and len(groups) <= 12:
        ax.legend(fontsize=7)


def _map(fig, ax, sweep: Sweep, metric: str, rows: list[dict], labels: dict[str, Label]) -> None:
    x_key, y_key = sweep.plot_axes
    x, xt, xl = _positions([r[x_key] for r in rows], labels[x_key])
    y, yt, yl = _positions([r[y_key] for r in rows], labels[y_key])
    z = labels[metric].scale * np.array([r[metric] for r in rows], float)
    errors = np.array([bool(r["error"]) for r in rows])
    failed = np.array([not r["passed"] for r in rows]) & ~errors
    xs, ys = np.unique(x), np.unique(y)
    if sweep.combine == "grid" and len(xs) * len(ys) == len({(a, b) for a, b in zip(x, y)}):
        grid = np.full((len(ys), len(xs)), math.nan)
        for a, b, v in zip(x, y, z):
            grid[np.searchsorted(ys, b), np.searchsorted(xs, a)] = v
        image = ax.pcolormesh(_edges(xs), _edges(ys), np.ma.masked_invalid(grid),
                              cmap="viridis", shading="flat")
    else:
        image = ax.scatter(x, y, c=z, cmap="viridis", s=40)
    fig.colorbar(image, ax=ax, label=labels[metric].text)
    if failed.any():
        ax.plot(x[failed], y[failed], "x", color="red", ms=8, mew=2, label="failed")
    if errors.any():
        ax.plot(x[errors], y[errors], "s", color="grey", ms=6, label="error")
    if xt:
        ax.set_xticks(xt, xl)
    if yt:
        ax.set_yticks(yt, yl)
    ax.set(xlabel=labels[x_key].text, ylabel=labels[y_key].text)
    if failed.any() or errors.any():
        ax.legend(fontsize=7, loc="upper right")


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges around sorted centres (one centre: a unit cell)."""
    if len(centres) == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    mid = (centres[1:] + centres[:-1]) / 2
    return np.concatenate([[2 * centres[0] - mid[0]], mid, [2 * centres[-1] - mid[-1]]])
