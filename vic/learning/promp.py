"""Probabilistic movement primitives (paper Eqs. 4-5).

A ProMP over D degrees of freedom with N normalised Gaussian basis functions per DoF on the
phase z in [0, 1]: y(z) = Psi(z)^T w + eps, Psi(z)^T = I_D (x) phi(z)^T, w ~ N(mu_w, Sigma_w).
Demonstrations of different durations are normalised in time: z = t / duration.
Weights are stacked per DoF: w = [w_1 (N,); ...; w_D (N,)].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def basis(phase: np.ndarray, n: int, width: float | None = None) -> np.ndarray:
    """(P, n) normalised Gaussian basis functions at phases (P,); centres uniform on [0, 1].

    `width` is the Gaussians' standard deviation in phase (default: the centres' spacing).
    """
    centres = np.linspace(0.0, 1.0, n)
    width = 1.0 / (n - 1) if width is None else width
    g = np.exp(-0.5 * ((np.asarray(phase, float)[:, None] - centres) / width) ** 2)
    return g / g.sum(axis=1, keepdims=True)


def basis_rate(phase: np.ndarray, n: int, width: float | None = None) -> np.ndarray:
    """(P, n) derivative of `basis` with respect to the phase."""
    centres = np.linspace(0.0, 1.0, n)
    width = 1.0 / (n - 1) if width is None else width
    z = np.asarray(phase, float)[:, None]
    g = np.exp(-0.5 * ((z - centres) / width) ** 2)
    dg = -g * (z - centres) / width**2
    s, ds = g.sum(axis=1, keepdims=True), dg.sum(axis=1, keepdims=True)
    return (dg * s - g * ds) / s**2


def weights(phase: np.ndarray, y: np.ndarray, n: int, ridge: float = 1e-8) -> np.ndarray:
    """Ridge least-squares weights (D * n,) of one demonstration y (T, D) at phases (T,)."""
    phi = basis(phase, n)
    w = np.linalg.solve(phi.T @ phi + ridge * np.eye(n), phi.T @ y)  # (n, D)
    return w.T.ravel()


@dataclass(frozen=True)
class ProMP:
    mean_w: np.ndarray  # (D * N,)
    cov_w: np.ndarray  # (D * N, D * N)
    n_basis: int
    duration: float  # s, the demonstrations' mean duration: phase rate = 1 / duration

    @property
    def dims(self) -> int:
        return self.mean_w.size // self.n_basis

    def mean(self, phase: np.ndarray) -> np.ndarray:
        """(P, D) mean trajectory at phases (P,)."""
        return basis(phase, self.n_basis) @ self.mean_w.reshape(self.dims, -1).T

    def velocity(self, phase: np.ndarray) -> np.ndarray:
        """(P, D) time derivative of the mean (per second, at the mean duration)."""
        rate = basis_rate(phase, self.n_basis) @ self.mean_w.reshape(self.dims, -1).T
        return rate / self.duration

    def cov(self, phase: np.ndarray) -> np.ndarray:
        """(P, D, D) Sigma_t = Psi_t^T Sigma_w Psi_t (Eq. 5)."""
        phi = basis(phase, self.n_basis)
        blocks = self.cov_w.reshape(self.dims, self.n_basis, self.dims, self.n_basis)
        return np.einsum("pi,aibj,pj->pab", phi, blocks, phi)


def fit(phases: list[np.ndarray], ys: list[np.ndarray], n_basis: int = 25,
        durations: list[float] | None = None, ridge: float = 1e-8) -> ProMP:
    """Fit a ProMP to demonstrations ys[j] (T_j, D) at phases[j] (T_j,): per-demonstration
    ridge least squares, then the maximum-likelihood mean and covariance of the weights."""
    if len(ys) < 2:
        raise ValueError(f"a ProMP needs at least 2 demonstrations, got {len(ys)}")
    w = np.array([weights(z, y, n_basis, ridge) for z, y in zip(phases, ys)])
    mean = w.mean(axis=0)
    cov = (w - mean).T @ (w - mean) / len(w)
    duration = float(np.mean(durations)) if durations else 1.0
    return ProMP(mean, cov, n_basis, duration)
