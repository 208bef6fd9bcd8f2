"""Dimensionality-reduced ProMP (paper Eqs. 6-9), fitted by expectation-maximisation.

Model, per demonstration j with Y_j (T_j, 6) and basis Phi_j (T_j, N):
    Y_j = Phi_j W_j Omega^T + E,   vec(W_j) = w_j ~ N(mu_w, Sigma_w) (r N,),
    rows of E ~ N(0, diag(sigma2)).
So the latent state is x_t = W^T phi_t (r,) and y_t = Omega x_t (Eq. 6-8). EM (after Colome et
al. 2014): the E-step gives each w_j's Gaussian posterior, the M-step updates mu_w, Sigma_w,
Omega and sigma2 in closed form. Omega is only defined up to an invertible r x r map: it is
orthonormalised after every M-step (QR) and the rest absorbed into w. Initialised from PCA.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vic.learning.promp import basis


def information_ratio(y: np.ndarray) -> np.ndarray:
    """(D,) cumulative share of the singular values of the stacked data y (S, D)."""
    s = np.linalg.svd(y, compute_uv=False)
    return np.cumsum(s) / s.sum()


def choose_r(y: np.ndarray, keep: float = 0.95) -> int:
    """The paper's rule: the least r whose singular values hold at least `keep` of the sum."""
    return int(np.searchsorted(information_ratio(y), keep - 1e-12) + 1)


@dataclass
class DRProMP:
    omega: np.ndarray  # (D, r), orthonormal columns
    mean_w: np.ndarray  # (r N,)
    cov_w: np.ndarray  # (r N, r N)
    sigma2: np.ndarray  # (D,) noise variances
    n_basis: int
    log_likelihood: list[float] = field(default_factory=list)  # per EM iteration

    @property
    def r(self) -> int:
        return self.omega.shape[1]

    def null_projector(self) -> np.ndarray:
        """(D, D) I - Omega Omega^+, the projector onto the task-redundant directions."""
        return np.eye(self.omega.shape[0]) - self.omega @ np.linalg.pinv(self.omega)


def _vec(m):  # column-major vec of an (N, r) matrix
    return m.T.ravel()


def _unvec(v, n):
    return v.reshape(-1, n).T


def _e_step(model: DRProMP, phis, ys):
    """Posterior means and covariances of each w_j, and the data log-likelihood."""
    n = model.n_basis
    dinv = 1.0 / model.sigma2
    g = (model.omega.T * dinv) @ model.omega
    prior_prec = np.linalg.inv(model.cov_w)
    _, logdet_prior = np.linalg.slogdet(model.cov_w)
    means, covs, loglik = [], [], 0.0
    for phi, y in zip(phis, ys):
        ptp = phi.T @ phi
        prec = prior_prec + np.kron(g, ptp)
        cov = np.linalg.inv(prec)
        b = _vec(phi.T @ (y * dinv) @ model.omega)
        means.append(cov @ (prior_prec @ model.mean_w + b))
        covs.append(cov)
        # log N(vec Y; A mu_w, A Sigma_w A^T + D (x) I) by Woodbury and the determinant lemma
        res = y - phi @ _unvec(model.mean_w, n) @ model.omega.T
        beta = _vec(phi.T @ (res * dinv) @ model.omega)
        _, logdet_prec = np.linalg.slogdet(prec)
        quad = np.sum(res**2 * dinv) - beta @ cov @ beta
        logdet = len(y) * np.sum(np.log(model.sigma2)) + logdet_prior + logdet_prec
        loglik += -0.5 * (y.size * np.log(2 * np.pi) + logdet + quad)
    return means, covs, loglik


def _m_step(model: DRProMP, phis, ys, means, covs) -> None:
    n, r = model.n_basis, model.r
    mean_w = np.mean(means, axis=0)
    model.cov_w = np.mean([c + np.outer(m - mean_w, m - mean_w) for m, c in zip(means, covs)],
                          axis=0)
    model.mean_w = mean_w
    yx, xx, yy, count = 0.0, 0.0, 0.0, 0
    for phi, y, m, c in zip(phis, ys, means, covs):
        ex = phi @ _unvec(m, n)  # E[X] (T, r)
        eww = (c + np.outer(m, m)).reshape(r, n, r, n)
        xx = xx + np.einsum("ij,ajbi->ab", phi.T @ phi, eww)  # E[X^T X]
        yx = yx + y.T @ ex
        yy = yy + np.sum(y**2, axis=0)
        count += len(y)
    omega = yx @ np.linalg.inv(xx)
    model.sigma2 = np.maximum((yy - 2 * np.sum(yx * omega, axis=1)
                               + np.einsum("da,ab,db->d", omega, xx, omega)) / count, 1e-12)
    q, rr = np.linalg.qr(omega)
    k = np.kron(rr, np.eye(n))
    model.omega, model.mean_w, model.cov_w = q, k @ model.mean_w, k @ model.cov_w @ k.T


def fit(phases: list[np.ndarray], ys: list[np.ndarray], r: int, n_basis: int = 25,
        iterations: int = 100, tol: float = 1e-6) -> DRProMP:
    """Fit a DR-ProMP with latent dimension r to ys[j] (T_j, D) at phases[j] (T_j,)."""
    phis = [basis(z, n_basis) for z in phases]
    stacked = np.vstack(ys)
    _, _, vt = np.linalg.svd(stacked, full_matrices=False)
    omega = vt[:r].T
    w = []
    for phi, y in zip(phis, ys):
        x = y @ omega
        w.append(_vec(np.linalg.solve(phi.T @ phi + 1e-8 * np.eye(n_basis), phi.T @ x)))
    w = np.array(w)
    mean_w = w.mean(axis=0)
    cov_w = (w - mean_w).T @ (w - mean_w) / len(w)
    cov_w += 1e-6 * np.trace(cov_w) / len(cov_w) * np.eye(len(cov_w)) + 1e-12 * np.eye(len(cov_w))
    residual = stacked - stacked @ omega @ omega.T
    model = DRProMP(omega, mean_w, cov_w, np.maximum(residual.var(axis=0), 1e-10), n_basis)
    for _ in range(iterations):
        means, covs, loglik = _e_step(model, phis, ys)
        model.log_likelihood.append(loglik)
        if len(model.log_likelihood) > 1 and \
                abs(loglik - model.log_likelihood[-2]) < tol * abs(loglik):
            break
        _m_step(model, phis, ys, means, covs)
    return model
