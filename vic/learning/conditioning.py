"""Gaussian conditioning of a ProMP's weights on via-points (Paraschos et al. 2013, their
Eqs. 5-6; docs/learning.md).

The weights w ~ N(mu_w, Sigma_w) and a trajectory's values at via-points are jointly
Gaussian, y = H^T w + noise (H (W, K): the basis of each via-point's value, K values in all).
Observing y* with covariance Sigma* gives

    L = Sigma_w H (Sigma* + H^T Sigma_w H)^-1
    mu_w' = mu_w + L (y* - H^T mu_w),   Sigma_w' = Sigma_w - L H^T Sigma_w.

Sigma_w' does not depend on y*: where the via-points are is what shrinks the covariance
(and so raises the stiffness of Eqs. 11-13 there), not what they are. mu_w' is affine in y*.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vic.learning.drpromp import DRProMP
from vic.learning.promp import ProMP, basis, basis_rate


def condition(mean_w: np.ndarray, cov_w: np.ndarray, h: np.ndarray, y: np.ndarray,
              cov_y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The weights' mean (W,) and covariance (W, W) given the values y (K,) = h^T w, h (W, K),
    observed with covariance cov_y (K, K)."""
    gain, s = _gain(cov_w, h, cov_y)
    cov = cov_w - gain @ s @ gain.T  # = Sigma_w - L h^T Sigma_w, kept symmetric
    return mean_w + gain @ (y - h.T @ mean_w), (cov + cov.T) / 2


def _gain(cov_w: np.ndarray, h: np.ndarray, cov_y: np.ndarray) -> tuple[np.ndarray, ...]:
    """L (W, K) = Sigma_w h S^-1, by a solve with the symmetric S = Sigma* + h^T Sigma_w h;
    and S."""
    s = cov_y + h.T @ cov_w @ h
    return np.linalg.solve(s, h.T @ cov_w).T, s


def _rows(n_basis: int, dims) -> np.ndarray:
    """The weights' indices of DoF `dims` (per-DoF stacked, promp.py)."""
    return np.concatenate([np.arange(d * n_basis, (d + 1) * n_basis) for d in sorted(set(dims))])


@dataclass(frozen=True)
class ViaPoints:
    """Values of some of a ProMP's DoF at some phases: `values` (P, len(dims)) at `phases`
    (P,), each observed with covariance `cov` (len(dims), len(dims))."""

    phases: np.ndarray
    dims: tuple[int, ...]
    values: np.ndarray
    cov: np.ndarray

    def stacked(self) -> tuple[np.ndarray, np.ndarray]:
        """y (P * len(dims),), point-major, and its block-diagonal covariance."""
        p = len(self.phases)
        return np.asarray(self.values, float).ravel(), np.kron(np.eye(p), self.cov)


def via_basis(phases: np.ndarray, dims: tuple[int, ...], n_dims: int, n_basis: int) -> np.ndarray:
    """H (n_dims * n_basis, P * len(dims)): the column of via-point p, DoF d picks DoF d's block
    of the per-DoF stacked weights (promp.py) with the basis at phase p."""
    phi = basis(np.asarray(phases, float), n_basis)  # (P, N)
    h = np.zeros((n_dims * n_basis, len(phases) * len(dims)))
    for p, row in enumerate(phi):
        for k, d in enumerate(dims):
            h[d * n_basis:(d + 1) * n_basis, p * len(dims) + k] = row
    return h


def condition_promp(model: ProMP, via: ViaPoints, coupled: bool = True) -> ProMP:
    """The ProMP conditioned on the via-points. `coupled` False conditions the weights of the
    via-points' DoF alone, as if the others were independent of them (their mean and
    covariance stay the demonstrations', the cross-covariance 0): a correlation that a few
    demonstrations show by chance then does not carry a via-point far from them into the
    other DoF (docs/learning.md)."""
    n = model.n_basis
    h = via_basis(via.phases, via.dims, model.dims, n)
    y, cov_y = via.stacked()
    if coupled:
        mean, cov = condition(model.mean_w, model.cov_w, h, y, cov_y)
        return ProMP(mean, cov, n, model.duration)
    rows = _rows(n, via.dims)
    block = np.ix_(rows, rows)
    part_mean, part_cov = condition(model.mean_w[rows], model.cov_w[block], h[rows], y, cov_y)
    mean, cov = model.mean_w.copy(), model.cov_w.copy()
    mean[rows] = part_mean
    cov[rows, :] = 0.0
    cov[:, rows] = 0.0
    cov[block] = part_cov
    return ProMP(mean, cov, n, model.duration)


def gain_on_values(model: ProMP, via: ViaPoints, phases: np.ndarray) -> tuple[np.ndarray, ...]:
    """How condition_promp(model, via, coupled=False)'s mean at `phases` (P,) moves with the
    via-points' values when every via-point takes the same value v (len(dims),): d mean /
    d v (P, len(dims), len(dims)) and its time derivative (1/s, at the mean duration). The
    mean is affine in v, so mean(v') = mean(v) + G (v' - v) exactly (the FMU's online
    conditioning: docs/fmu.md)."""
    n, dims = model.n_basis, sorted(set(via.dims))
    rows = _rows(n, dims)
    h = via_basis(via.phases, via.dims, model.dims, n)[rows]
    gain, _ = _gain(model.cov_w[np.ix_(rows, rows)], h, via.stacked()[1])  # (len(rows), K)
    tile = np.tile(np.eye(len(via.dims)), (len(via.phases), 1))  # d y* / d v
    per_value = (gain @ tile).reshape(len(dims), n, len(via.dims))  # (DoF, basis, value)
    z = np.asarray(phases, float)
    g = np.einsum("pi,div->pdv", basis(z, n), per_value)
    rate = np.einsum("pi,div->pdv", basis_rate(z, n), per_value) / model.duration
    return g, rate


def latent_basis(model: DRProMP, phases: np.ndarray, dims: tuple[int, ...]) -> np.ndarray:
    """H (r N, P * len(dims)) of the latent model, y_t = Omega x_t, x_t = W^T phi_t
    (drpromp.py; its weights vec(W), column-major): the rows `dims` of Omega Phi_t^T."""
    phi = basis(np.asarray(phases, float), model.n_basis)  # (P, N)
    omega = model.omega[list(dims)]  # (len(dims), r)
    # y_d = sum_a omega[d, a] phi . W[:, a]: weight (a, i) at a * N + i
    return np.concatenate([np.kron(omega, row).T for row in phi], axis=1)


def condition_latent(model: DRProMP, via: ViaPoints, offset: np.ndarray | None = None) -> DRProMP:
    """The DR-ProMP conditioned on the via-points; `offset` (D,) is subtracted from the values
    first (the latent model is fitted to y - y_start: fit.py)."""
    h = latent_basis(model, via.phases, via.dims)
    values = np.asarray(via.values, float)
    if offset is not None:
        values = values - np.asarray(offset, float)[list(via.dims)]
    y, cov_y = ViaPoints(via.phases, via.dims, values, via.cov).stacked()
    mean, cov = condition(model.mean_w, model.cov_w, h, y, cov_y)
    return DRProMP(model.omega, mean, cov, model.sigma2, model.n_basis, model.log_likelihood)


def outside(region: dict, mouth: np.ndarray) -> float:
    """m: how far `mouth` (3,) is outside the box `region` (fit.demonstrated_mouths; 0 inside)."""
    low, high = np.asarray(region["low"]), np.asarray(region["high"])
    return float(np.linalg.norm(np.maximum(low - mouth, 0) + np.maximum(mouth - high, 0)))
