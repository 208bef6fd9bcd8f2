"""The arm's inverse dynamics by the recursive Newton-Euler algorithm, and its forward
dynamics, as CasADi SX functions from the URDF (docs/model.md); the plant FMU's C is generated
from them.

Everything is in the base frame. Outward, joint by joint: the angular velocity w and
acceleration a of each link and the linear acceleration of its frame's origin, with the
base accelerating at -g (so gravity enters as an acceleration); at each link's centre of mass
c: F = m a_c, N = I a + w x (I w). Inward: tau_j = z_j . sum over the links joint j moves of
(N_l + (c_l - o_j) x F_l), z_j the joint's axis and o_j its origin.
"""

from __future__ import annotations

import casadi as ca

from vic.model import robot
from vic.model.quaternion import rotation_from_axis_angle, rotation_from_rpy
from vic.model.urdf import Chain


def inverse_dynamics(chain: Chain, q, dq, ddq, gravity=robot.GRAVITY):
    """tau (N,) N m = M(q) ddq + c(q, dq) + g(q) for the chain, q, dq, ddq (N,) SX and
    gravity (3,) m/s^2 (numbers, or an SX to leave it a parameter)."""
    rot, pos = ca.SX.eye(3), ca.SX.zeros(3)
    w, alpha = ca.SX.zeros(3), ca.SX.zeros(3)
    acc = -ca.vertcat(*(gravity[i] for i in range(3)))  # a tuple or an SX (3,)
    joints, links, k = [], [], 0  # (axis, origin) per revolute joint; (moved by, c, F, N)
    for joint in chain.joints:
        step = rot @ joint.origin.xyz
        acc = acc + ca.cross(alpha, step) + ca.cross(w, ca.cross(w, step))
        pos = pos + step
        rot = rot @ rotation_from_rpy(joint.origin.rpy)
        if joint.type == "revolute":
            axis = rot @ joint.axis
            alpha = alpha + axis * ddq[k] + ca.cross(w, axis * dq[k])
            w = w + axis * dq[k]
            joints.append((axis, pos))
            rot = rot @ rotation_from_axis_angle(joint.axis, q[k])
            k += 1
        inertial = chain.inertials.get(joint.child)
        if inertial is None:
            continue
        arm = rot @ inertial.origin.xyz
        acc_c = acc + ca.cross(alpha, arm) + ca.cross(w, ca.cross(w, arm))
        rot_in = rot @ rotation_from_rpy(inertial.origin.rpy)
        inertia = rot_in @ inertial.inertia @ rot_in.T
        links.append((len(joints), pos + arm, inertial.mass * acc_c,
                      inertia @ alpha + ca.cross(w, inertia @ w)))
    tau = []
    for j, (axis, origin) in enumerate(joints):
        moment = sum((torque + ca.cross(centre - origin, force)
                      for moved, centre, force, torque in links if moved > j), ca.SX.zeros(3))
        tau.append(ca.dot(axis, moment))
    return ca.vertcat(*tau)


def functions(chain: Chain, mass_matrix: ca.Function, gravity=robot.GRAVITY) -> dict:
    """The plant's CasADi functions (dense outputs, so the C writes every entry):
        bias(q, dq) -> c(q, dq) + g(q) (N,), N m: the torque with ddq = 0
        inverse_dynamics(q, dq, ddq) -> tau (N,)
        mass_matrix(q) -> M (N, N), the model's (composite rigid bodies, vic.model.arm)."""
    n = len(chain.revolute)
    q, dq, ddq = (ca.SX.sym(name, n) for name in ("q", "dq", "ddq"))
    tau = inverse_dynamics(chain, q, dq, ddq, gravity)
    bias = inverse_dynamics(chain, q, dq, ca.SX.zeros(n), gravity)
    return {
        "bias": ca.Function("plant_bias", [q, dq], [ca.densify(bias)], ["q", "dq"], ["bias"]),
        "inverse_dynamics": ca.Function("plant_inverse_dynamics", [q, dq, ddq],
                                        [ca.densify(tau)], ["q", "dq", "ddq"], ["tau"]),
        "mass_matrix": mass_matrix,
    }
