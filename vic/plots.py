"""Figures (PNG, matplotlib without a display)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from vic.learning.schedule import Schedule  # noqa: E402


def stiffness_norms(schedule: Schedule, out: str | Path) -> Path:
    """The paper's Fig. 5: Euclidean norm of each column of K_P over time,
    position (N/m) and orientation (Nm/rad) side by side."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8), constrained_layout=True)
    for ax, block, unit, title in ((axes[0], slice(0, 3), "N/m", "position"),
                                   (axes[1], slice(3, 6), "Nm/rad", "orientation")):
        norms = np.linalg.norm(schedule.kp[:, block, block], axis=1)
        for i, label in enumerate("xyz"):
            ax.plot(schedule.t, norms[:, i], label=f"column {label}")
        ax.set(title=f"K_P {title}", xlabel="t (s)", ylabel=f"column norm ({unit})")
        ax.grid(alpha=0.3)
        ax.legend()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return Path(out)
