"""Read a serial kinematic chain (origins, axes, limits, inertials) from a URDF file.

Only what the symbolic model needs is read; PyBullet loads the same file for the plant, so
controller and plant share every number. Lengths in m, angles in rad, masses in kg,
inertias in kg m^2 about the centre of mass, expressed in the inertial frame.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vic.errors import InputError


class UrdfError(InputError):
    """A URDF file that cannot describe a serial chain; the message names file and element."""


@dataclass(frozen=True)
class Origin:
    xyz: np.ndarray  # (3,) m
    rpy: np.ndarray  # (3,) rad, URDF convention R = Rz(yaw) Ry(pitch) Rx(roll)


@dataclass(frozen=True)
class Inertial:
    origin: Origin
    mass: float
    inertia: np.ndarray  # (3, 3) symmetric, about the COM, in the inertial frame


@dataclass(frozen=True)
class Joint:
    name: str
    type: str  # "revolute" or "fixed"
    parent: str
    child: str
    origin: Origin
    axis: np.ndarray  # (3,) unit vector in the child frame
    lower: float = -np.inf
    upper: float = np.inf
    effort: float = np.inf  # peak torque, Nm


@dataclass(frozen=True)
class Chain:
    """Joints from the root link to the tip link, in order, with each child's inertial."""

    root: str
    joints: tuple[Joint, ...]
    inertials: dict[str, Inertial]

    @property
    def revolute(self) -> tuple[Joint, ...]:
        return tuple(j for j in self.joints if j.type == "revolute")


def parse_floats(text: str | None, n: int, where: str) -> np.ndarray:
    try:
        values = np.array([float(v) for v in (text or "").split()])
    except ValueError:
        values = np.array([])
    if values.shape != (n,):
        raise UrdfError(f"{where}: expected {n} numbers, got {text!r}")
    return values


def parse_origin(elem: ET.Element | None, where: str) -> Origin:
    if elem is None:
        return Origin(np.zeros(3), np.zeros(3))
    return Origin(
        parse_floats(elem.get("xyz", "0 0 0"), 3, f"{where} origin xyz"),
        parse_floats(elem.get("rpy", "0 0 0"), 3, f"{where} origin rpy"),
    )


def _inertial(link: ET.Element, where: str) -> Inertial:
    elem = link.find("inertial")
    if elem is None:
        raise UrdfError(f"{where}: no <inertial> (PyBullet would invent 1 kg)")
    mass, inertia = elem.find("mass"), elem.find("inertia")
    if mass is None or inertia is None:
        raise UrdfError(f"{where}: <inertial> needs <mass> and <inertia>")
    try:
        m = float(mass.get("value", ""))
        i = {k: float(inertia.get(k, "")) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    except ValueError as exc:
        raise UrdfError(f"{where}: bad number in <inertial>: {exc}") from None
    tensor = np.array(
        [[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]], [i["ixz"], i["iyz"], i["izz"]]]
    )
    moments = np.linalg.eigvalsh(tensor) if np.all(np.isfinite(tensor)) else np.array([np.nan])
    if not (np.isfinite(m) and m > 0):
        raise UrdfError(f"{where}: the mass must be > 0, got {m}")
    # principal moments >= 0 and each at most the sum of the others (PyBullet silently zeroes
    # an inertia that is not, and the plant would then differ from the model)
    if not (moments.min() >= 0 and 2 * moments.max() <= moments.sum() * (1 + 1e-9)):
        raise UrdfError(f"{where}: the inertia is not physically feasible (principal moments "
                        f"{', '.join(f'{v:.3g}' for v in moments)}: each must be >= 0 and at "
                        "most the sum of the other two)")
    return Inertial(parse_origin(elem.find("origin"), where), m, tensor)


def _joint(elem: ET.Element, where: str) -> Joint:
    kind = elem.get("type")
    if kind == "continuous":
        raise UrdfError(f"{where}: a continuous joint has no limits; vic needs a revolute "
                        "joint with <limit lower upper effort>")
    if kind not in ("revolute", "fixed"):
        raise UrdfError(f"{where}: joint type {kind!r} in the chain from base to tool is not "
                        "supported (revolute or fixed)")
    parent, child = elem.find("parent"), elem.find("child")
    if parent is None or child is None:
        raise UrdfError(f"{where}: needs <parent> and <child>")
    axis = np.array([0.0, 0.0, 0.0])
    limits = {}
    if kind == "revolute":
        axis_elem = elem.find("axis")
        axis = parse_floats(axis_elem.get("xyz") if axis_elem is not None else "1 0 0", 3, f"{where} axis")
        if np.linalg.norm(axis) == 0:
            raise UrdfError(f"{where}: zero axis")
        axis = axis / np.linalg.norm(axis)
        limit = elem.find("limit")
        if limit is None:
            raise UrdfError(f"{where}: a revolute joint needs <limit>")
        limits = {k: float(limit.get(k, "nan")) for k in ("lower", "upper", "effort")}
    return Joint(
        name=elem.get("name", "?"),
        type=kind,
        parent=parent.get("link", ""),
        child=child.get("link", ""),
        origin=parse_origin(elem.find("origin"), where),
        axis=axis,
        **limits,
    )


def read_chain(path: str | Path, tip: str, base: str | None = None) -> Chain:
    """Parse `path` and return the chain of joints from link `base` (default: the URDF's
    root) to link `tip`. Only the chain's joints and links are checked: joints after the
    tool or in other branches (a gripper's fingers) may be of any type."""
    path = Path(path)
    try:
        robot = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise UrdfError(f"{path}: cannot read URDF: {exc}") from None
    links = {link.get("name"): link for link in robot.iter("link")}
    by_child = {}
    for elem in robot.iter("joint"):
        child = elem.find("child")
        if child is not None:
            by_child[child.get("link", "")] = elem
    for name, what in ((tip, "tool"), (base, "base")):
        if name is not None and name not in links:
            raise UrdfError(f"{path}: no link named {name!r} (the {what} link)")
    path_up, links_up, link = [], [tip], tip  # the joints from the tip up to the root
    while link in by_child:
        path_up.append(by_child[link])
        parent = by_child[link].find("parent")
        link = parent.get("link", "") if parent is not None else ""
        links_up.append(link)
        if len(path_up) > len(by_child):
            raise UrdfError(f"{path}: the joints form a loop")
    if base is None:
        base = link
    elif base not in links_up:
        raise UrdfError(f"{path}: link {base!r} (the base) is not on the way from the root to "
                        f"{tip!r}")
    cut = links_up.index(base)
    for elem in path_up[cut:]:  # the base is the world frame: it must sit at the root's origin
        where = f"{path}: joint {elem.get('name')!r}"
        origin = parse_origin(elem.find("origin"), where)
        if elem.get("type") != "fixed" or np.abs([*origin.xyz, *origin.rpy]).max() > 1e-12:
            raise UrdfError(f"{where} above the base link {base!r} must be fixed at the origin "
                            "(vic's base frame is the world's)")
    joints = tuple(_joint(e, f"{path}: joint {e.get('name')!r}")
                   for e in reversed(path_up[:cut]))
    inertials = {j.child: _inertial(links[j.child], f"{path}: link {j.child!r}") for j in joints}
    return Chain(root=base, joints=joints, inertials=inertials)
