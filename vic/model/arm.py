"""CasADi SX functions of a serial arm, built from its URDF (the WAM's: plant/wam7.urdf).

Conventions (docs/model.md): base frame = world frame, z up; q in rad (N,); the TCP is the
origin of the robot's tool link (the WAM's `wam_tool`, DH frame 7); quaternions are
(w, x, y, z); the geometric Jacobian is 6 x N with linear rows over angular rows, both in the
base frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from vic.model import robot
from vic.model.quaternion import (
    joint_turn,
    quat_from_rpy,
    quat_multiply,
    quat_rate_matrix,
    rotation_from_rpy,
)
from vic.model.urdf import Chain, read_chain


@dataclass(frozen=True)
class ArmModel:
    """Symbolic model of a serial arm. Each field is a casadi.Function of q (N,) unless noted."""

    chain: Chain
    tcp_pose: ca.Function  # q -> (position (3,) m, quaternion (4,) w,x,y,z)
    jacobian: ca.Function  # q -> J (6, N): [linear (m/rad); angular (1)]
    gravity: ca.Function  # q -> g (N,) Nm, the torque that holds the arm still
    mass_matrix: ca.Function  # q -> M (N, N) kg m^2
    quat_rate: ca.Function  # Q (4,) -> H (3, 4) of Eq. (30)
    link_frames: ca.Function  # q -> (7, L): per link of `chain.joints` (child order) its
    #                           origin (m) over its quaternion w,x,y,z, in the base frame

    @property
    def lower(self) -> np.ndarray:
        return np.array([j.lower for j in self.chain.revolute])

    @property
    def upper(self) -> np.ndarray:
        return np.array([j.upper for j in self.chain.revolute])

    @property
    def peak_torque(self) -> np.ndarray:
        return np.array([j.effort for j in self.chain.revolute])


def link_frames_of(chain: Chain, q: ca.SX):
    """Walk the chain; per child link its rotation, origin, quaternion, and the axes and
    origins of the joints so far (base frame)."""
    rot, pos, quat = ca.SX.eye(3), ca.SX.zeros(3), ca.SX([1, 0, 0, 0])
    axes, origins, frames, k = [], [], {}, 0
    for joint in chain.joints:
        pos = pos + rot @ joint.origin.xyz
        quat_origin = quat_from_rpy(joint.origin.rpy)
        rot = rot @ rotation_from_rpy(joint.origin.rpy)
        quat = quat_multiply(quat, quat_origin)
        if joint.type == "revolute":
            axes.append(rot @ joint.axis)
            origins.append(pos)
            turn, turn_quat = joint_turn(joint.axis, q[k])
            rot = rot @ turn
            quat = quat_multiply(quat, turn_quat)
            k += 1
        frames[joint.child] = (rot, pos, quat, list(axes), list(origins))
    return frames


def symmetric(a):
    """The symmetric matrix of square a's lower triangle: for an `a` symmetric in exact
    arithmetic whose upper entries are the same numbers computed otherwise (a product's
    factors swapped), which CasADi's common-subexpression elimination cannot tell."""
    n = a.shape[0]
    return ca.vertcat(*(ca.horzcat(*(a[max(i, j), min(i, j)] for j in range(n)))
                        for i in range(n)))


def build_model(urdf: str | Path = robot.URDF_PATH, tip: str = robot.TOOL_LINK,
                gravity=robot.GRAVITY, base: str | None = None) -> ArmModel:
    """Build the symbolic model of the chain from link `base` (default: the URDF's root) to
    link `tip`; links after `tip` are not part of it."""
    chain = read_chain(urdf, tip, base)
    n = len(chain.revolute)
    q = ca.SX.sym("q", n)
    frames = link_frames_of(chain, q)
    rot_tip, pos_tip, quat_tip, axes_tip, origins_tip = frames[tip]

    # column j: a_j x (p - o_j), the TCP's velocity from joint j turning at unit rate
    jac_lin = ca.horzcat(*(ca.cross(a, pos_tip - o) for a, o in zip(axes_tip, origins_tip)),
                         ca.SX.zeros(3, n - len(axes_tip)))
    jac_ang = ca.horzcat(*axes_tip, ca.SX.zeros(3, n - len(axes_tip)))

    g = ca.DM(gravity)
    # Per joint j, the composite of the links it moves (composite-rigid-body algorithm, base
    # frame, about the base origin): mass m_j, first moment h_j = sum m c, and rotational
    # inertia I_j = sum (R I R^T + m (c^T c 1 - c c^T)).
    # Summed from the tip down: the links just after joint j (before joint j + 1), then j's
    # composite = those plus joint j + 1's (O(N) sums, not O(N^2)).
    composite = [[0, ca.SX.zeros(3), ca.SX.zeros(3, 3)] for _ in range(n)]
    potential = 0  # V = -sum m g.c, g(q) = dV/dq (by reverse AD: it needs only c's height)
    for link, inertial in chain.inertials.items():
        rot, pos, _, axes, _ = frames[link]
        if not axes:
            continue  # fixed to the base: moved by no joint
        com = pos + rot @ inertial.origin.xyz
        potential -= inertial.mass * ca.dot(g, com)
        rot_in = rot @ rotation_from_rpy(inertial.origin.rpy)
        rotational = symmetric(rot_in @ inertial.inertia @ rot_in.T
                                + inertial.mass * (ca.dot(com, com) * ca.SX.eye(3) - com @ com.T))
        after = composite[len(axes) - 1]
        after[0] += inertial.mass
        after[1] += inertial.mass * com
        after[2] += rotational
    for j in reversed(range(n - 1)):
        composite[j] = [mine + theirs for mine, theirs in zip(composite[j], composite[j + 1])]
    # M_ij (i <= j) = a_i . (L_j - o_i x p_j): the angular momentum about joint i's origin o_i
    # of composite j turning at unit rate about joint j's axis a_j through o_j, with linear
    # momentum p_j = a_j x (h_j - m_j o_j) and angular momentum about the base origin
    # L_j = I_j a_j - h_j x (a_j x o_j).
    _, _, _, axes, origins = frames[tip]
    # With w_i = a_i x o_i: a_i . (o_i x p_j) = p_j . w_i, so M_ij = a_i . L_j - p_j . w_i.
    moments = [ca.cross(a, o) for a, o in zip(axes, origins)]
    mass = [[None] * n for _ in range(n)]
    for j in range(n):
        m_j, h_j, inertia_j = composite[j]
        a_j, o_j = axes[j], origins[j]
        momentum = ca.cross(a_j, h_j - m_j * o_j)
        angular = inertia_j @ a_j - ca.cross(h_j, moments[j])
        for i in range(j + 1):
            mass[i][j] = mass[j][i] = ca.dot(axes[i], angular) - ca.dot(momentum, moments[i])
    mass = ca.vertcat(*(ca.horzcat(*row) for row in mass))

    quat = ca.SX.sym("Q", 4)
    # Outputs are densified so the generated C writes every entry (column-major), not a
    # sparse pattern the caller would have to know.
    dense = ca.densify
    return ArmModel(
        chain=chain,
        tcp_pose=ca.Function("wam_tcp_pose", [q], [dense(pos_tip), dense(quat_tip)], ["q"], ["pos", "quat"]),
        jacobian=ca.Function("wam_jacobian", [q], [dense(ca.vertcat(jac_lin, jac_ang))], ["q"], ["J"]),
        gravity=ca.Function("wam_gravity", [q], [dense(ca.gradient(potential, q))], ["q"], ["g"]),
        mass_matrix=ca.Function("wam_mass_matrix", [q], [dense(mass)], ["q"], ["M"]),
        quat_rate=ca.Function("wam_quat_rate", [quat], [dense(quat_rate_matrix(quat))], ["Q"], ["H"]),
        link_frames=ca.Function("wam_link_frames", [q], [dense(ca.horzcat(*(
            ca.vertcat(pos, quat) for _, pos, quat, *_ in frames.values())))], ["q"], ["frames"]),
    )


def model_of(robot) -> ArmModel:
    """The symbolic model of a vic.model.robots.Robot: its chain from base to tool link."""
    return build_model(robot.urdf, robot.tool_link, base=robot.base_link)
