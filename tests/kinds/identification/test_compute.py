"""The identification of a planar 2R: exact without noise, calibrated intervals with noise."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import sympy as sp

from armkit.analysis.identification import coverage
from armkit.kinds.identification import compute


def test_noiseless_measurements_give_the_true_coefficients(noiseless):
    _, result = noiseless
    base, identified = result.model.base, result.model.identified
    assert [str(s) for s in base.symbols] == ["a1", "a2", "a3", "a4", "a5"]
    assert result.full_rank == base.rank == 5  # independent columns, symbolic and numeric
    assert [str(s) for s in identified.symbols] == ["a1", "a2", "a3", "a4"]
    (dropped, relation), = identified.relations()  # a5 = g0 a2 / l1: l1, g0 are known
    assert str(dropped) == "a5" and sp.simplify(relation - sp.Symbol("a2", real=True)
                                                * sp.Symbol("g0", positive=True)
                                                / sp.Symbol("l1", real=True)) == 0
    assert result.estimate.rank == identified.rank == 4
    truth = result.model.beta_true
    np.testing.assert_allclose(result.estimate.values, truth, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(result.predicted, result.validation.tau_true,
                               atol=1e-8)


def test_true_coefficients_are_the_definitions_at_the_parameter_values(noiseless):
    inputs, result = noiseless
    p = {s.name: v for s, v in inputs.robot.params.items()}
    l1, l2 = p["l1"], 0.4
    expected = [p["I1"] + p["I2"] + p["m1"] * p["d1"] ** 2 + p["m2"] * (l1**2 + p["d2"] ** 2),
                p["m2"] * l1 * p["d2"], p["I2"] + p["m2"] * p["d2"] ** 2,
                p["g0"] * (p["m1"] * p["d1"] + p["m2"] * l1), p["g0"] * p["m2"] * p["d2"]]
    np.testing.assert_allclose(result.model.theta_true, expected, rtol=1e-12)
    np.testing.assert_allclose(result.model.beta_true, expected[:4], rtol=1e-12)
    assert l2 == 0.4  # the second link's length is a number: known, in no coefficient


def test_intervals_hold_in_95_percent_of_200_seeded_noisy_runs(noiseless):
    """One stacked regressor, 200 noise draws: the 95 % intervals cover at their rate.

    Each interval covers with probability exactly 0.95 (Gaussian noise of known σ), so the
    observed rate over 200 runs × 5 parameters is binomial around 0.95; the bound below is
    3.5 standard deviations under it (a real miscalibration, e.g. σ off by 30 %, fails it:
    checked at the end).
    """
    _, result = noiseless
    W, beta = result.excitation.W, result.model.beta_true
    sigma = np.array([0.2, 0.1])
    covered = coverage(W, beta, sigma, 200, np.random.default_rng(2024))
    r = beta.size
    sd = np.sqrt(0.95 * 0.05 / (200 * r))
    assert covered.shape == (200, r)
    assert covered.mean() >= 0.95 - 3.5 * sd
    assert covered.mean(axis=0).min() >= 0.95 - 3.5 * np.sqrt(0.95 * 0.05 / 200)
    assert covered.mean() <= 0.95 + 3.5 * sd  # not too wide either
    wrong = coverage(W, beta, sigma, 200, np.random.default_rng(2024), actual=1.3 * sigma)
    assert wrong.mean() < 0.95 - 3.5 * sd  # intervals 30 % too narrow are caught


def test_friction_joins_the_regressor_as_extra_columns(noiseless, monkeypatch):
    """The hook: a model's friction torque becomes Fv, Fs columns, identified exactly."""
    inputs, _ = noiseless
    robot = inputs.robot
    dq1, dq2 = robot.dq
    friction = sp.Matrix([sp.Rational(3, 10) * dq1 + sp.Rational(1, 5) * sp.sign(dq1),
                          sp.Rational(1, 2) * dq2])
    monkeypatch.setattr(compute, "friction_of", lambda eom: friction)
    result = compute.identify(inputs)
    names = [str(s) for s in result.model.base.symbols]
    assert names == ["a1", "a2", "a3", "a4", "a5", "Fv1", "Fs1", "Fv2"]
    identified = [str(s) for s in result.model.identified.symbols]
    assert identified == ["a1", "a2", "a3", "a4", "Fv1", "Fs1", "Fv2"]
    np.testing.assert_allclose(result.model.beta_true[4:], [0.3, 0.2, 0.5])
    np.testing.assert_allclose(result.estimate.values, result.model.beta_true, rtol=1e-8,
                               atol=1e-10)


def test_a_poor_excitation_is_reported_rank_deficient(noiseless):
    inputs, _ = noiseless
    still = replace(inputs.excitation, trajectory=type(inputs.excitation.trajectory)
                    .from_expressions([sp.Float(0.3), sp.Float(0.2)]))
    result = compute.identify(replace(inputs, excitation=still))
    assert result.estimate.rank < result.model.identified.rank
    assert result.full_rank < result.model.base.rank
