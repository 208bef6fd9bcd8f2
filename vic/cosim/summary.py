"""A run's summary (tracking, clearance, saturation), tallied from its rows a chunk at a time,
so a run keeps none of its rows."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vic.cosim.clearance import ArmClearance
from vic.cosim.row import layout
from vic.cosim.script import Script
from vic.scenario import Scenario


@dataclass
class Summary:
    scenario: str
    output: str
    stop_reason: str  # "completed", "interrupted" or the error
    steps: int
    duration: float  # s simulated
    wall_time: float  # s
    real_time_factor: float
    tracking_rms_pos: float  # m
    tracking_max_pos: float  # m
    tracking_rms_ori: float  # rad
    min_clearance: dict = field(default_factory=dict)  # obstacle -> m: the TCP's (distance - radius)
    min_arm_clearance: dict = field(default_factory=dict)  # obstacle -> m: the whole arm's
    arm_clearance_part: dict = field(default_factory=dict)  # obstacle -> the closest link (or glass)
    contact_steps: dict = field(default_factory=dict)  # solid obstacle -> steps the arm touched it
    peak_contact_force: dict = field(default_factory=dict)  # solid obstacle -> N
    saturated_steps: int = 0
    phase_end: float = 0.0  # s
    stiffness_energy: float = 0.0  # J, what the varying K_P put in: the sum of 1/2 e^T dK e
    mouth_outside: float = 0.0  # m, how far the conditioned-on mouth is from the demonstrated
    # While drinking (the reference's phase in DRINKING of its duration; with [scene] mouth):
    # the TCP's distance from the mouth, mean and max (m), and the position stiffness K_P's
    # smallest eigenvalue, mean (N/m); None without a mouth
    drinking_error_mean: float | None = None
    drinking_error_max: float | None = None
    drinking_stiffness: float | None = None
    plant: str = "pybullet"  # the plant it ran on (vic.scenario.PLANTS)

    def text(self) -> str:
        lines = [f"scenario        {self.scenario}",
                 f"log             {self.output}",
                 f"stopped         {self.stop_reason}",
                 f"simulated       {self.duration:.3f} s in {self.steps} steps",
                 *(["plant           the plant FMU (no contact: the obstacles are ghost "
                    "spheres, the head is not there)"] if self.plant == "fmu" else []),
                 f"wall time       {self.wall_time:.2f} s (real-time factor {self.real_time_factor:.1f})",
                 f"tracking        position RMS {1e3 * self.tracking_rms_pos:.2f} mm, max "
                 f"{1e3 * self.tracking_max_pos:.2f} mm; orientation RMS "
                 f"{np.degrees(self.tracking_rms_ori):.2f} deg",
                 f"reference phase {self.phase_end:.3f} s at the end"]
        for name, clearance in self.min_clearance.items():
            arm = ""
            if name in self.min_arm_clearance:
                arm = (f", arm {1e3 * self.min_arm_clearance[name]:.1f} mm "
                       f"({self.arm_clearance_part[name]})")
            lines.append(f"obstacle {name:<7} minimum clearance TCP {1e3 * clearance:.1f} mm{arm}")
            if self.contact_steps.get(name):
                lines.append(f"obstacle {name:<7} touched by the arm in "
                             f"{self.contact_steps[name]} steps, peak force "
                             f"{self.peak_contact_force[name]:.1f} N")
            elif self.min_arm_clearance.get(name, 0.0) < 0:
                lines.append(f"obstacle {name:<7} the arm went inside it")
        if self.mouth_outside > 0:
            lines.append(f"mouth           {1e3 * self.mouth_outside:.1f} mm outside the mouths "
                         "the demonstrations were made for: conditioned there all the same, "
                         "the reference extrapolated")
        if self.drinking_error_mean is not None:
            lines.append(f"drinking        TCP {1e3 * self.drinking_error_mean:.1f} mm from the mouth "
                         f"on average, {1e3 * self.drinking_error_max:.1f} mm at most; position "
                         f"stiffness {self.drinking_stiffness:.0f} N/m (smallest eigenvalue)")
        lines.append(f"saturation      {self.saturated_steps} steps")
        lines.append(f"varying K_P     put in {self.stiffness_energy:.4g} J (1/2 e^T dK e, summed)")
        return "\n".join(lines)


def orientation_error(quat: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """(n, 3) the law's orientation error 2 s vec(Q_d Q^-1) (vic.model.quaternion.pose_error),
    s the sign of the product's scalar part, for (n, 4) unit quaternions w, x, y, z."""
    w1, x1, y1, z1 = ref.T
    w2, x2, y2, z2 = quat[:, 0], -quat[:, 1], -quat[:, 2], -quat[:, 3]  # the inverse
    w = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
    v = np.column_stack([w1 * x2 + w2 * x1 + y1 * z2 - z1 * y2,  # w1 v2 + w2 v1 + v1 x v2
                         w1 * y2 + w2 * y1 + z1 * x2 - x1 * z2,
                         w1 * z2 + w2 * z1 + x1 * y2 - y1 * x2])
    return np.where(w < 0, -2.0, 2.0)[:, None] * v


# The middle of the demonstrations' drinking (phases 0.4 to 0.7 of the reference), past the
# arrival at the mouth and before the back-off: where "while drinking" is measured
DRINKING = (0.45, 0.65)


class Tally:
    """The summary's numbers, gathered from rows (vic.cosim.row) a chunk at a time;
    `reference` is the reference's duration (s), for the drinking window, and
    `mouth_outside` (m) the summary's (vic.cosim.runner.Setup.tally gives both)."""

    def __init__(self, scenario: Scenario, script: Script, reference: float | None = None,
                 mouth_outside: float = 0.0):
        self.scenario, self.script, self.mouth_outside = scenario, script, mouth_outside
        self.drinking = None if scenario.mouth is None or reference is None else \
            tuple(f * reference for f in DRINKING)
        self.drink_n, self.drink_sum, self.drink_max, self.drink_k = 0, 0.0, 0.0, 0.0
        self.row = layout(len(scenario.robot.joint_names))
        self.steps, self.sq_pos, self.sq_ori, self.max_pos, self.phase = 0, 0.0, 0.0, 0.0, 0.0
        self.saturated = 0
        self.clearance: dict[str, float] = {}
        self.arm = ArmClearance.of(scenario)
        self.arm_clearance: dict[str, tuple[float, str]] = {}  # obstacle -> (m, part)
        solid = [ob.name for ob in scenario.obstacles if ob.solid]
        self.contacts, self.peak = dict.fromkeys(solid, 0), dict.fromkeys(solid, 0.0)
        self.energy, self.last_k = 0.0, None  # J; the last row's K_P blocks (18,)
        self.stiffness = np.r_[self.row["stiffness_pos"], self.row["stiffness_ori"]]

    def add(self, start: int, rows: np.ndarray) -> None:
        """Rows (n, width) of steps start .. start + n - 1."""
        row = self.row
        ee = rows[:, row["ee_pos"]]
        err = np.linalg.norm(ee - rows[:, row["ref_pos"]], axis=1)
        dots = np.abs(np.sum(rows[:, row["ee_quat"]] * rows[:, row["ref_quat"]], axis=1))
        self.sq_pos += float(np.sum(err**2))
        self.sq_ori += float(np.sum((2 * np.arccos(np.minimum(dots, 1.0)))**2))
        self.max_pos = max(self.max_pos, float(err.max()))
        self.saturated += int(np.count_nonzero(rows[:, row["saturated"]]))
        if self.scenario.obstacles:
            obstacles = self.scenario.obstacles
            centres, active, _ = self.script.steps(start, start + len(rows))
            centres, active = centres[:, :len(obstacles)], active[:, :len(obstacles)]
            if self.arm is not None:  # exact below the farthest minimum so far: all it needs
                ceiling = max(self.arm_clearance.get(ob.name, (np.inf,))[0] for ob in obstacles)
                arm, part = self.arm.measure(rows[:, row["q"]], centres, ceiling)
            force = rows[:, row["contact"]]
            for i, ob in enumerate(obstacles):
                if ob.solid:
                    self.contacts[ob.name] += int(np.count_nonzero(force[:, i] > 0))
                    self.peak[ob.name] = max(self.peak[ob.name], float(force[:, i].max()))
                mask = active[:, i]
                if mask.any():
                    d = float(np.min(np.linalg.norm(ee[mask] - centres[mask, i], axis=1))) - ob.radius
                    self.clearance[ob.name] = min(self.clearance.get(ob.name, np.inf), d)
                if mask.any() and self.arm is not None:
                    k = np.flatnonzero(mask)[np.argmin(arm[mask, i])]
                    if arm[k, i] < self.arm_clearance.get(ob.name, (np.inf,))[0]:
                        self.arm_clearance[ob.name] = (float(arm[k, i]),
                                                       self.arm.names[part[k, i]])
        self.energy += self._stiffness_energy(rows)
        if self.drinking is not None:
            self._add_drinking(start, rows)
        self.steps += len(rows)
        self.phase = float(rows[-1, row["phase"].start])

    def _add_drinking(self, start: int, rows: np.ndarray) -> None:
        """The drinking rows' distance from the mouth (moving with [scene] mouth_waypoints)
        and their position stiffness."""
        row, (lo, hi) = self.row, self.drinking
        phase = rows[:, row["phase"].start]
        mask = (phase >= lo) & (phase <= hi)
        if not mask.any():
            return
        moving = self.script.mouth(start, start + len(rows))
        mouth = self.scenario.mouth if moving is None else moving[mask]
        off = np.linalg.norm(rows[mask][:, row["ee_pos"]] - mouth, axis=1)
        k = np.linalg.eigvalsh(rows[mask][:, row["stiffness_pos"]].reshape(-1, 3, 3))[:, 0]
        self.drink_n += int(mask.sum())
        self.drink_sum += float(off.sum())
        self.drink_max = max(self.drink_max, float(off.max()))
        self.drink_k += float(k.sum())

    def _stiffness_energy(self, rows: np.ndarray) -> float:
        """The sum over the rows of 1/2 e^T (K_k - K_k-1) e_k: the energy a changing stiffness
        puts into its spring at the pose error e_k (position and orientation blocks)."""
        row = self.row
        k = rows[:, self.stiffness]  # (n, 18): both 3 x 3 blocks
        change = np.diff(k, axis=0, prepend=k[:1] if self.last_k is None else self.last_k[None])
        self.last_k = k[-1].copy()
        e = np.hstack([rows[:, row["ref_pos"]] - rows[:, row["ee_pos"]],
                       orientation_error(rows[:, row["ee_quat"]], rows[:, row["ref_quat"]])])
        e = e.reshape(-1, 2, 3)
        return float(0.5 * np.einsum("nbi,nbij,nbj->", e, change.reshape(-1, 2, 3, 3), e))

    def summary(self, output: Path, reason: str, wall: float) -> Summary:
        scenario, n = self.scenario, max(self.steps, 1)
        duration = self.steps * scenario.step
        return Summary(
            scenario=str(scenario.path), output=str(output), stop_reason=reason,
            steps=self.steps, duration=duration, wall_time=wall,
            real_time_factor=duration / wall if wall > 0 else 0.0,
            tracking_rms_pos=float(np.sqrt(self.sq_pos / n)), tracking_max_pos=self.max_pos,
            tracking_rms_ori=float(np.sqrt(self.sq_ori / n)),
            min_clearance={ob.name: self.clearance[ob.name] for ob in scenario.obstacles
                           if ob.name in self.clearance},
            min_arm_clearance={name: d for name, (d, _) in self.arm_clearance.items()},
            arm_clearance_part={name: part for name, (_, part) in self.arm_clearance.items()},
            contact_steps=dict(self.contacts), peak_contact_force=dict(self.peak),
            saturated_steps=self.saturated, phase_end=self.phase, stiffness_energy=self.energy,
            mouth_outside=self.mouth_outside, plant=scenario.plant, **self._drinking())

    def _drinking(self) -> dict:
        if not self.drink_n:
            return {}
        return {"drinking_error_mean": self.drink_sum / self.drink_n,
                "drinking_error_max": self.drink_max,
                "drinking_stiffness": self.drink_k / self.drink_n}
