"""Stiffness and damping from the ProMP covariance (paper Eqs. 11-13, 16).

Per 3x3 block (position, orientation) of Sigma_t, coupling dropped (Eq. 11): the eigenvalues
lambda of Sigma_t^-1 are rescaled on a log scale from the trajectory's range [lambda_min,
lambda_max] into [K_min, K_max] (Eq. 12), and K = V D V^T (Eq. 13; V orthonormal).
Damping: critical damping in the stiffness eigenbasis for a point mass m (position, kg) or a
rotor of inertia m (orientation, kg m^2): K_D = 2 zeta V sqrt(m D) V^T.
"""

from __future__ import annotations

import numpy as np

from vic.controller.gains import GAINS

# The WAM's ranges (another robot's: vic.learning.options.FitOptions.for_robot)
POSITION_RANGE = (GAINS["k_pos_min"][0], GAINS["k_pos_max"][0])  # N/m
ORIENTATION_RANGE = (GAINS["k_ori_min"][0], GAINS["k_ori_max"][0])  # Nm/rad


def eigen_range(covs: np.ndarray) -> tuple[float, float]:
    """(lambda_min, lambda_max) of the precisions Sigma^-1 over a trajectory of (P, 3, 3) covs."""
    lam = 1.0 / np.linalg.eigvalsh(covs)
    return float(lam.min()), float(lam.max())


def rescale(lam: np.ndarray, lam_range: tuple[float, float], k_range: tuple[float, float]):
    """Eq. (12): log-rescale precisions lam into the stiffness range k_range."""
    (lo, hi), (k_min, k_max) = np.log(lam_range), k_range
    if hi - lo < 1e-12:
        return np.full_like(lam, k_max)
    return k_min + (k_max - k_min) * (np.log(lam) - lo) / (hi - lo)


def stiffness(covs: np.ndarray, k_range, lam_range=None) -> np.ndarray:
    """(P, 3, 3) stiffness K = V D V^T (Eq. 13) from (P, 3, 3) covariance blocks.

    lam_range defaults to the trajectory's own range of precisions (eigen_range(covs)).
    """
    lam_range = eigen_range(covs) if lam_range is None else lam_range
    var, v = np.linalg.eigh(covs)  # Sigma = V diag(var) V^T, so Sigma^-1 has 1/var
    d = rescale(1.0 / var, lam_range, k_range)
    return np.einsum("pij,pj,pkj->pik", v, d, v)


def damping(k: np.ndarray, mass: float, zeta: float = 1.0) -> np.ndarray:
    """(P, 3, 3) K_D = 2 zeta V sqrt(mass D) V^T for stiffness (P, 3, 3)."""
    d, v = np.linalg.eigh(k)
    return np.einsum("pij,pj,pkj->pik", v, 2 * zeta * np.sqrt(mass * d), v)


def latent_gains(k: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Eq. (16): K~ = Omega^+ K Omega, (P, r, r) from (P, 6, 6) gains and Omega (6, r)."""
    return np.linalg.pinv(omega) @ k @ omega
