"""The whole arm's clearance from a scenario's obstacles, step by step, from the joint states
alone: every collision shape of the robot's URDF (and the held glass, with `[scene] glass`)
posed by forward kinematics and measured exactly against each obstacle sphere
(vic.model.geometry; the same numbers as PyBullet's closest points, to 0.4 mm). Any plant
gets it: it needs q, not the plant."""

from __future__ import annotations

import numpy as np

from vic.model.geometry import GLASS, collision_shapes, distances, glass, link_poses, tree
from vic.scenario import Scenario


class ArmClearance:
    @classmethod
    def of(cls, scenario: Scenario) -> ArmClearance | None:
        """The scenario's, or None when there is nothing to measure (no obstacle, or a robot
        without collision shapes)."""
        clearance = cls(scenario) if scenario.obstacles else None
        return clearance if clearance is not None and clearance.shapes else None

    def __init__(self, scenario: Scenario):
        robot = scenario.robot
        self.links = tree(robot.description, robot.chain)
        self.shapes = collision_shapes(robot.description, self.links, str(robot.urdf))
        self.names = [s.link for s in self.shapes]  # the part each shape is of
        if scenario.glass is not None:
            self.shapes.append(glass(robot.tool_link, *scenario.glass))
            self.names.append(GLASS)
        self.radii = np.array([ob.radius for ob in scenario.obstacles])

    def measure(self, q: np.ndarray, centres: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """At joint angles q (n, N) with the obstacles' centres (n, k, 3): the arm's clearance
        (n, k) m (negative: inside) and the index into `names` of the closest part (n, k)."""
        return distances(self.shapes, link_poses(self.links, q), centres, self.radii)
