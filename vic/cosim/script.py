"""A scenario's scripted world, step by step: where the obstacles are, which are active, and
when the reference is paused (docs/scenarios.md). Computed for a range of steps at a time,
so a run keeps no per-step array of its whole length."""

from __future__ import annotations

import numpy as np

from vic.controller.contract import N_OBSTACLES
from vic.scenario import Scenario


class Script:
    def __init__(self, scenario: Scenario):
        self.step = scenario.step
        self.obstacles = scenario.obstacles
        self.pauses = scenario.pauses
        self.pushes = scenario.pushes
        self.radii = np.full(N_OBSTACLES, 0.05)  # m; the unused slots are never active
        self.radii[:len(self.obstacles)] = [ob.radius for ob in self.obstacles]
        self.mouth_waypoints = None  # (K, 4) t, x, y, z: [scene] mouth until the first
        w = scenario.mouth_waypoints
        if scenario.mouth is not None and w is not None:
            self.mouth_waypoints = w if w[0, 0] <= 0 else np.vstack([[0.0, *scenario.mouth], w])

    def mouth(self, start: int, stop: int) -> np.ndarray | None:
        """The mouth (n, 3) m at steps start <= k < stop, or None if it does not move."""
        if self.mouth_waypoints is None:
            return None
        t, w = np.arange(start, stop) * self.step, self.mouth_waypoints
        return np.column_stack([np.interp(t, w[:, 0], w[:, k]) for k in (1, 2, 3)])

    def wrench(self, start: int, stop: int) -> np.ndarray | None:
        """The pushes' force and moment (n, 6) N and N m at steps start <= k < stop, summed
        in the scenario's order (each acts while start <= t < start + duration), or None
        without pushes. For the plant FMU, where every push is at the TCP."""
        if not self.pushes:
            return None
        t = np.arange(start, stop) * self.step
        out = np.zeros((len(t), 6))
        for p in self.pushes:
            out[(p.start <= t) & (t < p.start + p.duration)] += np.concatenate([p.force,
                                                                                  p.torque])
        return out

    def steps(self, start: int, stop: int):
        """For steps start <= k < stop: obstacle centres (n, N_OBSTACLES, 3) m, active flags
        (n, N_OBSTACLES) and pause flags (n,)."""
        t = np.arange(start, stop) * self.step
        centres = np.zeros((len(t), N_OBSTACLES, 3))
        active = np.zeros((len(t), N_OBSTACLES), bool)
        for k, ob in enumerate(self.obstacles):
            for axis in range(3):
                centres[:, k, axis] = np.interp(t, ob.waypoints[:, 0], ob.waypoints[:, axis + 1])
            active[:, k] = (t >= ob.appear) & (t < ob.disappear)
        paused = np.zeros(len(t), bool)
        for p in self.pauses:
            paused |= (t >= p.start) & (t < p.start + p.duration)
        return centres, active, paused

    def steps_and_changes(self, start: int, stop: int):
        """`steps`, and (n,) bool: at step k a pause or activity flag differs from step k - 1
        (or k = 0), from one evaluation of the script."""
        lead = 1 if start > 0 else 0
        centres, active, paused = self.steps(start - lead, stop)
        flags = np.column_stack([paused, active])
        changed = np.ones(len(flags), bool)
        changed[1:] = np.any(flags[1:] != flags[:-1], axis=1)
        return centres[lead:], active[lead:], paused[lead:], changed[lead:]
