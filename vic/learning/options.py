"""The options of a fit (vic.learning.fit), importable without the numerical libraries."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from vic.learning import stiffness


@dataclass(frozen=True)
class FitOptions:
    period: float = 0.1  # s, the schedule's sample time (paper: T = 0.1 s)
    n_basis: int = 25  # basis functions per DoF
    r: int | None = None  # latent dimension; None: the 95 % singular-value rule
    keep: float = 0.95  # information kept by the rule
    position_range: tuple = stiffness.POSITION_RANGE
    orientation_range: tuple = stiffness.ORIENTATION_RANGE
    scalar_samples: int = 0  # 0: linearised Eq. (28); > 0: the paper's sampling
    mass: float = 3.0  # kg, point mass for the position damping
    inertia: float = 0.0005  # kg m^2, for the orientation damping (see docs/learning.md)
    zeta: float = 1.0  # damping ratio
    # Kronander-Billard (vic.learning.stability): the block masses M the condition is checked
    # for (None: mass and inertia above), and whether to cut dK/dt so that it holds
    apparent_mass: float | None = None  # kg
    apparent_inertia: float | None = None  # kg m^2
    limit_stiffness_rate: bool = False
    # Conditioning on the person's mouth (vic.learning.conditioning): the ProMP's position
    # held at `mouth` (m, base frame) at `via_points` phases across `drinking` (the phases
    # the demonstrations drink in), each with standard deviation `mouth_sd` (m) per axis
    mouth: tuple | None = None
    mouth_sd: float = 0.002
    drinking: tuple = (0.4, 0.7)
    via_points: int = 7
    # Omega's position and rotation parts spanned apart (fit.split_units); False: Omega as
    # the paper learns it, its directions mixing metres and radians
    split_units: bool = True

    @classmethod
    def for_robot(cls, robot, **options) -> FitOptions:
        """The options for a vic.model.robots.Robot: the stiffness ranges of Eq. (12) and the
        damping design's mass and inertia scaled to it from the WAM's by its apparent
        inertia (vic.controller.gains); the other options as given."""
        from vic.controller.gains import scale

        s, wam = scale(robot), cls()
        return dataclasses.replace(
            cls(**options), position_range=tuple(s["pos"] * k for k in wam.position_range),
            orientation_range=tuple(s["ori"] * k for k in wam.orientation_range),
            mass=s["pos"] * wam.mass, inertia=s["ori"] * wam.inertia)

    def check_masses(self) -> tuple[float, float]:
        """The M of the position and orientation blocks in the stability condition."""
        return (self.apparent_mass or self.mass, self.apparent_inertia or self.inertia)
