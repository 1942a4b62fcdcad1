r"""The stacked regressor, the least-squares estimate and its confidence intervals.

Measurements at times :math:`t_1 \ldots t_N` stack into

.. math::

    W = \begin{pmatrix} Y_B(q(t_1), \dot q(t_1), \ddot q(t_1)) \\ \vdots \\
        Y_B(q(t_N), \dot q(t_N), \ddot q(t_N)) \end{pmatrix}, \qquad
    \tau = W \beta + \varepsilon,\quad \varepsilon_{k,i} \sim \mathcal N(0, \sigma_i^2),

and the (weighted) least-squares estimate is :math:`\hat\beta = (W^T\Sigma^{-1}W)^{-1}
W^T\Sigma^{-1}\tau` (:math:`= W^+\tau` for equal :math:`\sigma_i`), with covariance
:math:`(W^T\Sigma^{-1}W)^{-1}` (:math:`\sigma^2 (W^TW)^{-1}`) and the two-sided
confidence interval :math:`\hat\beta_k \pm z_{(1+\ell)/2}\,\sigma_{\hat\beta_k}` at level
:math:`\ell` (Siciliano et al., Sec. 7.2.3; Gautier & Khalil 1990).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from armkit.numeric.arrays import frozen


def stack(regressor: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray],
          q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
    """Return the stacked regressor W, shape (N n, r), rows time-major (all joints at t_1 first).

    Parameters
    ----------
    regressor : callable
        Batched ``Y(q, dq, ddq)`` returning shape ``(N, n, r)``.
    q, dq, ddq : ndarray, shape (N, n)
    """
    Y = np.asarray(regressor(q, dq, ddq), dtype=float)
    return Y.reshape(Y.shape[0] * Y.shape[1], Y.shape[2])


def _weights(sigma_rows: np.ndarray) -> np.ndarray:
    """Row weights ``1/σ`` (ones when there is no noise)."""
    return np.ones_like(sigma_rows) if not np.any(sigma_rows > 0) else 1.0 / sigma_rows


def z_quantile(level: float) -> float:
    r"""Two-sided standard-normal quantile :math:`z_{(1+\ell)/2}` (1.959964 for 0.95)."""
    from statistics import NormalDist

    return float(NormalDist().inv_cdf(0.5 * (1.0 + level)))


@dataclass(frozen=True)
class Estimate:
    r"""A least-squares estimate of the base parameters.

    Attributes
    ----------
    values : ndarray, shape (r,)
        :math:`\hat\beta` (SI units of each parameter).
    covariance : ndarray, shape (r, r)
        :math:`(W^T\Sigma^{-1}W)^{-1}` (zero without noise).
    std : ndarray, shape (r,)
        Standard deviations :math:`\sigma_{\hat\beta_k}`.
    interval : ndarray, shape (r, 2)
        Lower and upper bounds of the confidence interval at ``level``.
    level : float
    rank : int
        Numeric rank of W (QR with column pivoting).
    condition : float
        2-norm condition number of W.
    residual_rms : ndarray, shape (n,)
        RMS of :math:`\tau - W\hat\beta` per joint [N m or N].
    chi2_ratio : float
        Weighted residual sum of squares over its degrees of freedom (≈ 1 when the noise
        is what ``σ`` says; nan without noise).
    """

    values: np.ndarray
    covariance: np.ndarray
    std: np.ndarray
    interval: np.ndarray
    level: float
    rank: int
    condition: float
    residual_rms: np.ndarray
    chi2_ratio: float


def numeric_rank(W: np.ndarray, rtol: float = 1e-9) -> int:
    """Numeric rank of W from the diagonal of R in a column-pivoted QR (relative tolerance)."""
    from scipy.linalg import qr

    if W.size == 0:
        return 0
    R = qr(W, mode="r", pivoting=True)[0]
    diag = np.abs(np.diag(R))
    return int(np.sum(diag > rtol * max(diag[0], 1e-300)))


def least_squares(W: np.ndarray, tau: np.ndarray, sigma: np.ndarray,
                  level: float = 0.95) -> Estimate:
    """Estimate β from ``tau = W β + noise``.

    Parameters
    ----------
    W : ndarray, shape (N n, r)
    tau : ndarray, shape (N, n)
        Measured torques.
    sigma : ndarray, shape (n,)
        Noise standard deviation per joint (all zero: no noise, no intervals).
    level : float
        Confidence level of the intervals.
    """
    N, n = tau.shape
    sigma_rows = np.tile(np.asarray(sigma, dtype=float), N)
    w = _weights(sigma_rows)
    Ww = W * w[:, None]
    values = np.linalg.lstsq(Ww, tau.reshape(-1) * w, rcond=None)[0]
    noisy = bool(np.any(sigma_rows > 0))
    covariance = np.linalg.pinv(Ww.T @ Ww) if noisy else np.zeros((W.shape[1],) * 2)
    std = np.sqrt(np.clip(np.diag(covariance), 0.0, None))
    half = z_quantile(level) * std
    residual = (tau.reshape(-1) - W @ values).reshape(N, n)
    dof = max(W.shape[0] - W.shape[1], 1)
    chi2 = float(np.sum((residual.reshape(-1) * w) ** 2) / dof) if noisy else float("nan")
    return Estimate(frozen(values), frozen(covariance), frozen(std),
                    frozen(np.stack([values - half, values + half], axis=-1)), level,
                    numeric_rank(W), float(np.linalg.cond(W)),
                    frozen(np.sqrt(np.mean(residual**2, axis=0))), chi2)


def coverage(W: np.ndarray, beta: np.ndarray, sigma: np.ndarray, draws: int,
             rng: np.random.Generator, level: float = 0.95,
             actual: np.ndarray | None = None) -> np.ndarray:
    """Whether each parameter lies in its own confidence interval, for ``draws`` noise draws.

    One stacked regressor, all draws at once: ``tau_k = W β + σ ε_k``. The intervals use
    ``sigma``; the noise drawn has ``actual`` (default ``sigma``): a noise larger than
    assumed shows as a coverage below ``level``.

    Returns
    -------
    ndarray of bool, shape (draws, r)
    """
    rows = W.shape[0]
    sigma_rows = np.tile(np.asarray(sigma, dtype=float), rows // len(sigma))
    w = _weights(sigma_rows)
    Ww = W * w[:, None]
    actual_rows = sigma_rows if actual is None else np.tile(np.asarray(actual, dtype=float),
                                                            rows // len(sigma))
    noise = rng.standard_normal((draws, rows)) * actual_rows
    tau = (W @ beta)[None, :] + noise
    pinv = np.linalg.pinv(Ww)
    estimates = (tau * w) @ pinv.T
    std = np.sqrt(np.diag(np.linalg.inv(Ww.T @ Ww)))
    return np.abs(estimates - beta) <= z_quantile(level) * std
