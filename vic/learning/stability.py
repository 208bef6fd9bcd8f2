"""Kronander and Billard's sufficient condition for a varying stiffness and damping, checked
on a schedule, and a limit on dK/dt that makes a schedule meet it (docs/learning.md).

For M dde + D(t) de + K(t) e = 0 with a constant M, the origin is stable if there is an
alpha > 0 with, at every t,
    (i)  alpha M - D(t) negative definite, and
    (ii) dK/dt + alpha dD/dt - 2 alpha K(t) negative semi-definite
(Kronander & Billard, IEEE T-RO 32(5), 2016). Lowering the stiffness is always allowed;
raising it is capped at an exponential rate of about 2 alpha. The schedule's blocks
(position: M = m I, orientation: M = I_rot I) are separate systems, each with its own alpha.
Rates are finite differences between samples, taken at the midpoints.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vic.learning import stiffness

ALPHAS = 400  # values of alpha tried, geometric up to the largest (i) allows


@dataclass(frozen=True)
class Check:
    block: str  # "position" or "orientation"
    holds: bool
    alpha: float  # 1/s, the alpha with the smallest worst violation of (ii)
    alpha_max: float  # 1/s, (i) holds for alpha below it
    worst: float  # the largest eigenvalue of (ii) over the samples at alpha (<= 0: holds)
    violated: np.ndarray  # (k,) midpoint times where (ii) fails at alpha, s

    def text(self) -> str:
        if self.holds:
            return (f"{self.block}: holds with alpha = {self.alpha:.3g} 1/s (condition (i) up "
                    f"to {self.alpha_max:.3g} 1/s)")
        return (f"{self.block}: fails at {len(self.violated)} sample intervals ("
                f"{_spans(self.violated)}) with the best alpha = {self.alpha:.3g} 1/s; worst "
                f"eigenvalue of (ii) {self.worst:.3g}")


def _spans(times: np.ndarray, gap: float = 0.15) -> str:
    """Times as ranges, e.g. '0.15-0.85 s, 4.05 s'."""
    out, start = [], None
    for k, t in enumerate(times):
        start = t if start is None else start
        if k == len(times) - 1 or times[k + 1] - t > gap:
            out.append(f"{start:.2f} s" if t == start else f"{start:.2f}-{t:.2f} s")
            start = None
    return ", ".join(out)


def _rates(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(P-1, ...) midpoint values and rates of samples x (P, ...) at times t (P,)."""
    dt = np.diff(t).reshape(-1, *([1] * (x.ndim - 1)))
    return (x[1:] + x[:-1]) / 2, np.diff(x, axis=0) / dt


def condition(t, k, d, mass: float, alpha: float) -> np.ndarray:
    """(P-1,) largest eigenvalue of (ii) between samples, for (P, 3, 3) K and D ((i) is
    checked by the caller: alpha < lambda_min(D) / mass)."""
    k_mid, k_rate = _rates(t, k)
    _, d_rate = _rates(t, d)
    return np.linalg.eigvalsh(k_rate + alpha * d_rate - 2 * alpha * k_mid).max(axis=1)


def check(t, k, d, mass: float, block: str) -> Check:
    """The condition on one block: (P,) times, (P, 3, 3) stiffness and damping, and the
    block's mass M = mass I (kg, or kg m^2 for orientation)."""
    t = np.asarray(t, float)
    alpha_max = float(np.linalg.eigvalsh(d).min()) / mass  # (i): alpha m < lambda_min(D)
    alphas = alpha_max * np.geomspace(1e-4, 1 - 1e-9, ALPHAS)
    worst = np.array([condition(t, k, d, mass, a).max() for a in alphas])
    best = int(np.argmin(worst))
    alpha = float(alphas[best])
    mid = (t[1:] + t[:-1]) / 2
    violated = mid[condition(t, k, d, mass, alpha) > 0]
    return Check(block, bool(worst[best] <= 0), alpha, alpha_max, float(worst[best]), violated)


def limit_rate(t, k, mass: float, design_mass: float, zeta: float,
               alpha: float) -> tuple[np.ndarray, int]:
    """The stiffness (P, 3, 3) with each rise cut so that (ii) holds at `alpha` for the
    block's mass `mass`, the damping being K_D = 2 zeta sqrt(design_mass K)
    (vic.learning.stiffness.damping); and how many samples were cut. Each sample moves from
    the last one towards the schedule's by the largest share s in [0, 1] that meets (ii)
    (s = 0 always does: K is positive definite)."""
    t, out, cut = np.asarray(t, float), np.array(k, float), 0

    def holds(k0, k1, dt):
        pair = np.stack([k0, k1])
        return condition(np.array([0.0, dt]), pair, stiffness.damping(pair, design_mass, zeta),
                         mass, alpha)[0] <= 0
    for i in range(1, len(t)):
        dt, goal = t[i] - t[i - 1], np.array(k[i], float)
        if holds(out[i - 1], goal, dt):
            out[i] = goal
            continue
        lo, hi = 0.0, 1.0
        for _ in range(40):
            s = (lo + hi) / 2
            lo, hi = (s, hi) if holds(out[i - 1], out[i - 1] + s * (goal - out[i - 1]), dt) \
                else (lo, s)
        out[i] = out[i - 1] + lo * (goal - out[i - 1])
        cut += 1
    return out, cut


def schedule_checks(t, kp, kd, mass: float, inertia: float) -> list[Check]:
    """The condition on a schedule's position and orientation blocks ((P, 6, 6) gains)."""
    return [check(t, kp[:, b, b], kd[:, b, b], m, name) for name, b, m in
            (("position", slice(0, 3), mass), ("orientation", slice(3, 6), inertia))]
