"""Least squares on a stacked regressor: exactness, weights, the covariance it states."""

from __future__ import annotations

import numpy as np

from armkit.analysis.identification import least_squares
from armkit.analysis.identification.estimation import numeric_rank, z_quantile


def _problem(rng: np.random.Generator, samples: int = 150):
    W = rng.standard_normal((samples * 2, 3)) * np.array([1.0, 5.0, 0.2])
    return W, np.array([1.5, -0.2, 3.0])


def test_exact_data_give_the_parameters_and_no_intervals():
    W, beta = _problem(np.random.default_rng(0))
    found = least_squares(W, (W @ beta).reshape(-1, 2), np.zeros(2))
    np.testing.assert_allclose(found.values, beta, rtol=1e-12)
    assert found.rank == 3 and np.all(found.std == 0) and np.isnan(found.chi2_ratio)
    np.testing.assert_allclose(found.interval[:, 0], found.interval[:, 1])


def test_the_stated_covariance_is_the_spread_of_the_estimates():
    """Weighted least squares (σ differs per joint): the sample covariance of 600 estimates."""
    rng = np.random.default_rng(1)
    W, beta = _problem(rng)
    sigma = np.array([0.5, 0.05])
    estimates, stated = [], None
    for _ in range(600):
        tau = W @ beta + rng.standard_normal(W.shape[0]) * np.tile(sigma, W.shape[0] // 2)
        found = least_squares(W, tau.reshape(-1, 2), sigma)
        estimates.append(found.values)
        stated = found.covariance
    spread = np.cov(np.array(estimates).T)
    np.testing.assert_allclose(np.diag(spread), np.diag(stated), rtol=0.2)
    plain = np.linalg.inv(W.T @ W) * 0.5**2  # unweighted with the larger σ: worse
    assert np.all(np.diag(stated) < np.diag(plain))


def test_rank_and_quantile():
    W, _ = _problem(np.random.default_rng(2))
    assert numeric_rank(np.column_stack([W, W[:, 0] - 2 * W[:, 1]])) == 3
    assert abs(z_quantile(0.95) - 1.959963985) < 1e-8
