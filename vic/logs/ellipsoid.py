"""The stiffness ellipsoid at the TCP: the position block of K_P as a scaled, rotated sphere
(docs/log.md, topic /stiffness/ellipsoid)."""

from __future__ import annotations

import numpy as np

from vic.logs import topics as T


def quaternion_from_matrix(rot: np.ndarray) -> np.ndarray:
    """(n, 4) unit quaternions, w, x, y, z with w >= 0, of rotation matrices (n, 3, 3), from
    the largest of 1 + trace and 1 + 2 R_ii - trace (so no division by a small number).
    Written here, not taken from scipy: the log writer process would import
    scipy.spatial.transform for it, 0.4 s at every run's start."""
    r = rot
    trace = r[:, 0, 0] + r[:, 1, 1] + r[:, 2, 2]
    candidates = np.stack([1 + trace, 1 + 2 * r[:, 0, 0] - trace, 1 + 2 * r[:, 1, 1] - trace,
                           1 + 2 * r[:, 2, 2] - trace], axis=1)  # 4 w^2, 4 x^2, 4 y^2, 4 z^2
    pick = np.argmax(candidates, axis=1)
    square = candidates[np.arange(len(r)), pick]  # 4 w^2, 4 x^2, 4 y^2 or 4 z^2
    a, b, c = r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]  # 4 w x, y, z
    d, e, f = r[:, 0, 1] + r[:, 1, 0], r[:, 0, 2] + r[:, 2, 0], r[:, 1, 2] + r[:, 2, 1]  # 4 xy, xz, yz
    rows = np.stack([np.stack([square, a, b, c], 1), np.stack([a, square, d, e], 1),
                     np.stack([b, d, square, f], 1), np.stack([c, e, f, square], 1)])
    # 4 q_k q for the chosen component k; divided by 2 |2 q_k| it is q up to sign
    quat = rows[pick, np.arange(len(r))] / (2 * np.sqrt(square)[:, None])
    quat *= np.where(quat[:, :1] < 0, -1.0, 1.0)
    return quat / np.linalg.norm(quat, axis=1, keepdims=True)


def principal_axes(k_pos: np.ndarray, scale: float = T.ELLIPSOID_SCALE
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Per K_P position block (n, 3, 3), N/m: the ellipsoid's axes, a rotation (n, 3, 3) with
    the eigenvectors as columns (right-handed), and its diameters along them (n, 3), m:
    `scale` (m per N/m; the robot's, ellipsoid_scale) times the eigenvalues, smallest first."""
    k = (k_pos + np.swapaxes(k_pos, 1, 2)) / 2
    values, vectors = np.linalg.eigh(k)
    vectors[:, :, 2] *= np.sign(np.linalg.det(vectors))[:, None]  # a rotation, not a reflection
    return vectors, scale * values


def ellipsoid_scale(gain_scale: float) -> float:
    """m per N/m for a robot whose position gains are `gain_scale` times the WAM's
    (vic.controller.gains): the same ellipsoid at the same share of its stiffness range."""
    return T.ELLIPSOID_SCALE / gain_scale


def stiffness_ellipsoids(k_pos: np.ndarray, scale: float = T.ELLIPSOID_SCALE
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Per K_P position block (n, 3, 3): principal_axes as a quaternion (n, 4), w, x, y, z, and
    the diameters (n, 3), m."""
    axes, sizes = principal_axes(k_pos, scale)
    return quaternion_from_matrix(axes), sizes
