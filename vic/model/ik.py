"""Inverse kinematics of the TCP pose by damped least squares (to start a run on the reference)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from vic.model.quaternion import pose_error
from vic.model.arm import ArmModel


def solve(model: ArmModel, pos, quat, q0, *, iterations: int = 500, tol: float = 1e-10,
          damping: float = 1e-4) -> tuple[np.ndarray, float]:
    """Joint angles (N,) putting the TCP at pos (3,), quat (4,) (w, x, y, z), by damped
    least-squares steps from q0; returns (q, final error norm). Limits are kept."""
    q_sym = ca.SX.sym("q", len(model.lower))
    p, Q = model.tcp_pose(q_sym)
    error = ca.Function("error", [q_sym], [pose_error(p, Q, ca.DM(pos), ca.DM(quat))])
    lower, upper = model.lower, model.upper
    q = np.clip(np.asarray(q0, float), lower, upper)
    norm = np.inf
    for _ in range(iterations):
        e = np.array(error(q)).ravel()
        norm = float(np.linalg.norm(e))
        if norm < tol:
            break
        jac = np.array(model.jacobian(q))
        inv = jac.T @ np.linalg.inv(jac @ jac.T + damping * np.eye(6))
        q = np.clip(q + inv @ e, lower, upper)
    return q, norm
