"""Orientation for learning, and its covariance, per the paper's appendix (Eqs. 27-31).

Orientations are learnt relative to the initial rotation R0: Q_rel = Q0^-1 Q (the tool's
rotation expressed in the initial tool frame), kept on the w >= 0 cover. The ProMP learns the
vector part eps of Q_rel; the scalar part follows from Eq. (28). Quaternions are (w, x, y, z).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from vic.model import quaternion as symbolic


def to_rotation(quat: np.ndarray) -> Rotation:
    """scipy Rotation of (..., 4) quaternions (w, x, y, z)."""
    return Rotation.from_quat(np.asarray(quat, float), scalar_first=True)


def to_quat(rot: Rotation) -> np.ndarray:
    """(..., 4) quaternions (w, x, y, z) of a scipy Rotation, on the w >= 0 cover."""
    quat = rot.as_quat(scalar_first=True)
    return np.where(quat[..., :1] < 0, -quat, quat)


def relative_vector_part(quat: np.ndarray, r0: Rotation) -> np.ndarray:
    """(T, 3) vector parts eps of Q_rel = R0^-1 Q for (T, 4) quaternions Q."""
    return to_quat(r0.inv() * to_rotation(quat))[..., 1:]


def scalar_part(eps: np.ndarray) -> np.ndarray:
    """Eq. (28): eta = cos(arcsin(|eps|)) = sqrt(1 - |eps|^2), for (..., 3) eps."""
    return np.cos(np.arcsin(np.clip(np.linalg.norm(eps, axis=-1), 0.0, 1.0)))


def absolute_quat(eps: np.ndarray, r0: Rotation) -> np.ndarray:
    """(..., 4) base-frame quaternions R0 * Q_rel(eps)."""
    rel = np.concatenate([scalar_part(eps)[..., None], eps], axis=-1)
    return to_quat(r0 * to_rotation(rel))


def quat_rate_matrix(quat: np.ndarray) -> np.ndarray:
    """(3, 4) H(Q) of Eq. (30): omega = 2 H dQ/dt, omega in the frame Q maps into."""
    return np.array(symbolic.quat_rate_matrix(quat))


def quaternion_covariance(mean_eps: np.ndarray, cov_eps: np.ndarray, *, samples: int = 0,
                          rng: np.random.Generator | None = None) -> np.ndarray:
    """(4, 4) covariance of the full quaternion (eta, eps) from that of eps (3, 3).

    samples = 0: analytic linearisation of Eq. (28), d eta / d eps = -eps^T / eta.
    samples > 0: the paper's way, the sample covariance of (eta(eps~), eps~) with
    eps~ ~ N(mean_eps, cov_eps) (the paper used 10 samples).
    """
    if samples == 0:
        eta = scalar_part(mean_eps)
        a = np.vstack([-mean_eps[None, :] / eta, np.eye(3)])
        return a @ cov_eps @ a.T
    rng = np.random.default_rng(0) if rng is None else rng
    eps = rng.multivariate_normal(mean_eps, cov_eps, size=samples)
    return np.cov(np.column_stack([scalar_part(eps), eps]), rowvar=False)


def geometric_covariance(mean_eps: np.ndarray, cov_eps: np.ndarray, r0: Rotation, **kw
                         ) -> np.ndarray:
    """(3, 3) covariance of the orientation as a small rotation vector in the base frame.

    Eq. (29): Sigma_geo = 2H Sigma_quat (2H)^T, H = H(Q_rel) of Eq. (30), in the R0 frame;
    Eq. (31): rotated into the base frame by R0. Keyword arguments go to
    quaternion_covariance (samples, rng).
    """
    quat = np.concatenate([[scalar_part(mean_eps)], mean_eps])
    two_h = 2 * quat_rate_matrix(quat)
    geo = two_h @ quaternion_covariance(mean_eps, cov_eps, **kw) @ two_h.T
    rot0 = r0.as_matrix()
    return rot0 @ geo @ rot0.T


def rotation_from_eps_map(r0: Rotation) -> np.ndarray:
    """(3, 3) map from small changes of eps at Q_rel = 1 to base-frame rotation vectors.

    At eps = 0 the linearised Eqs. (28)-(31) reduce to d theta = R0 (2 d eps).
    """
    return 2 * r0.as_matrix()
