"""The arm's collision geometry and its distance from spheres, in numpy (docs/model.md).

The shapes are the URDF's <collision> elements of every link fixed to the controlled chain or
hanging off it (a gripper's fingers, a camera: their joints at 0, as the plant holds them)
and, optionally, a held glass. Each is posed by forward kinematics of the joint angles (the
URDF's joint origins and axes, as vic's CasADi model and PyBullet do) and measured by its
exact signed distance: a sphere, a capped cylinder (axis z), a box, a capsule and a mesh (its
convex hull grown by PyBullet's 1 mm collision margin, as the plant collides with it).
Negative distances are penetration depths.

Vectorised over steps: q (n, N) rad gives distances (n, k) m to k spheres.
"""

from __future__ import annotations

import struct
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vic.model.urdf import Chain, Origin, UrdfError, parse_floats, parse_origin

GLASS = "glass"  # the held glass's name, as a link's
HULL_MARGIN = 0.001  # m: PyBullet's collision margin around a convex hull


@dataclass(frozen=True)
class Shape:
    link: str  # the link it belongs to
    kind: str  # "sphere", "cylinder", "box", "capsule" or "hull"
    pose: np.ndarray  # (4, 4) in the link frame
    size: tuple  # sphere/capsule/cylinder: (radius[, half length]); box: half extents
    hull: tuple = ()  # "hull": (vertices (V, 3), triangles (T, 3) indices, planes (F, 4))


def transform(origin: Origin) -> np.ndarray:
    """(4, 4) of a URDF origin: translation xyz, rotation Rz(yaw) Ry(pitch) Rx(roll)."""
    (r, p, y), out = origin.rpy, np.eye(4)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    out[:3, :3] = [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                   [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                   [-sp, cp * sr, cp * cr]]
    out[:3, 3] = origin.xyz
    return out


def _rotate(rot: np.ndarray, axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """rot (n, 3, 3) times the rotations about the unit `axis` by `angles` (n,) (Rodrigues:
    R (1 + sin a K + (1 - cos a) K^2), the products with K as one matrix product each)."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    s, c = np.sin(angles)[:, None, None], np.cos(angles)[:, None, None]
    return rot + s * _times(rot, k) + (1 - c) * _times(rot, k @ k)


def _times(rot: np.ndarray, fixed: np.ndarray) -> np.ndarray:
    """rot (n, 3, 3) @ fixed (3, 3), as one (3n, 3) @ (3, 3) product."""
    return (rot.reshape(-1, 3) @ fixed).reshape(rot.shape)


def _offset(frame: tuple, fixed: np.ndarray) -> tuple:
    """A frame (R (n, 3, 3), p (n, 3)) composed with a fixed (4, 4) transform."""
    rot, pos = frame
    return _times(rot, fixed[:3, :3]), pos + (rot.reshape(-1, 3) @ fixed[:3, 3]).reshape(pos.shape)


@dataclass(frozen=True)
class Tree:
    """The links posed by the chain's angles: the chain, and the other links below its root
    with their fixed offsets from their parents (their joints at 0)."""

    chain: Chain
    offsets: tuple  # (parent, child, (4, 4)) in an order that poses parents first


def tree(description: str, chain: Chain) -> Tree:
    """The Tree of a URDF's text around `chain`."""
    joints = [j for j in ET.fromstring(description).iter("joint")
              if j.find("parent") is not None and j.find("child") is not None]
    posed, offsets = {chain.root, *(j.child for j in chain.joints)}, []
    grown = True
    while grown:
        grown = False
        for j in joints:
            parent, child = j.find("parent").get("link"), j.find("child").get("link")
            if parent in posed and child not in posed:
                offsets.append((parent, child, transform(parse_origin(j.find("origin"), "joint"))))
                posed.add(child)
                grown = True
    return Tree(chain, tuple(offsets))


def link_poses(links: Chain | Tree, q: np.ndarray) -> dict[str, tuple]:
    """Per link of a chain (its root included) or a Tree: its frame in the base frame at
    joint angles q (n, N), as (R (n, 3, 3), origin (n, 3))."""
    chain = links.chain if isinstance(links, Tree) else links
    q = np.atleast_2d(q)
    poses = {chain.root: (np.tile(np.eye(3), (len(q), 1, 1)), np.zeros((len(q), 3)))}
    k = 0
    for joint in chain.joints:
        rot, pos = _offset(poses[joint.parent], transform(joint.origin))
        if joint.type == "revolute":
            rot = _rotate(rot, joint.axis, q[:, k])
            k += 1
        poses[joint.child] = rot, pos
    for parent, child, offset in (links.offsets if isinstance(links, Tree) else ()):
        poses[child] = _offset(poses[parent], offset)
    return poses


def _mesh_vertices(path: Path, scale: np.ndarray, where: str) -> np.ndarray:
    """(V, 3) vertices of an OBJ or STL (binary or ASCII) file, scaled."""
    data = path.read_bytes()
    if path.suffix.lower() == ".obj":
        rows = [line.split()[1:4] for line in data.decode(errors="replace").splitlines()
                if line.startswith("v ")]
    elif path.suffix.lower() == ".stl":
        text = data[:5] == b"solid" and b"facet" in data[:1000]
        if text:
            rows = [line.split()[1:4] for line in data.decode(errors="replace").splitlines()
                    if line.strip().startswith("vertex")]
        else:
            count = struct.unpack_from("<I", data, 80)[0]
            rows = [struct.unpack_from("<3f", data, 84 + 50 * i + 12 + 12 * j)
                    for i in range(count) for j in range(3)]
    else:
        raise UrdfError(f"{where}: mesh {path.name!r}: vic measures clearance to OBJ and STL "
                        "meshes only")
    try:
        vertices = np.array(rows, float).reshape(-1, 3)
    except ValueError:
        raise UrdfError(f"{where}: mesh {path.name!r}: unreadable vertices") from None
    if len(vertices) < 4:
        raise UrdfError(f"{where}: mesh {path.name!r}: fewer than 4 vertices")
    return vertices * scale


def _hull(vertices: np.ndarray, where: str) -> tuple:
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(vertices)
    except QhullError:
        raise UrdfError(f"{where}: the mesh is flat (no convex hull)") from None
    return vertices, hull.simplices, hull.equations


def _shape(link: str, collision: ET.Element, where: str) -> Shape | None:
    pose = transform(parse_origin(collision.find("origin"), where))
    geometry = collision.find("geometry")
    shape = geometry[0] if geometry is not None and len(geometry) else None
    if shape is None:
        return None
    if shape.tag == "sphere":
        return Shape(link, "sphere", pose, (float(shape.get("radius", "0")),))
    if shape.tag in ("cylinder", "capsule"):
        return Shape(link, shape.tag, pose, (float(shape.get("radius", "0")),
                                             float(shape.get("length", "0")) / 2))
    if shape.tag == "box":
        return Shape(link, "box", pose, tuple(parse_floats(shape.get("size"), 3, where) / 2))
    if shape.tag == "mesh":
        filename = shape.get("filename", "")
        scale = parse_floats(shape.get("scale", "1 1 1"), 3, where)
        path = Path(filename.removeprefix("file://"))
        return Shape(link, "hull", pose, (), _hull(_mesh_vertices(path, scale, where), where))
    raise UrdfError(f"{where}: collision geometry <{shape.tag}> is not supported")


def collision_shapes(description: str, links: Tree, where: str = "URDF") -> list[Shape]:
    """The <collision> shapes of the links of a Tree, from a URDF's text whose mesh file
    names are absolute (vic.model.robots.Robot.description)."""
    elements = {link.get("name"): link for link in ET.fromstring(description).iter("link")}
    out = []
    names = [links.chain.root, *(j.child for j in links.chain.joints),
             *(child for _, child, _ in links.offsets)]
    for name in names:
        for collision in elements[name].findall("collision"):
            shape = _shape(name, collision, f"{where}: link {name!r}")
            if shape is not None:
                out.append(shape)
    return out


def count_collisions(description: str) -> int:
    """How many <collision> shapes (with a geometry) the URDF text has, on any link."""
    return sum(1 for link in ET.fromstring(description).iter("link")
               for collision in link.findall("collision")
               if collision.find("geometry") is not None and len(collision.find("geometry")))


def glass(tool_link: str, radius: float, height: float, offset: float, axis=(0, 0, 1)) -> Shape:
    """A glass held at the TCP: a cylinder `radius` by `height` (m), its centre `offset` m
    along the tool's z axis, its own axis `axis` (a unit vector in the tool frame)."""
    pose = np.eye(4)
    pose[:3, :3] = rotation_onto(np.asarray(axis, float))
    pose[2, 3] = offset
    return Shape(tool_link, "cylinder", pose, (radius, height / 2))


def rotation_onto(axis: np.ndarray) -> np.ndarray:
    """(3, 3) a rotation taking z onto the unit vector `axis` (the shortest one)."""
    z = np.array([0.0, 0.0, 1.0])
    v, c = np.cross(z, axis), float(z @ axis)
    if c < -1 + 1e-12:  # opposite: half a turn about x
        return np.diag([1.0, -1.0, -1.0])
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + k + k @ k / (1 + c)


def _signed_distance(shape: Shape, p: np.ndarray) -> np.ndarray:
    """(m,) signed distances of points p (m, 3), in the shape's frame, from its surface."""
    if shape.kind == "sphere":
        return np.linalg.norm(p, axis=1) - shape.size[0]
    if shape.kind == "capsule":
        radius, half = shape.size
        axial = np.column_stack([np.zeros((len(p), 2)), np.clip(p[:, 2], -half, half)])
        return np.linalg.norm(p - axial, axis=1) - radius
    if shape.kind in ("cylinder", "box"):
        if shape.kind == "cylinder":
            radius, half = shape.size
            excess = np.column_stack([np.hypot(p[:, 0], p[:, 1]) - radius, np.abs(p[:, 2]) - half])
        else:
            excess = np.abs(p) - np.array(shape.size)
        return np.linalg.norm(np.maximum(excess, 0), axis=1) + np.minimum(excess.max(axis=1), 0)
    return _hull_distance(shape.hull, p) - HULL_MARGIN


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(m, T) distances of points p (m, 3) from segments a -> b (T, 3)."""
    ab = b - a
    t = np.einsum("mtk,tk->mt", p[:, None] - a, ab) / np.maximum(np.sum(ab * ab, 1), 1e-30)
    closest = a + np.clip(t, 0, 1)[..., None] * ab
    return np.linalg.norm(p[:, None] - closest, axis=2)


def _hull_distance(hull: tuple, p: np.ndarray) -> np.ndarray:
    """Signed distance from a convex hull: inside, the largest face-plane distance (minus the
    depth to the nearest face); outside, the distance to the nearest triangle."""
    vertices, triangles, planes = hull
    plane = p @ planes[:, :3].T + planes[:, 3]  # (m, F), unit normals pointing out
    inside = plane.max(axis=1)
    a, b, c = (vertices[triangles[:, i]] for i in range(3))
    normal = np.cross(b - a, c - a)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    height = np.einsum("mtk,tk->mt", p[:, None] - a, normal)
    foot = p[:, None] - height[..., None] * normal  # (m, T, 3) the point's foot on each plane
    edges = [(a, b), (b, c), (c, a)]
    sides = [np.einsum("mtk,tk->mt", np.cross(v - u, foot - u), normal) for u, v in edges]
    in_triangle = (sides[0] >= 0) & (sides[1] >= 0) & (sides[2] >= 0)
    to_edges = np.minimum.reduce([_segment_distance(p, u, v) for u, v in edges])
    outside = np.where(in_triangle, np.abs(height), to_edges).min(axis=1)
    return np.where(inside > 0, outside, inside)


def distances(shapes: list[Shape], poses: dict[str, np.ndarray], centres: np.ndarray,
              radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The arm's clearance from k spheres at each of n steps: the smallest signed distance
    (n, k) m of any shape from each sphere's surface, and that shape's index (n, k).
    `poses` from link_poses; `centres` (n, k, 3) m; `radii` (k,) m."""
    n, k = centres.shape[:2]
    best, which = np.full((n, k), np.inf), np.zeros((n, k), int)
    for s, shape in enumerate(shapes):
        rot, pos = _offset(poses[shape.link], shape.pose)
        local = np.einsum("nji,nkj->nki", rot, centres - pos[:, None])
        d = _signed_distance(shape, local.reshape(-1, 3)).reshape(n, k) - radii
        closer = d < best
        best, which = np.where(closer, d, best), np.where(closer, s, which)
    return best, which


@dataclass(frozen=True)
class Capsule:
    """A capsule holding a shape: the points within `radius` of the segment a -> b (m, in
    the frame of chain link `link`)."""

    link: str
    a: np.ndarray  # (3,)
    b: np.ndarray  # (3,)
    radius: float


def _bounding_capsule(shape: Shape) -> tuple[np.ndarray, np.ndarray, float]:
    """(a, b, radius) in the shape's frame: a capsule that holds the shape."""
    if shape.kind == "sphere":
        return np.zeros(3), np.zeros(3), shape.size[0]
    if shape.kind in ("cylinder", "capsule"):
        radius, half = shape.size
        return np.array([0, 0, -half]), np.array([0, 0, half]), radius
    if shape.kind == "box":
        half = np.array(shape.size)
        axis = int(np.argmax(half))
        a = np.zeros(3)
        a[axis] = half[axis]
        return -a, a, float(np.hypot(*np.delete(half, axis)))
    vertices = shape.hull[0]  # a hull: along its principal axis
    centre = vertices.mean(axis=0)
    axis = np.linalg.svd(vertices - centre)[2][0]
    t = (vertices - centre) @ axis
    a, b = centre + t.min() * axis, centre + t.max() * axis
    off = vertices - centre - np.outer(t, axis)
    return a, b, float(np.linalg.norm(off, axis=1).max()) + HULL_MARGIN


def capsules(shapes: list[Shape], links: Tree) -> list[Capsule]:
    """A capsule per shape, in the frame of the chain link it moves with (a link hanging off
    the chain: its nearest chain ancestor's); shapes that never move (on the base, before the
    first joint) are left out."""
    chain = links.chain
    moving, fixed_to = set(), {}
    seen_joint = False
    for joint in chain.joints:
        seen_joint |= joint.type == "revolute"
        if seen_joint:
            moving.add(joint.child)
    offset = {name: np.eye(4) for name in moving}
    for parent, child, pose in links.offsets:
        if parent in offset:
            offset[child] = offset[parent] @ pose
            fixed_to[child] = fixed_to.get(parent, parent)
    out = []
    for shape in shapes:
        if shape.link not in offset:
            continue
        a, b, radius = _bounding_capsule(shape)
        frame = offset[shape.link] @ shape.pose
        out.append(Capsule(fixed_to.get(shape.link, shape.link),
                           frame[:3, :3] @ a + frame[:3, 3], frame[:3, :3] @ b + frame[:3, 3],
                           radius))
    return out
