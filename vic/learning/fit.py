"""From demonstrations to a stiffness schedule (docs/learning.md).

Each demonstration j is normalised in time (phase z = t / T_j) and turned into the 6-D
learning state y = (position (m), eps), eps the vector part of the orientation relative to
R0, the mean initial orientation (appendix). A ProMP over y gives the reference and Sigma_t,
conditioned on the person's mouth when the options give one (vic.learning.conditioning);
a DR-ProMP over y - y_start gives the latent space Omega.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

import vic
from vic import numbers
from vic.demos.trajectory import Trajectory
from vic.errors import InputError
from vic.learning import conditioning, drpromp, orientation, promp, stability, stiffness
from vic.learning.options import FitOptions
from vic.learning.schedule import Schedule


def learning_states(demos: list[Trajectory], r0: Rotation):
    """Phases [(T_j,)] and states [(T_j, 6)] = (position, eps relative to R0)."""
    phases = [d.t / d.t[-1] for d in demos]
    ys = [np.column_stack([d.position, orientation.relative_vector_part(d.quat, r0)])
          for d in demos]
    return phases, ys


def angular_velocity(eps: np.ndarray, eps_rate: np.ndarray, r0: Rotation) -> np.ndarray:
    """(P, 3) base-frame angular velocity of Q = R0 Q_rel(eps): R0 2 H(Q_rel) dQ_rel/dt."""
    eta = orientation.scalar_part(eps)
    out = np.empty_like(eps)
    for i, (e, de, n) in enumerate(zip(eps, eps_rate, eta)):
        dquat = np.concatenate([[-e @ de / n], de])
        out[i] = 2 * orientation.quat_rate_matrix(np.concatenate([[n], e])) @ dquat
    return out @ r0.as_matrix().T


def without_the_mouth(phases: list[np.ndarray], ys: list[np.ndarray], demos: list[Trajectory],
                      n_basis: int) -> list[np.ndarray]:
    """The states ys[j] (T_j, D) less what their person's place explains, when every
    demonstration has a mouth and they differ: each demonstration's weights (promp.weights)
    regressed linearly on its mouth, y_j - Phi_j A (m_j - mean m). The latent space is
    learnt from these: where the person is the reference's conditioning takes care of
    (vic.learning.conditioning), and the task-redundant directions are those the
    demonstrations leave free wherever the person is (docs/learning.md)."""
    if any(d.mouth is None for d in demos):
        return ys
    mouths = np.array([d.mouth for d in demos])
    centred = mouths - mouths.mean(axis=0)
    if np.linalg.matrix_rank(centred, tol=1e-6) < 3:
        return ys  # one place (or a line, a plane): nothing to regress on in every axis
    w = np.array([promp.weights(z, y, n_basis) for z, y in zip(phases, ys)])
    a = np.linalg.lstsq(centred, w - w.mean(axis=0), rcond=None)[0].T  # (D N, 3)
    dims = ys[0].shape[1]
    return [y - promp.basis(z, n_basis) @ (a @ m).reshape(dims, n_basis).T
            for z, y, m in zip(phases, ys, centred)]


def demonstrated_mouths(demos: list[Trajectory], prior: promp.ProMP,
                        options: FitOptions) -> dict:
    """The box (low, high: (3,) m) of the mouths the demonstrations were made for: their
    mouths.toml's, else the drinking positions' mean +- 3 standard deviations."""
    if all(d.mouth is not None for d in demos):
        mouths = np.array([d.mouth for d in demos])
        return {"low": mouths.min(axis=0).tolist(), "high": mouths.max(axis=0).tolist(),
                "from": "mouths"}
    z = drinking_phases(options)
    mean = prior.mean(z)[:, :3].mean(axis=0)
    sd = np.sqrt(np.diagonal(prior.cov(z)[:, :3, :3], axis1=1, axis2=2).max(axis=0))
    return {"low": (mean - 3 * sd).tolist(), "high": (mean + 3 * sd).tolist(), "from": "spread"}


def drinking_phases(options: FitOptions) -> np.ndarray:
    """The phases the mouth's via-points are at: options.via_points across the drinking."""
    return np.linspace(*options.drinking, options.via_points)


def mouth_via_points(options: FitOptions) -> conditioning.ViaPoints:
    """The TCP's position at the mouth across the drinking phases (options.mouth)."""
    phases = drinking_phases(options)
    return conditioning.ViaPoints(phases, (0, 1, 2), np.tile(options.mouth, (len(phases), 1)),
                                  options.mouth_sd ** 2 * np.eye(3))


def split_units(omega: np.ndarray) -> np.ndarray:
    """(6, r') the task space of `omega` (6, r; orthonormal columns) spanned by position
    directions and rotation directions apart: per unit, the left singular vectors of its rows
    whose singular value s has s^2 > 1/2 (most of that latent direction lies in the unit).
    A direction of Omega mixing metres and radians makes P = Omega Omega^+ turn forces into
    moments (docs/learning.md); span(omega) is kept where it lies mostly in one unit."""
    blocks = []
    for rows in (slice(0, 3), slice(3, 6)):
        u, s, _ = np.linalg.svd(omega[rows], full_matrices=False)
        basis = np.zeros((6, int(np.sum(s**2 > 0.5))))
        basis[rows] = u[:, :basis.shape[1]]
        blocks.append(basis)
    return np.hstack(blocks)


def _block_diag(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.zeros((len(a), 6, 6))
    out[:, :3, :3], out[:, 3:, 3:] = a, b
    return out


def fit_schedule(demos: list[Trajectory], options: FitOptions = FitOptions()) -> Schedule:
    """Learn the controller's schedule from demonstrations."""
    if len(demos) < 2:
        raise ValueError(f"need at least 2 demonstrations, got {len(demos)}")
    r0 = orientation.to_rotation([d.quat[0] for d in demos]).mean()
    phases, ys = learning_states(demos, r0)
    durations = [d.duration for d in demos]
    prior = promp.fit(phases, ys, options.n_basis, durations)
    region = demonstrated_mouths(demos, prior, options)
    duration = prior.duration
    t = np.arange(0.0, duration + 1e-9, options.period)
    if len(t) < 2 or options.scalar_samples * len(t) > numbers.MAX_SCALAR_WORK:
        raise InputError(f"period {options.period:g} s over the demonstrations' {duration:.3f} s "
                         f"gives {len(t)} samples, with {options.scalar_samples} scalar samples "
                         f"each: expected at least 2, and at most {numbers.MAX_SCALAR_WORK:.0e} "
                         "scalar samples in all")
    z = t / duration
    mouth_gain = mouth_gain_rate = np.zeros((len(t), 3, 3))
    if options.mouth is not None:
        via = mouth_via_points(options)
        mouth_gain, mouth_gain_rate = conditioning.gain_on_values(prior, via, z)
        prior = conditioning.condition_promp(prior, via, coupled=False)
    mean, rate, cov = prior.mean(z), prior.velocity(z), prior.cov(z)
    cov_pos = cov[:, :3, :3]
    cov_ori = np.array([orientation.geometric_covariance(m[3:], c[3:, 3:], r0,
                                                         samples=options.scalar_samples,
                                                         rng=np.random.default_rng(k))
                        for k, (m, c) in enumerate(zip(mean, cov))])
    lam_pos, lam_ori = stiffness.eigen_range(cov_pos), stiffness.eigen_range(cov_ori)
    kp_pos = stiffness.stiffness(cov_pos, options.position_range, lam_pos)
    kp_ori = stiffness.stiffness(cov_ori, options.orientation_range, lam_ori)
    cut = [0, 0]
    if options.limit_stiffness_rate:  # Kronander-Billard at half of (i)'s largest alpha
        masses = options.check_masses()
        for k, (block, design) in enumerate(((kp_pos, options.mass), (kp_ori, options.inertia))):
            d = stiffness.damping(block, design, options.zeta)
            alpha = 0.5 * float(np.linalg.eigvalsh(d).min()) / masses[k]
            limited, cut[k] = stability.limit_rate(t, block, masses[k], design, options.zeta,
                                                   alpha)
            block[:] = limited
    kp = _block_diag(kp_pos, kp_ori)
    kd = _block_diag(stiffness.damping(kp_pos, options.mass, options.zeta),
                     stiffness.damping(kp_ori, options.inertia, options.zeta))

    start = np.mean([y[0] for y in ys], axis=0)
    relative = without_the_mouth(phases, [y - start for y in ys], demos, options.n_basis)
    ratio = drpromp.information_ratio(np.vstack(relative))
    r = options.r or drpromp.choose_r(np.vstack(relative), options.keep)
    latent = drpromp.fit(phases, relative, r, options.n_basis)
    # Omega is learnt in (position, eps) coordinates; the controller's errors are
    # (position, rotation vector): d theta = 2 R0 d eps near R0 (orientation.rotation_from_eps_map).
    to_cartesian = np.eye(6)
    to_cartesian[3:, 3:] = orientation.rotation_from_eps_map(r0)
    omega, _ = np.linalg.qr(to_cartesian @ latent.omega)
    if options.split_units:
        omega = split_units(omega)

    meta = {
        "vic_version": vic.__version__, "r": r, "information_ratio": ratio.tolist(),
        "keep": options.keep, "period": options.period, "duration": duration,
        "n_basis": options.n_basis, "position_range": list(options.position_range),
        "orientation_range": list(options.orientation_range),
        "lambda_pos": list(lam_pos), "lambda_ori": list(lam_ori),
        "damping": {"mass": options.mass, "inertia": options.inertia, "zeta": options.zeta},
        "stiffness_rate_limited": {"samples_cut": cut,
                                   "apparent_masses": list(options.check_masses())}
        if options.limit_stiffness_rate else None,
        "scalar_samples": options.scalar_samples, "r0_quat": orientation.to_quat(r0).tolist(),
        "em_iterations": len(latent.log_likelihood),
        "demonstrated_mouths": region,
        "conditioned": None if options.mouth is None else {
            "mouth": list(options.mouth), "mouth_sd": options.mouth_sd,
            "phases": drinking_phases(options).tolist()},
        "sources": [d.source for d in demos],
    }
    return Schedule(
        t=t, ref_pos=mean[:, :3], ref_quat=orientation.absolute_quat(mean[:, 3:], r0),
        ref_vel=np.column_stack([rate[:, :3], angular_velocity(mean[:, 3:], rate[:, 3:], r0)]),
        kp=kp, kd=kd, cov_pos=cov_pos, cov_ori=cov_ori,
        mouth_gain=mouth_gain, mouth_gain_rate=mouth_gain_rate,
        omega=omega, omega_pinv=np.linalg.pinv(omega),
        online=np.array([*lam_pos, *lam_ori, options.mass, options.inertia, options.zeta,
                         *(options.mouth or (0.0, 0.0, 0.0))]),
        meta=meta)
