"""Quaternion and rotation building blocks for CasADi expressions.

Quaternions are unit, scalar first: Q = (eta, eps_x, eps_y, eps_z) = (w, x, y, z), Hamilton
product, and Q rotates a frame's vectors into its parent: v_parent = R(Q) v_child.
Every function takes and returns casadi SX/MX (numbers are promoted).
"""

from __future__ import annotations

import casadi as ca
import numpy as np


def quat_multiply(a, b):
    """Hamilton product a * b of two (4,) quaternions; the rotation of b followed by a's frame."""
    aw, ax, ay, az = a[0], a[1], a[2], a[3]
    bw, bx, by, bz = b[0], b[1], b[2], b[3]
    return ca.vertcat(
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def quat_from_axis_angle(axis: np.ndarray, angle):
    """(4,) quaternion of a rotation by `angle` (rad) about the unit vector `axis` (3,)."""
    s = ca.sin(angle / 2)
    return ca.vertcat(ca.cos(angle / 2), axis[0] * s, axis[1] * s, axis[2] * s)


def quat_from_rpy(rpy: np.ndarray) -> ca.DM:
    """(4,) quaternion of the URDF roll-pitch-yaw rotation Rz(yaw) Ry(pitch) Rx(roll), rpy
    numbers (rad); its entries within 1e-12 of 0 or +-1 made exact (vic.model.quaternion.exact)."""
    ex, ey, ez = np.eye(3)
    return exact(quat_multiply(
        quat_from_axis_angle(ez, rpy[2]),
        quat_multiply(quat_from_axis_angle(ey, rpy[1]), quat_from_axis_angle(ex, rpy[0])),
    ))


def rotation_from_rpy(rpy: np.ndarray) -> ca.DM:
    """(3, 3) rotation matrix of the URDF roll-pitch-yaw rpy (numbers, rad), made exact."""
    return exact(rotation_from_quat(quat_from_rpy(rpy)))


def exact(values, tol: float = 1e-12) -> ca.DM:
    """The numbers `values` with those within `tol` of 0, 1 or -1 made exactly that: a
    constant frame's round-off (cos(pi/2) = 6e-17) would otherwise multiply the joint
    angles' terms in every expression built on it, and CasADi drops a product with an exact
    0 or 1."""
    a = np.array(ca.DM(values), dtype=float)
    for target in (0.0, 1.0, -1.0):
        a[np.abs(a - target) < tol] = target
    return ca.DM(a)


def rotation_from_quat(quat):
    """(3, 3) rotation matrix of a unit quaternion (4,)."""
    w, x, y, z = quat[0], quat[1], quat[2], quat[3]
    return ca.vertcat(
        ca.horzcat(1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
        ca.horzcat(2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
        ca.horzcat(2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)),
    )


def rotation_from_axis_angle(axis: np.ndarray, angle):
    """(3, 3) rotation by `angle` (rad) about the unit vector `axis` (3,) numbers."""
    return rotation_about(axis, ca.cos(angle), ca.sin(angle))


def rotation_about(axis: np.ndarray, c, s):
    """(3, 3) rotation about the unit vector `axis` (3,) numbers by the angle whose cosine and
    sine are c and s (Rodrigues, R = a a^T + c (I - a a^T) + s [a]x). CasADi drops the terms
    with a zero coefficient, so an axis along x, y or z gives the textbook matrix, with no
    `1 - (1 - cos)`."""
    a = np.array(exact(axis)).ravel()
    outer = np.outer(a, a)
    return ca.DM(outer) + c * ca.DM(np.eye(3) - outer) + s * ca.skew(ca.DM(a))


def joint_turn(axis: np.ndarray, angle):
    """A revolute joint's turn by `angle` (rad) about `axis` (3,) numbers: its rotation
    (3, 3) and its quaternion (4,), from one sine and cosine of angle / 2 (cos angle =
    (c - s)(c + s), sin angle = 2 s c: half the trigonometric calls of computing both)."""
    c, s = ca.cos(angle / 2), ca.sin(angle / 2)
    a = np.array(exact(axis)).ravel()
    return rotation_about(a, (c - s) * (c + s), 2 * s * c), ca.vertcat(c, *(x * s for x in a))


def quat_rate_matrix(quat):
    """(3, 4) quaternion-rate matrix H(Q) of the paper's Eq. (30).

    omega = 2 H(Q) dQ/dt, with omega the angular velocity in the parent (base) frame.
    """
    w, x, y, z = quat[0], quat[1], quat[2], quat[3]
    return ca.vertcat(
        ca.horzcat(-x, w, -z, y),
        ca.horzcat(-y, z, w, -x),
        ca.horzcat(-z, -y, x, w),
    )


def pose_error(pos, quat, ref_pos, ref_quat):
    """(6,) error (p_d - p, 2 s vec(Q_d Q^-1)), s = +1 if the scalar part is >= 0 else -1
    (the shorter way round)."""
    conj = ca.vertcat(quat[0], -quat[1], -quat[2], -quat[3])
    q_err = quat_multiply(ref_quat, conj)
    sign = ca.if_else(q_err[0] >= 0, 1, -1)
    return ca.vertcat(ref_pos - pos, 2 * sign * q_err[1:])


def pose_error_rate(quat, ref_quat, twist, ref_twist):
    """(6,) d/dt of pose_error, given the twists (6,) (linear over angular, base frame) of the
    pose and of the reference.

    With Q_e = Q_d Q^-1: dQ_e/dt = 1/2 H(Q_e)^T (omega_d - R(Q_e) omega) (H of Eq. 30, whose
    rows are orthonormal and orthogonal to Q_e), so the rate of e_o = 2 s vec(Q_e) is
    s vec(H(Q_e)^T (omega_d - R(Q_e) omega)).
    """
    conj = ca.vertcat(quat[0], -quat[1], -quat[2], -quat[3])
    q_err = quat_multiply(ref_quat, conj)
    sign = ca.if_else(q_err[0] >= 0, 1, -1)
    omega_err = ref_twist[3:] - rotation_from_quat(q_err) @ twist[3:]
    rate = quat_rate_matrix(q_err).T @ omega_err
    return ca.vertcat(ref_twist[:3] - twist[:3], sign * rate[1:])
