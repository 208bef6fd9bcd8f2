"""The controller's torque laws as CasADi functions, generated into the FMU's C (docs/fmu.md).

Three laws, one signature, chosen by the FMU parameter `mode`:
    0: tau = g(q)                                              gravity compensation
    1: tau = g + J^T f + tau_null, f = K_P e + K_D de          Eqs. (1)-(3), (10)
    2: tau = g + J^T (f_lat + (I - P) f_null) + tau_null       Eqs. (15)-(26)
with P = Omega Omega^+ (so Omega K~ Omega^+ = P K P, Eq. 16) and the joint-space null-space
term tau_null = (I - J^T J^T+) tau_0 of Eq. (3), tau_0 the wrist damping of Eq. (10) plus a
joint damping. All vectors are in the base frame; the pose error e is (p_d - p, 2 s vec(Q_d
Q^-1)) with s the sign of the error quaternion's scalar part (the shorter way round).
"""

from __future__ import annotations

import casadi as ca

from vic.controller import contract
from vic.model.quaternion import pose_error
from vic.model.wam import WamModel, build_model


def _chol_solve(a, b):
    """a^-1 b for a symmetric positive definite a, by an unrolled Cholesky factorisation."""
    n = a.shape[0]
    low = [[None] * n for _ in range(n)]
    for i in range(n):
        for j in range(i + 1):
            s = a[i, j] - sum(low[i][k] * low[j][k] for k in range(j))
            low[i][j] = ca.sqrt(s) if i == j else s / low[j][j]
    y = [None] * n
    for i in range(n):
        y[i] = (b[i] - sum(low[i][k] * y[k] for k in range(i))) / low[i][i]
    x = [None] * n
    for i in reversed(range(n)):
        x[i] = (y[i] - sum(low[k][i] * x[k] for k in range(i + 1, n))) / low[i][i]
    return ca.vertcat(*x)


def smoothstep(s):
    """The quintic Bezier with control values (0,0,0,1,1,1): C2, 0 at s <= 0, 1 at s >= 1."""
    s = ca.fmin(ca.fmax(s, 0), 1)
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def _symbols():
    """The law's inputs (contract.LAW_INPUTS) as CasADi symbols."""
    n = contract.N_JOINTS
    return {
        "q": ca.SX.sym("q", n), "dq": ca.SX.sym("dq", n), "ref_pos": ca.SX.sym("ref_pos", 3),
        "ref_quat": ca.SX.sym("ref_quat", 4), "ref_vel": ca.SX.sym("ref_vel", 6),
        "kp": ca.SX.sym("kp", 6, 6), "kd": ca.SX.sym("kd", 6, 6),
        "projector": ca.SX.sym("projector", 6, 6),
        "obstacles": ca.SX.sym("obstacles", len(contract.OBSTACLE_FIELDS), contract.N_OBSTACLES),
        "params": ca.SX.sym("params", len(contract.LAW_PARAMS)),
    }


def laws(model: WamModel | None = None) -> dict[int, ca.Function]:
    """The three torque laws, by mode. Each maps contract.LAW_INPUTS to LAW_OUTPUTS (dense)."""
    model = build_model() if model is None else model
    x = _symbols()
    par = dict(zip(contract.LAW_PARAMS, ca.vertsplit(x["params"])))
    field = {name: k for k, (name, *_) in enumerate(contract.OBSTACLE_FIELDS)}
    q, dq = x["q"], x["dq"]
    pos, quat = model.tcp_pose(q)
    jac = model.jacobian(q)
    grav = model.gravity(q)
    twist = jac @ dq
    err = pose_error(pos, quat, x["ref_pos"], x["ref_quat"])
    derr = x["ref_vel"] - twist

    # Eq. (10): damp the J5/J7 swap near the wrist singularity; plus a plain joint damping.
    mu = ca.exp(-4 * q[5] ** 2)
    tau0 = -par["self_motion_damping"] * dq
    tau0[4] -= par["wrist_damping"] * mu * 2 * dq[4]
    tau0[6] -= par["wrist_damping"] * mu * 2 * dq[6]
    tau_null = tau0 - jac.T @ _chol_solve(jac @ jac.T, jac @ tau0)  # Eq. (3)

    f_cart = x["kp"] @ err + x["kd"] @ derr  # Eq. (2)

    p = x["projector"]
    f_lat = p @ (x["kp"] @ (p @ err) + x["kd"] @ (p @ derr))  # Eqs. (15)-(17)
    # Eq. (20), with a damping term the paper leaves out (the null space has no other damping)
    f_comp = ca.vertcat(par["null_stiffness_pos"] * err[:3] + par["null_damping_pos"] * derr[:3],
                        par["null_stiffness_ori"] * err[3:] + par["null_damping_ori"] * derr[3:])
    keep, push = 1, ca.SX.zeros(3)
    lambdas, alphas = [], []
    for k in range(contract.N_OBSTACLES):
        ob = x["obstacles"][:, k]
        r = pos - ca.vertcat(ob[field["x"]], ob[field["y"]], ob[field["z"]])
        dist = ca.fmax(ca.norm_2(r), 1e-9)
        active = ca.if_else(ob[field["active"]] > 0.5, 1, 0)
        surface = dist - ob[field["radius"]]
        lam = active * (1 - smoothstep(surface / par["avoid_distance"]))  # Eq. (22)
        alpha = active * ca.if_else(ca.dot(twist[:3], r) <= 0, 1, 0)  # Eqs. (24)-(25)
        push += par["k_avoid"] * r / dist * lam * alpha  # Eq. (21)
        keep *= 1 - lam
        lambdas.append(lam)
        alphas.append(alpha)
    f_null = ca.vertcat(f_comp[:3] * keep + push, f_comp[3:])  # Eqs. (23), (26)
    f_latent = f_lat + (ca.SX.eye(6) - p) @ f_null  # Eqs. (18)-(19)

    zeros6, zeros7 = ca.SX.zeros(6), ca.SX.zeros(contract.N_JOINTS)
    zeros8 = ca.SX.zeros(contract.N_OBSTACLES)
    cases = {
        0: (grav, zeros6, zeros7, zeros8, zeros8),
        1: (grav + jac.T @ f_cart + tau_null, f_cart, tau_null, zeros8, zeros8),
        2: (grav + jac.T @ f_latent + tau_null, f_latent, tau_null, ca.vertcat(*lambdas),
            ca.vertcat(*alphas)),
    }
    # The error that slows the phase (Eq. 14): in mode 2 only its task part P e, since the
    # null-space deviation (avoiding an obstacle) is wanted.
    errors = {0: err, 1: err, 2: p @ err}
    assert len(cases) == len(contract.MODES)
    inputs = [x[name] for name in contract.LAW_INPUTS]
    return {mode: ca.Function(f"vic_law{mode}", inputs,
                              [ca.densify(v) for v in (*out, pos, quat, errors[mode])],
                              contract.LAW_INPUTS, contract.LAW_OUTPUTS)
            for mode, out in cases.items()}


def torque_jacobians(law_functions: dict[int, ca.Function]) -> dict[int, ca.Function]:
    """d tau / d (q, dq), (7, 14), of each law, with the law's inputs."""
    out = {}
    for mode, law in law_functions.items():
        x = _symbols()
        inputs = [x[name] for name in contract.LAW_INPUTS]
        tau = law(*inputs)[0]
        jac = ca.jacobian(tau, ca.vertcat(x["q"], x["dq"]))
        out[mode] = ca.Function(f"vic_law{mode}_jac", inputs, [ca.densify(jac)],
                                contract.LAW_INPUTS, ["dtau"])
    return out
