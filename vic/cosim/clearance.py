"""The whole arm's clearance from a scenario's obstacles, step by step, from the joint states
alone: every collision shape of the robot's URDF (and the held glass, with `[scene] glass`)
posed by forward kinematics and measured exactly against each obstacle sphere
(vic.model.geometry's numbers, the same as PyBullet's closest points to 0.4 mm). Any plant
gets it: it needs q, not the plant.

The summary's tally measures every step of a run, so the measuring is in C (clearance.c,
built once per machine into vic's cache as vic.cosim.loop's helper is): 5 to 7 times as
fast as vic.model.geometry's numpy, which stays the reference it is tested against.
"""

from __future__ import annotations

import ctypes
import functools
from ctypes import c_double, c_size_t, c_void_p

import numpy as np

from vic import resources
from vic.controller.export import CSources, build_binary
from vic.model.geometry import GLASS, HULL_MARGIN, Shape, Tree, collision_shapes, \
    count_collisions, glass, transform, tree
from vic.scenario import Scenario

CLEARANCE = CSources("vic_clearance", ("clearance.c",), (), (), wrapped=False)
KINDS = ("sphere", "capsule", "cylinder", "box", "hull")  # clearance.c's enum, in order


class _Arm(ctypes.Structure):
    _fields_ = [("n_joints", c_size_t), ("n_frames", c_size_t),
                *((f, c_void_p) for f in ("parent", "joint", "offset", "axis")),
                ("n_shapes", c_size_t),
                *((f, c_void_p) for f in ("frame", "kind", "pose", "size", "hull", "planes",
                                          "triangles", "bound")),
                ("hull_margin", c_double), ("frames", c_void_p)]


@functools.cache
def _measure():
    lib = ctypes.CDLL(str(build_binary(3, resources.path("vic.cosim"), CLEARANCE)))
    lib.clearance_measure.argtypes = [c_void_p, c_size_t, c_void_p, c_size_t, c_void_p,
                                      c_void_p, c_double, c_void_p, c_void_p]
    lib.clearance_measure.restype = None
    return lib.clearance_measure


def _transform(m: np.ndarray) -> np.ndarray:
    """(12,) clearance.c's transform of a (4, 4): R row-major, then the origin."""
    return np.concatenate([m[:3, :3].ravel(), m[:3, 3]])


@functools.lru_cache(maxsize=16)
def _geometry(robot, description: str) -> tuple[Tree, tuple[Shape, ...]]:
    """The robot's link tree and collision shapes, read once per URDF text (a sweep's runs
    would read them for each run: 2 ms)."""
    links = tree(description, robot.chain)
    return links, tuple(collision_shapes(description, links, str(robot.urdf)))


class ArmClearance:
    @classmethod
    def of(cls, scenario: Scenario) -> ArmClearance | None:
        """The scenario's, or None when there is nothing to measure (no obstacle, or a robot
        without collision shapes)."""
        clearance = cls(scenario) if scenario.obstacles else None
        return clearance if clearance is not None and clearance.shapes else None

    def __init__(self, scenario: Scenario):
        robot = scenario.robot
        self.links, shapes = _geometry(robot, robot.description)
        self.shapes = list(shapes)
        self.names = [s.link for s in self.shapes]  # the part each shape is of
        self._from_urdf = len(self.shapes)
        if scenario.glass is not None:
            self.shapes.append(glass(robot.tool_link, *scenario.glass))
            self.names.append(GLASS)
        self.radii = np.array([ob.radius for ob in scenario.obstacles])
        self.n_joints = len(robot.chain.revolute)
        links, *frames = _frames(self.links)
        shapes = _shapes(self.shapes, {name: f for f, name in enumerate(links)})
        self._work = np.empty((len(links), 12))
        self._arrays = (*frames, *shapes)  # kept alive: the C struct points into them
        self._arm = _Arm(self.n_joints, len(links), *(a.ctypes.data for a in frames),
                         len(self.shapes), *(a.ctypes.data for a in shapes), HULL_MARGIN,
                         self._work.ctypes.data)

    def c_measure(self) -> tuple[int, int]:
        """The addresses of clearance.c's clearance_measure and of this arm's struct, for C
        callers (vic/cosim/loop.c); valid while this object lives."""
        return (ctypes.cast(_measure(), c_void_p).value, ctypes.addressof(self._arm))

    def covers(self, description: str) -> bool:
        """Whether the measured shapes are every collision shape of the URDF text
        `description` (none hangs off a link outside the chain's tree)."""
        return self._from_urdf == count_collisions(description)

    def measure(self, q: np.ndarray, centres: np.ndarray,
                ceiling: float = np.inf) -> tuple[np.ndarray, np.ndarray]:
        """At joint angles q (n, N) with the obstacles' centres (n, k, 3): the arm's clearance
        (n, k) m (negative: inside) and the index into `names` of the closest part (n, k);
        a clearance of `ceiling` m or more is given as `ceiling` (part 0)."""
        q = np.ascontiguousarray(np.atleast_2d(q), float)
        centres = np.ascontiguousarray(centres, float)
        n, k = centres.shape[:2]
        if q.shape != (n, self.n_joints) or centres.shape != (n, k, 3) or k > len(self.radii):
            raise ValueError(f"q {q.shape} and centres {centres.shape}: expected (n, "
                             f"{self.n_joints}) and (n, k <= {len(self.radii)}, 3)")
        radii = np.ascontiguousarray(self.radii[:k])
        best, which = np.empty((n, k)), np.empty((n, k), np.int64)
        _measure()(ctypes.byref(self._arm), n, q.ctypes.data, k, centres.ctypes.data,
                   radii.ctypes.data, ceiling, best.ctypes.data, which.ctypes.data)
        return best, which


def _frames(links: Tree) -> tuple:
    """clearance.c's frames of a Tree, parents first: their names, then its arrays parent,
    joint, offset and axis (vic.model.geometry.link_poses's order and arithmetic)."""
    chain = links.chain
    names, parent, joint, offset, axis = [chain.root], [0], [-1], [np.zeros(12)], [np.zeros(3)]
    turned = 0
    for j in chain.joints:
        names.append(j.child)
        parent.append(names.index(j.parent))
        joint.append(turned if j.type == "revolute" else -1)
        turned += j.type == "revolute"
        offset.append(_transform(transform(j.origin)))
        axis.append(np.asarray(j.axis, float))
    for above, child, fixed in links.offsets:
        names.append(child)
        parent.append(names.index(above))
        joint.append(-1)
        offset.append(_transform(fixed))
        axis.append(np.zeros(3))
    return (names, np.array(parent, np.int64), np.array(joint, np.int64), np.array(offset),
            np.array(axis))


def _shapes(shapes: list[Shape], frame_of: dict[str, int]) -> tuple:
    """clearance.c's shape arrays: frame, kind, pose, size, hull, planes, triangles, bound."""
    frame, kind, pose, size, hull, bound = [], [], [], [], [], []
    planes, triangles = [np.zeros((0, 4))], [np.zeros((0, 12))]
    n_planes = n_triangles = 0
    for shape in shapes:
        frame.append(frame_of[shape.link])
        kind.append(KINDS.index(shape.kind))
        pose.append(_transform(shape.pose))
        size.append(np.pad(np.asarray(shape.size, float), (0, 3 - len(shape.size))))
        bound.append(_ball(shape))
        if shape.kind == "hull":
            vertices, simplices, equations = shape.hull
            a, b, c = (vertices[simplices[:, i]] for i in range(3))
            normal = np.cross(b - a, c - a)
            with np.errstate(invalid="ignore", divide="ignore"):  # a flat one: not a number
                normal /= np.linalg.norm(normal, axis=1, keepdims=True)
            hull.append((n_planes, len(equations), n_triangles, len(simplices)))
            planes.append(equations)
            triangles.append(np.hstack([a, b, c, normal]))
            n_planes, n_triangles = n_planes + len(equations), n_triangles + len(simplices)
        else:
            hull.append((0, 0, 0, 0))
    return (np.array(frame, np.int64), np.array(kind, np.int64), np.array(pose).reshape(-1, 12),
            np.array(size).reshape(-1, 3), np.array(hull, np.int64).reshape(-1, 4),
            np.ascontiguousarray(np.vstack(planes)), np.ascontiguousarray(np.vstack(triangles)),
            np.array(bound).reshape(-1, 4))


def _ball(shape: Shape) -> np.ndarray:
    """(4,) a ball holding the shape, in its frame: centre, radius (m). Its surface's distance
    from a point is at most the shape's signed distance (inside or out)."""
    if shape.kind == "sphere":
        return np.array([0.0, 0.0, 0.0, shape.size[0]])
    if shape.kind in ("capsule", "cylinder"):
        radius, half = shape.size
        return np.array([0.0, 0.0, 0.0, half + radius if shape.kind == "capsule"
                         else float(np.hypot(radius, half))])
    if shape.kind == "box":
        return np.array([0.0, 0.0, 0.0, float(np.linalg.norm(shape.size))])
    vertices = shape.hull[0]  # a hull: around its box's centre, grown by the margin
    centre = (vertices.min(axis=0) + vertices.max(axis=0)) / 2
    return np.array([*centre, float(np.linalg.norm(vertices - centre, axis=1).max())
                     + HULL_MARGIN])
