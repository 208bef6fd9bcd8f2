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
from vic.model.quaternion import pose_error, pose_error_rate
from vic.model.robots import WAM
from vic.model.arm import ArmModel, build_model, link_frames_of, symmetric


CSE = {"cse": True}  # CasADi merges repeated subexpressions (a smaller, faster C)
# The dynamic projector's guard: when the smallest pivot of J M^-1 J^T relative to its
# diagonal falls below this, the matrix is regularised (docs/fmu.md).
PROJECTOR_GUARD = 1e-4
# Obstacles on the path: the escape direction takes over as the null-space share of the
# repulsion falls below this (docs/fmu.md); the seed (m) picks the first direction.
ESCAPE_SHARE = 0.5
ESCAPE_SEED = (0.2e-3, 0.4e-3, 1e-3)
# The null space's position stiffness is null_stiffness_arm once the whole-arm avoidance's
# largest activation reaches this (blended by a smoothstep below it; docs/fmu.md).
STIFFEN_AT = 0.1


def _cholesky(a):
    """The lower Cholesky factor of a symmetric positive definite a, unrolled: its rows (a list)
    and the reciprocals of its diagonal (one division a row; the rest multiply by them)."""
    n = a.shape[0]
    low, inv = [[None] * n for _ in range(n)], [None] * n
    for j in range(n):
        pivot = a[j, j] - sum(low[j][k] * low[j][k] for k in range(j))
        low[j][j] = ca.sqrt(pivot)
        inv[j] = low[j][j] / pivot  # not 1 / L_jj, which CasADi folds back into x / L_jj
        for i in range(j + 1, n):
            low[i][j] = (a[i, j] - sum(low[i][k] * low[j][k] for k in range(j))) * inv[j]
    return low, inv


def _forward(factor, b):
    """L^-1 b for the factor (L's rows, the reciprocals of its diagonal) of `_cholesky`."""
    low, inv = factor
    y = [None] * len(low)
    for i in range(len(low)):
        y[i] = (b[i] - sum(low[i][k] * y[k] for k in range(i))) * inv[i]
    return y


def _solve(factor, b):
    """a^-1 b from a's Cholesky factor (`_cholesky`)."""
    low, inv = factor
    n = len(low)
    y = _forward(factor, b)
    x = [None] * n
    for i in reversed(range(n)):
        x[i] = (y[i] - sum(low[k][i] * x[k] for k in range(i + 1, n))) * inv[i]
    return ca.vertcat(*x)


def _chol_solve(a, b):
    """a^-1 b for a symmetric positive definite a."""
    return _solve(_cholesky(a), b)


def smoothstep(s):
    """The quintic Bezier with control values (0,0,0,1,1,1): C2, 0 at s <= 0, 1 at s >= 1."""
    s = ca.fmin(ca.fmax(s, 0), 1)
    c3, c4, c5 = contract.SMOOTHSTEP
    return c3 * s**3 + c4 * s**4 + c5 * s**5


def _symbols(n: int):
    """The law's inputs (contract.LAW_INPUTS) as CasADi symbols, for n joints."""
    return {
        "q": ca.SX.sym("q", n), "dq": ca.SX.sym("dq", n), "ref_pos": ca.SX.sym("ref_pos", 3),
        "ref_quat": ca.SX.sym("ref_quat", 4), "ref_vel": ca.SX.sym("ref_vel", 6),
        "kp": ca.SX.sym("kp", 6, 6), "kd": ca.SX.sym("kd", 6, 6),
        "projector": ca.SX.sym("projector", 6, 6),
        "obstacles": ca.SX.sym("obstacles", len(contract.OBSTACLE_FIELDS), contract.N_OBSTACLES),
        "params": ca.SX.sym("params", len(contract.LAW_PARAMS)),
        "kmin": ca.SX.sym("kmin", 2), "valve": ca.SX.sym("valve"),
        "escape_last": ca.SX.sym("escape_last", 3, contract.N_OBSTACLES),
        "arm_activation": ca.SX.sym("arm_activation"),
    }


def _cartesian_inertia_inverse(model: ArmModel, q, jac):
    """A = J M^-1 J^T (6, 6), regularised near singularities, and a solve with M (7,) -> (7,).

    The guard: r = min_i d_i / s_i over the pivots of A = L D L^T, s = diag(A) (plus 1e-9 of
    its mean, for a direction that cannot move at all): the smallest pivot of the diagonally
    scaled A, which falls like the inverse of its condition number. Below
    PROJECTOR_GUARD, A + (guard - r) diag(s) is used instead; above it, A exactly.
    """
    mass = _cholesky(model.mass_matrix(q))
    b = ca.horzcat(*(ca.vertcat(*_forward(mass, jac[i, :].T)) for i in range(6)))
    a = symmetric(b.T @ b)  # J L^-T L^-1 J^T, M = L L^T
    # the scale of each row: its diagonal, kept positive where a direction cannot move at all
    scale = ca.diag(a) + 1e-9 * ca.sum1(ca.diag(a)) / 6
    ratio = ca.mmin(ca.vertcat(*_pivot_ratios(a, scale)))
    eps = ca.fmax(PROJECTOR_GUARD - ratio, 0)
    return a + eps * ca.diag(scale), lambda b: _solve(mass, b)


def _pivot_ratios(a, scale):
    """d_i / scale_i for the pivots d of a = L D L^T (no square roots, so finite when a is
    singular; a pivot is kept at 1e-6 guard scale_i or above, so that no later one divides
    by zero)."""
    n = a.shape[0]
    low, piv = [[None] * n for _ in range(n)], [None] * n
    for j in range(n):
        d = a[j, j] - sum(low[j][k] ** 2 * piv[k] for k in range(j))
        piv[j] = ca.fmax(d, 1e-6 * PROJECTOR_GUARD * scale[j])
        for i in range(j + 1, n):
            low[i][j] = (a[i, j] - sum(low[i][k] * low[j][k] * piv[k] for k in range(j))) / piv[j]
    return [piv[i] / scale[i] for i in range(n)]


def _escape(r, dist, null_pos, previous):
    """The escape direction (3,) for one obstacle, and its weight in [0, 1].

    A unit direction in the null space and orthogonal to r: one power-iteration step of
    G = (I - n n^T) N (I - n n^T), n = r / |r|, N the position block of I - P, from the last
    step's direction (from N n plus the seed when there is none). G is positive
    semi-definite, so the direction never turns over (the hysteresis); it follows G's
    dominant eigenvector as the TCP moves. The weight rises C2-smoothly from 0 to 1 as the
    null-space share |N n| of the repulsion falls from ESCAPE_SHARE to 0.
    """
    n = r / dist
    share = null_pos @ n
    # the first direction: the repulsion's own null-space part, which points away from an
    # obstacle beside the path (the seed decides when it is centred and that part vanishes)
    fresh = ca.if_else(ca.dot(previous, previous) < 0.5, 1, 0)
    w = previous + fresh * (share + ca.DM(ESCAPE_SEED))
    w = null_pos @ (w - n * ca.dot(n, w))
    v = w - n * ca.dot(n, w)
    direction = v / ca.sqrt(ca.dot(v, v) + 1e-18)
    weight = 1 - smoothstep(ca.norm_2(share) / ESCAPE_SHARE)
    return direction, weight


def _joint_damping(par, q, dq, wrist, inertia):
    """tau_0 of Eq. (3): a plain joint damping, one that lets the self-motion decay at the
    same rate in every joint (self_motion_decay times `inertia`, the diagonal of M at the
    ready pose: the plain one alone leaves the shoulder's self-motion to run for seconds),
    plus Eq. (10)'s wrist term where the robot has a wrist singularity: `wrist` = (a, c, b),
    joints a and b line up when joint c is at 0 (the WAM's J5 and J7 at J6 = 0), their swap
    damped as q_c nears it."""
    tau0 = -par["self_motion_damping"] * dq - par["self_motion_decay"] * inertia * dq
    if wrist is not None:
        a, c, b = wrist
        mu = ca.exp(-4 * q[c] ** 2)
        tau0[a] -= par["wrist_damping"] * mu * 2 * dq[a]
        tau0[b] -= par["wrist_damping"] * mu * 2 * dq[b]
    return tau0


def laws(model: ArmModel | None = None, null_space: int = 0,
         wrist: tuple[int, int, int] | None = WAM.wrist,
         ready: tuple[float, ...] = WAM.ready, few: bool = False) -> dict[int, ca.Function]:
    """The torque laws, by mode, for the null-space projector `null_space` (0 kinematic, 1
    dynamic; mode 0 has none), the robot's `wrist` (its Robot.wrist) and its `ready` pose
    (where the self-motion's damping takes the joints' inertia). Each maps
    contract.LAW_INPUTS to LAW_OUTPUTS (dense), for the model's joints. With `few` the
    obstacle slots beyond the first FEW_OBSTACLES are left out (their outputs zero, as an
    inactive slot's are; the names end in _few): while those are inactive, the same numbers
    (an inactive slot adds a zero push and keeps the null-space force by a factor 1)."""
    model = build_model() if model is None else model
    n = len(model.chain.revolute)
    x = _symbols(n)
    par = dict(zip(contract.LAW_PARAMS, ca.vertsplit(x["params"])))
    field = {name: k for k, (name, *_) in enumerate(contract.OBSTACLE_FIELDS)}
    q, dq = x["q"], x["dq"]
    pos, quat = model.tcp_pose(q)
    jac = model.jacobian(q)
    grav = model.gravity(q)
    twist = jac @ dq
    err = pose_error(pos, quat, x["ref_pos"], x["ref_quat"])
    derr = x["ref_vel"] - twist
    err_rate = pose_error_rate(quat, x["ref_quat"], twist, x["ref_vel"])

    inertia = ca.diag(model.mass_matrix(ca.DM(ready)))
    tau0 = _joint_damping(par, q, dq, wrist, inertia)
    if null_space == 1:
        inertia_inv, m_solve = _cartesian_inertia_inverse(model, q, jac)
    if n == 6:  # J is square: its null space is empty, and so is Eq. (3)'s term
        tau_null = ca.SX.zeros(n)
    elif null_space == 0:
        tau_null = tau0 - jac.T @ _chol_solve(jac @ jac.T, jac @ tau0)  # Eq. (3)
    else:  # Khatib: I - J^T Lambda J M^-1, Lambda = (J M^-1 J^T)^-1
        tau_null = tau0 - jac.T @ _chol_solve(inertia_inv, jac @ m_solve(tau0))

    # The energy tank's split K_P = K_min + K_var; the valve scales K_var (exactly K_P at 1).
    kmin = ca.diag(ca.vertcat(x["kmin"][0] * ca.DM.ones(3), x["kmin"][1] * ca.DM.ones(3)))
    k_var = x["kp"] - kmin
    kp = x["kp"] - (1 - x["valve"]) * k_var

    f_cart = kp @ err + x["kd"] @ derr  # Eq. (2)

    p = x["projector"]
    free = ca.SX.eye(6) - p
    f_lat = p @ (kp @ (p @ err) + x["kd"] @ (p @ derr))  # Eqs. (15)-(17)
    # Eq. (20), with a damping term the paper leaves out (the null space has no other damping);
    # its position stiffness rises towards null_stiffness_arm while the whole-arm avoidance
    # acts (arm_push's activation, of the last step): the links' pushes move the TCP in the
    # null space, and the paper's 100 N/m let it drift there for seconds (docs/fmu.md)
    rise = (par["null_stiffness_arm"] - par["null_stiffness_pos"]) \
        * smoothstep(x["arm_activation"] / STIFFEN_AT)
    f_comp = ca.vertcat((par["null_stiffness_pos"] + rise) * err[:3]
                        + par["null_damping_pos"] * derr[:3],
                        par["null_stiffness_ori"] * err[3:] + par["null_damping_ori"] * derr[3:])
    keep, push = 1, ca.SX.zeros(3)
    lambdas, alphas, escapes = [], [], []
    slots = min(contract.FEW_OBSTACLES, contract.N_OBSTACLES) if few else contract.N_OBSTACLES
    for k in range(slots):
        ob = x["obstacles"][:, k]
        r = pos - ca.vertcat(ob[field["x"]], ob[field["y"]], ob[field["z"]])
        dist = ca.fmax(ca.norm_2(r), 1e-9)
        active = ca.if_else(ob[field["active"]] > 0.5, 1, 0)
        surface = dist - ob[field["radius"]]
        lam = active * (1 - smoothstep(surface / par["avoid_distance"]))  # Eq. (22)
        alpha = active * ca.if_else(ca.dot(twist[:3], r) <= 0, 1, 0)  # Eqs. (24)-(25)
        direction, weight = _escape(r, dist, free[:3, :3], x["escape_last"][:, k])
        weight *= par["avoid_escape"]
        # Eq. (21), steered when on the path (written so that weight 0 is Eq. 21 to the bit)
        away = par["k_avoid"] * r / dist * (1 - weight) + par["k_avoid"] * weight * direction
        push += away * lam * alpha
        keep *= 1 - lam
        lambdas.append(lam)
        alphas.append(alpha)
        escapes.append(ca.if_else(lam > 0, direction, ca.DM.zeros(3)))
    f_null = ca.vertcat(f_comp[:3] * keep + push, f_comp[3:])  # Eqs. (23), (26)
    if null_space == 0:
        f_free = free @ f_null  # Eqs. (18)-(19)
    else:  # the force that accelerates no task direction: f - B A f, B = (P A P)^+, from
        # (P A P + c (I - P))^-1 = B + (I - P) / c, with c A's mean eigenvalue (for scaling)
        y = inertia_inv @ f_null
        c = ca.trace(inertia_inv) / 6
        f_free = f_null - (_chol_solve(p @ inertia_inv @ p + c * free, y) - free @ y / c)
    f_latent = f_lat + f_free

    zeros6, zeros_n = ca.SX.zeros(6), ca.SX.zeros(n)
    zeros8, zeros38 = ca.SX.zeros(contract.N_OBSTACLES), ca.SX.zeros(3, contract.N_OBSTACLES)
    unused = contract.N_OBSTACLES - slots
    lambdas += [ca.SX(0)] * unused
    alphas += [ca.SX(0)] * unused
    escapes += [ca.SX.zeros(3)] * unused
    # The variable part's wrench in each law, and the power of the damper that acts
    f_var = {0: zeros6, 1: x["valve"] * k_var @ err, 2: p @ (x["valve"] * k_var @ (p @ err))}
    damper = {0: ca.SX(0), 1: ca.dot(derr, x["kd"] @ derr),
              2: ca.dot(p @ derr, x["kd"] @ (p @ derr))}
    cases = {
        0: (grav, zeros6, zeros_n, zeros8, zeros8),
        1: (grav + jac.T @ f_cart + tau_null, f_cart, tau_null, zeros8, zeros8),
        2: (grav + jac.T @ f_latent + tau_null, f_latent, tau_null, ca.vertcat(*lambdas),
            ca.vertcat(*alphas)),
    }
    # The error that slows the phase (Eq. 14): in mode 2 only its task part P e, since the
    # null-space deviation (avoiding an obstacle) is wanted.
    errors = {0: err, 1: err, 2: p @ err}
    escape = {0: zeros38, 1: zeros38, 2: ca.horzcat(*escapes)}
    assert len(cases) == len(contract.MODES)
    inputs = [x[name] for name in contract.LAW_INPUTS]
    suffix = ("" if null_space == 0 else "_dynamic") + ("_few" if few else "")
    modes = cases if null_space == 0 else {m: cases[m] for m in (1, 2)}
    return {mode: ca.Function(
        f"vic_law{mode}{suffix}", inputs,
        [ca.densify(v) for v in (*out, pos, quat, errors[mode],
                                 -ca.dot(f_var[mode], err_rate), damper[mode], escape[mode],
                                 jac if mode else ca.SX.zeros(6, n))],
        contract.LAW_INPUTS, contract.LAW_OUTPUTS, CSE) for mode, out in modes.items()}


def torque_directions(law_functions: dict[int, ca.Function]) -> dict[int, ca.Function]:
    """d tau / d (q, dq) times a seed (2N,), (N,), of each law, with the law's inputs and the
    seed: forward mode, about a third of the code of the full (N, 2N) Jacobian; the FMU
    builds that column by column from unit seeds."""
    out = {}
    for mode, law in law_functions.items():
        n = law.size1_in(0)
        x = _symbols(n)
        inputs = [x[name] for name in contract.LAW_INPUTS]
        seed = ca.SX.sym("seed", 2 * n)
        tau = law(*inputs)[0]
        dtau = ca.jtimes(tau, ca.vertcat(x["q"], x["dq"]), seed)
        out[mode] = ca.Function(f"{law.name()}_fwd", [*inputs, seed], [ca.densify(dtau)],
                                [*contract.LAW_INPUTS, "seed"], ["dtau"], CSE)
    return out


def arm_push(model: ArmModel, capsules, steered: bool = True) -> ca.Function:
    """Whole-arm avoidance of one obstacle over the robot's link capsules
    (vic.model.geometry.capsules) and a held glass (docs/fmu.md): per capsule, Eq. (21)'s
    repulsion at its point closest to the obstacle, with Eq. (22)'s activation from its
    surface, through the point's Jacobian, summed. Not yet kept out of the task (arm_keep
    does that once for the sum over obstacles). Maps contract.ARM_INPUTS to ARM_OUTPUTS: the
    torque (N,), the closest capsule's clearance (m) and index (the controller's view of the
    arm: capsules hold the shapes), and the capsules' largest activation (Eq. 22). `steered`
    False leaves the escape's steering out (the same torque while the TCP's escape is off,
    with a third fewer operations)."""
    n = len(model.chain.revolute)
    x = _symbols(n)
    q, p = x["q"], x["projector"]
    obstacle = ca.SX.sym("obstacle", len(contract.OBSTACLE_FIELDS))
    params = ca.SX.sym("params", len(contract.ARM_PARAMS))
    escape = ca.SX.sym("escape", 3)  # the TCP's escape direction for this obstacle, or 0
    par = dict(zip(contract.ARM_PARAMS, ca.vertsplit(params)))
    null_pos = (ca.SX.eye(6) - p)[:3, :3]
    field = {name: k for k, (name, *_) in enumerate(contract.OBSTACLE_FIELDS)}
    centre = ca.vertcat(obstacle[field["x"]], obstacle[field["y"]], obstacle[field["z"]])
    active = ca.if_else(obstacle[field["active"]] > 0.5, 1, 0)
    frames = link_frames_of(model.chain, q)
    tau, best, part, most = ca.SX.zeros(n), ca.SX(1e3), ca.SX(-1), ca.SX(0)
    # the held glass, a capsule on the tool link whose size the parameters give (0: none)
    half = par["glass_height"] / 2 * ca.vertcat(par["glass_axis_x"], par["glass_axis_y"],
                                                par["glass_axis_z"])
    centre_held = ca.vertcat(0, 0, par["glass_offset"])  # along the tool's z axis
    glass = (model.chain.joints[-1].child, centre_held - half, centre_held + half,
             par["glass_radius"])
    held = ca.if_else(par["glass_radius"] > 0, 1, 0)
    parts = [(c.link, ca.DM(c.a), ca.DM(c.b), c.radius) for c in capsules] + [glass]
    pushes = []  # per part: how many joints move it, the force f and its moment p x f
    for index, (link, low, high, radius) in enumerate(parts):
        rot, origin, _, axes, _ = frames[link]
        a, b = origin + rot @ low, origin + rot @ high
        ab = b - a
        t = ca.fmin(ca.fmax(ca.dot(centre - a, ab) / (ca.dot(ab, ab) + 1e-12), 0), 1)
        point = a + t * ab
        r = point - centre
        dist = ca.fmax(ca.norm_2(r), 1e-9)
        surface = dist - radius - obstacle[field["radius"]]
        lam = active * (1 - smoothstep(surface / par["avoid_distance_arm"]))  # Eq. (22)
        if index == len(capsules):  # the glass: there only when held
            lam = lam * held
            surface = ca.if_else(held > 0, surface, 1e3)
        # Eq. (21) at the point, without Eq. (24)'s switch-off while receding: an obstacle
        # may come at a link that is not moving (measured: docs/fmu.md); steered along the
        # TCP's escape direction as the null-space share of r / |r| falls (the obstacle on
        # the path: r lies in the task, which arm_keep takes out)
        direction = r / dist
        if steered:
            share = null_pos @ direction  # (the square root kept differentiable at 0)
            weight = 1 - smoothstep(ca.sqrt(ca.dot(share, share) + 1e-18) / ESCAPE_SHARE)
            weight = weight * ca.if_else(ca.dot(escape, escape) > 0.5, 1, 0)
            direction = direction * (1 - weight) + weight * escape
        force = par["k_avoid_arm"] * lam * direction
        pushes.append((len(axes), force, ca.cross(point, force)))
        most = ca.fmax(most, lam)
        closer = surface < best
        best, part = ca.if_else(closer, surface, best), ca.if_else(closer, index, part)
    # tau_j = z_j . sum over the parts joint j moves of (p - o_j) x f (J_p^T f, Eq. 21),
    # = z_j . (sum p x f - o_j x sum f): summed from the tool inwards, one cross product a joint
    _, _, _, axes, origins = frames[model.chain.joints[-1].child]
    force, moment = ca.SX.zeros(3), ca.SX.zeros(3)
    for j in reversed(range(n)):
        for depth, f, m in pushes:
            if depth == j + 1:
                force, moment = force + f, moment + m
        tau[j] = ca.dot(axes[j], moment - ca.cross(origins[j], force))
    return ca.Function("vic_arm_push" if steered else "vic_arm_push_unsteered",
                       [q, x["dq"], p, obstacle, params, escape],
                       [ca.densify(tau), best * active + (1 - active) * 1e3,
                        part * active - (1 - active), most],
                       contract.ARM_INPUTS, contract.ARM_OUTPUTS, CSE)


def _kept(jac, p, tau) -> dict:
    """By mode, the torque tau (N,) kept out of the task of Jacobian jac (6, N): f = J^T+ tau,
    the wrench at the TCP it amounts to, is taken out, tau - J^T f (the joint null space of J,
    Eq. 3's projector), but, in mode 2, its part along the null space's position directions
    (N, the position block of I - P, where Eq. 21 moves the TCP too; Eq. 23). The kinematic
    projector with either law's null space: the pushes last as long as an obstacle is near,
    and it is the projector that leaves a steady torque no wrench at the TCP."""
    null_pos = (ca.SX.eye(6) - p)[:3, :3]
    wrench = _chol_solve(jac @ jac.T, jac @ tau)
    return {1: tau - jac.T @ wrench,
            2: tau - jac.T @ (wrench - ca.vertcat(null_pos @ wrench[:3], ca.SX.zeros(3)))}


def arm_keep(model: ArmModel) -> dict[int, ca.Function]:
    """The arm's pushes (arm_push, summed over the obstacles) kept out of the task, by mode
    (1, 2; _kept), with the law's J: contract.KEEP_INPUTS to the kept torque (N,)."""
    n = len(model.chain.revolute)
    jac, p, tau = ca.SX.sym("jacobian", 6, n), ca.SX.sym("projector", 6, 6), ca.SX.sym("tau", n)
    return {mode: ca.Function(f"vic_arm_keep{mode}", [jac, p, tau], [ca.densify(kept)],
                              contract.KEEP_INPUTS, ["kept"], CSE)
            for mode, kept in _kept(jac, p, tau).items()}


def keep_directions(model: ArmModel) -> dict[int, ca.Function]:
    """d kept / d (q, tau) times (seed (2N,): its q part, dtau (N,)) of each arm_keep, J the
    model's at q: the pushes' own directions (arm_direction of arm_push) go in as dtau.
    contract.KEEP_DIRECTION_INPUTS to (N,)."""
    n = len(model.chain.revolute)
    q, p, tau = ca.SX.sym("q", n), ca.SX.sym("projector", 6, 6), ca.SX.sym("tau", n)
    seed, dtau = ca.SX.sym("seed", 2 * n), ca.SX.sym("dtau", n)
    out = {}
    for mode, kept in _kept(model.jacobian(q), p, tau).items():
        d = ca.jtimes(kept, ca.vertcat(q, tau), ca.vertcat(seed[:n], dtau))
        out[mode] = ca.Function(f"vic_arm_keep{mode}_fwd", [q, p, tau, seed, dtau],
                                [ca.densify(d)], contract.KEEP_DIRECTION_INPUTS, ["dkept"], CSE)
    return out


def arm_laws(model: ArmModel, capsules) -> dict[int, ca.Function]:
    """Whole-arm avoidance of one obstacle, by mode: arm_keep of arm_push, with arm_push's
    inputs and outputs (what the FMU computes for a single obstacle)."""
    push, keep = arm_push(model, capsules), arm_keep(model)
    inputs = [ca.SX.sym(name, push.sparsity_in(k)) for k, name in enumerate(contract.ARM_INPUTS)]
    tau, best, part, most = push(*inputs)
    jac = model.jacobian(inputs[0])
    return {mode: ca.Function(f"vic_arm{mode}", inputs,
                              [f(jac, inputs[2], tau), best, part, most],
                              contract.ARM_INPUTS, contract.ARM_OUTPUTS, CSE)
            for mode, f in keep.items()}


def arm_direction(arm: ca.Function) -> ca.Function:
    """d tau / d (q, dq) times a seed (2N,) of a function of contract.ARM_INPUTS whose first
    output is a torque (arm_push, an arm_laws law), as torque_directions."""
    inputs = [ca.SX.sym(name, arm.sparsity_in(k)) for k, name in enumerate(contract.ARM_INPUTS)]
    seed = ca.SX.sym("seed", 2 * arm.size1_in(0))
    dtau = ca.jtimes(arm(*inputs)[0], ca.vertcat(inputs[0], inputs[1]), seed)
    return ca.Function(f"{arm.name()}_fwd", [*inputs, seed], [ca.densify(dtau)],
                       [*contract.ARM_INPUTS, "seed"], ["dtau"], CSE)
