"""Synthetic demonstrations of the give-water task (docs/learning.md).

The paper's demonstrations were kinesthetic teaching on a real WAM and are not public; these
are made up, seeded, to have the structure the paper describes:
  1. approach (phase 0 .. 0.4): from the start pose to the person's mouth, with large position
     variability on the way and small orientation variability; the person is somewhere else
     each time (GiveWater.mouth_region), so the approach ends somewhere else;
  2. drinking (0.4 .. 0.7): the glass held at the mouth (a few mm of position variability)
     and tilted towards the person about the base y axis; the tilt angle varies a lot;
  3. back-off (0.7 .. 1): back towards the start, position varying again.
On the WAM the tool z axis points forward (+x, towards the person), the glass held upright
across it; the person faces the robot along -x. On the Panda (PANDA_TASK) the hand points
down and holds the glass along its z axis, as a Panda grasps a glass from above, in the
Panda's workspace: its sixth joint bends one way only, and with the hand pointing forward
the task pressed that joint or the fifth against a limit (docs/learning.md). Durations
differ between demonstrations.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from vic import outputs
from vic.demos.trajectory import MOUTHS, Trajectory, save, save_mouths


@dataclass(frozen=True)
class GiveWater:
    """The task's geometry and variability (m, rad, s)."""

    start: tuple = (0.50, 0.0, 0.25)  # TCP at the start, base frame
    mouth: tuple = (0.55, 0.0, 0.50)  # the person's mouth, base frame: the region's centre
    # Half-widths of the box the person's mouth is in, each demonstration's drawn uniformly
    # in it (m, per base axis); 0: the same mouth every time
    mouth_region: tuple = (0.0, 0.0, 0.0)
    start_sd: tuple = (0.01, 0.003, 0.01)  # the robot brings itself to the start: small spread
    mouth_sd: float = 0.003
    via_sd: tuple = (0.06, 0.005, 0.06)  # spread of the path's mid-point, per axis
    orientation_sd: float = np.radians(1.0)  # spread of the orientation while moving
    tilt: float = np.radians(40.0)  # mean glass tilt while drinking
    tilt_sd: float = np.radians(10.0)
    duration: tuple = (9.0, 11.0)  # s, uniform
    rate: float = 50.0  # samples per second
    phases: tuple = (0.4, 0.7)  # approach ends, drinking ends
    # The tool's orientation at rest, as a rotation vector (base frame): the tool z axis points
    # forward (+x), towards the person, holding the glass upright.
    orientation: tuple = (0.0, np.pi / 2, 0.0)


def _min_jerk(u):
    return 10 * u**3 - 15 * u**4 + 6 * u**5


def _bump(u):
    """0 at both ends with zero slope, 1 in the middle."""
    return 16 * u**2 * (1 - u) ** 2


def demonstration(task: GiveWater, rng: np.random.Generator, source: str = "") -> Trajectory:
    """One demonstration drawn with `rng`."""
    duration = rng.uniform(*task.duration)
    t = np.arange(0.0, duration + 0.5 / task.rate, 1.0 / task.rate)
    s = t / t[-1]
    start = np.array(task.start) + rng.normal(0, task.start_sd)
    end = np.array(task.start) + rng.normal(0, 2 * np.array(task.start_sd))
    person = np.array(task.mouth, float)
    if any(task.mouth_region):  # (drawn only then: the same mouth keeps the sets it made)
        person += rng.uniform(-1, 1, 3) * np.array(task.mouth_region)
    mouth = person + rng.normal(0, task.mouth_sd, 3)  # where the glass is held: a few mm off
    via_in, via_out = (rng.normal(0, task.via_sd) for _ in range(2))
    wobble_in, wobble_out = (rng.normal(0, task.orientation_sd, 3) for _ in range(2))
    tilt = task.tilt + rng.normal(0, task.tilt_sd)
    a, b = task.phases

    position = np.empty((len(t), 3))
    rotvec = np.zeros((len(t), 3))
    for seg, lo, hi, p0, p1, via, wobble in (
        ("in", 0.0, a, start, mouth, via_in, wobble_in),
        ("out", b, 1.0, mouth, end, via_out, wobble_out),
    ):
        m = (s >= lo) & (s <= hi)
        u = (s[m] - lo) / (hi - lo)
        position[m] = p0 + _min_jerk(u)[:, None] * (p1 - p0) + _bump(u)[:, None] * via
        rotvec[m] = _bump(u)[:, None] * wobble
    m = (s > a) & (s < b)
    u = (s[m] - a) / (b - a)
    position[m] = mouth + _bump(u)[:, None] * rng.normal(0, task.mouth_sd / 2, 3)
    # While drinking only the tilt varies much; the other axes keep a small wobble.
    rotvec[m] = _bump(u)[:, None] * rng.normal(0, task.orientation_sd, 3)
    rotvec[m, 1] = tilt * np.sin(np.pi * u) ** 2

    # rotvec is a base-frame rotation applied to the rest orientation
    rotation = Rotation.from_rotvec(rotvec) * Rotation.from_rotvec(task.orientation)
    quat = rotation.as_quat(scalar_first=True)
    return Trajectory(t, position, quat, source=source, mouth=person)


# The Panda's: the person 0.5 m in front of the base, the glass from above (tool z down; the
# tilt about the base y axis still turns the glass's rim towards the person).
PANDA_TASK = GiveWater(start=(0.40, 0.0, 0.30), mouth=(0.50, 0.0, 0.50),
                       orientation=(np.pi, 0.0, 0.0))
TASKS = {"wam": GiveWater(), "panda": PANDA_TASK}  # by robot name
# The person anywhere in a +-10 cm box, on the WAM: the box 5 cm nearer and 10 cm lower than
# the shipped mouth, the start 5 cm lower, so that every corner is reached with the glass
# tilted (round the shipped mouth the far, high corners are out of reach and the +y side
# presses joint 5 at its limit) and the approach is long enough for r = 3 (docs/learning.md).
ANYWHERE = {"wam": GiveWater(start=(0.50, 0.0, 0.20), mouth=(0.50, 0.0, 0.40),
                             mouth_region=(0.1, 0.1, 0.1))}


def demonstrations(n: int = 20, seed: int = 0, task: GiveWater = GiveWater()) -> list[Trajectory]:
    """`n` demonstrations, the same for the same seed."""
    if n < 2:
        raise ValueError(f"need at least 2 demonstrations, got {n}")
    rng = np.random.default_rng(seed)
    return [demonstration(task, rng, source=f"give_water_{i:02d}.csv") for i in range(n)]


def write_set(folder: str | Path, n: int = 20, seed: int = 0,
              task: GiveWater = GiveWater()) -> list[Path]:
    """Write a demonstration set of `task` into `folder` (created if missing)."""
    folder = outputs.folder(folder, what="demonstrations' folder")
    demos = demonstrations(n, seed, task)
    return [*(save(d, folder / d.source) for d in demos), save_mouths(demos, folder / MOUTHS)]
