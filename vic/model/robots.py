"""The shipped robots as data: a URDF, the links that bound the controlled chain, and the
poses and damping vic uses with it (docs/model.md says where every number comes from).
Angles in rad, damping in N m s/rad."""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from vic import resources
from vic.model.urdf import Chain, UrdfError, read_chain

MIN_JOINTS = 6  # revolute joints: a 6-D task space needs them


@dataclass(frozen=True)
class Robot:
    name: str
    title: str  # what it is, for people: "Barrett WAM"
    urdf: Path
    base_link: str
    tool_link: str  # the TCP: the controlled frame
    ready: tuple[float, ...]  # the IK seed near the task's start
    home: tuple[float, ...]
    joint_damping: float  # viscous friction the plant applies at each joint
    source: str  # where its numbers come from
    packages: tuple[Path, ...] = ()  # folders holding the packages its meshes name
    # Eq. (10)'s wrist term, 0-based joints (a, c, b): a and b line up when c is at 0; None:
    # no such singularity in the workspace
    wrist: tuple[int, int, int] | None = None

    @cached_property
    def description(self) -> str:
        """The URDF's text, its meshes' files resolved (vic.model.meshes); UrdfError naming
        a mesh that cannot be found."""
        from vic.model.meshes import resolved_text

        return resolved_text(self.urdf, self.packages)

    @cached_property
    def chain(self) -> Chain:
        """The controlled chain from the base to the tool link; UrdfError if it has fewer
        than MIN_JOINTS revolute joints (a task space of 6 needs them)."""
        chain = read_chain(self.urdf, self.tool_link, self.base_link)
        if len(chain.revolute) < MIN_JOINTS:
            raise UrdfError(f"{self.urdf}: {len(chain.revolute)} revolute joints from "
                            f"{self.base_link!r} to {self.tool_link!r}; vic needs at least "
                            f"{MIN_JOINTS}")
        return chain

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.chain.revolute)

    @property
    def torque_limits(self) -> np.ndarray:
        """(N,) N m, the URDF's efforts."""
        return np.array([j.effort for j in self.chain.revolute])

    @property
    def reach(self) -> float:
        """m, an upper bound of the TCP's distance from the first joint (reach_of)."""
        return reach_of(self.chain)


def reach_of(chain) -> float:
    """m, an upper bound of the tip's distance from a chain's first joint: the lengths of
    the joint offsets after it, added up."""
    first = next(k for k, j in enumerate(chain.joints) if j.type == "revolute")
    return float(sum(np.linalg.norm(j.origin.xyz) for j in chain.joints[first + 1:]))


TOOL_FRAME = "vic_tcp"  # the link a tool offset adds


def with_tool_offset(robot: Robot, xyz, rpy=(0.0, 0.0, 0.0)) -> Robot:
    """`robot` with its TCP moved by a fixed offset from its tool link: `xyz` (m) and `rpy`
    (rad) in the tool link's frame, as a URDF fixed joint's origin. The URDF (its meshes
    resolved) gains a massless link TOOL_FRAME at the offset, written once into vic's cache."""
    import hashlib
    import xml.etree.ElementTree as ET

    from vic import cache

    root = ET.fromstring(robot.description)
    ET.SubElement(ET.SubElement(ET.SubElement(root, "link", name=TOOL_FRAME), "inertial"),
                  "mass", value="0.000001")
    inertial = root[-1].find("inertial")
    ET.SubElement(inertial, "inertia", ixx="1e-12", ixy="0", ixz="0", iyy="1e-12", iyz="0",
                  izz="1e-12")
    joint = ET.SubElement(root, "joint", name=f"{TOOL_FRAME}_joint", type="fixed")
    ET.SubElement(joint, "parent", link=robot.tool_link)
    ET.SubElement(joint, "child", link=TOOL_FRAME)
    ET.SubElement(joint, "origin", xyz=" ".join(repr(float(v)) for v in xyz),
                  rpy=" ".join(repr(float(v)) for v in rpy))
    ET.indent(root)
    text = ET.tostring(root, encoding="unicode") + "\n"
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    path = cache.folder("robots") / f"{robot.urdf.stem}-tcp-{digest}.urdf"
    if not path.exists():
        partial = path.with_name(path.name + f".{os.getpid()}.partial")
        partial.write_text(text)
        partial.replace(path)
    return dataclasses.replace(robot, urdf=path, tool_link=TOOL_FRAME, packages=())


# WAM: ready is a posture near the start of the give-water task (tool forward, elbow bent,
# wrist clear of its singularity); home is Barrett's "Standard" home (0, -1.9, 0, 3.14, 0, 0,
# 0) with J4 clamped to the manual's 3.1 rad limit (wrist-singular: theta_6 = 0).
WAM = Robot(
    name="wam", title="Barrett WAM", urdf=resources.urdf("wam7.urdf"), base_link="wam_base",
    tool_link="wam_tool",
    ready=(0.0, 0.4, 0.0, 2.2, 0.0, -1.0, 0.0), home=(0.0, -1.9, 0.0, 3.1, 0.0, 0.0, 0.0),
    joint_damping=0.0, wrist=(4, 5, 6),
    source="Barrett WAM: Barrett's DH table and libbarrett's inertial specifications (2008)")

# Panda: ready and home are Franka's "ready" pose (elbow up, hand down, flange square). No
# wrist term: its J5 and J7 are parallel at J6 = 0 but 88 mm apart, so they never line up.
PANDA = Robot(
    name="panda", title="Franka Emika Panda", urdf=resources.urdf("panda.urdf"), base_link="panda_link0",
    tool_link="panda_tcp",
    ready=(0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4),
    home=(0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4),
    joint_damping=0.0,
    source="Franka Emika Panda: Franka's modified DH table and limits; dynamics identified "
           "by Gaz et al., RA-L 2019; the hand a rigid body")

SHIPPED = {r.name: r for r in (WAM, PANDA)}
