"""Fourier excitation: exact derivatives, periodicity, limits, and the optimizer's progress."""

from __future__ import annotations

import numpy as np

from armkit.analysis.identification import FourierSeries, JointLimits, Samples, optimize_fourier
from armkit.numeric.arrays import frozen

LIMITS = JointLimits(frozen([-1.0, -0.5]), frozen([1.0, 1.5]), frozen([1.0, 2.0]))


def _series(rng: np.random.Generator) -> FourierSeries:
    return FourierSeries(0.5, frozen([0.0, 0.5]), frozen(rng.uniform(-1, 1, (2, 3))),
                         frozen(rng.uniform(-1, 1, (2, 3))))


def test_velocity_and_acceleration_are_the_derivatives_and_the_series_is_periodic():
    series = _series(np.random.default_rng(0))
    t = np.linspace(0.0, 2.0, 2001)
    s = series.sample(t)
    h = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(s.q, h, axis=0)[1:-1], s.dq[1:-1], atol=1e-4)
    np.testing.assert_allclose(np.gradient(s.dq, h, axis=0)[1:-1], s.ddq[1:-1], atol=1e-3)
    np.testing.assert_allclose(s.q[0], s.q[-1], atol=1e-12)  # period 1/f0 = 2 s


def test_within_scales_each_joint_down_to_its_tightest_limit():
    raw = _series(np.random.default_rng(1))
    series = FourierSeries(0.5, raw.offset, frozen(4 * raw.sine), frozen(4 * raw.cosine))
    t = np.linspace(0.0, 2.0, 400)
    assert len(LIMITS.violations(series.sample(t))) >= 2  # both joints outside at first
    inside = series.within(LIMITS, t)
    s = inside.sample(t)
    assert not LIMITS.violations(s)
    touched = [max(np.max(s.q[:, i]) - LIMITS.q_max[i], LIMITS.q_min[i] - np.min(s.q[:, i]),
                   np.max(np.abs(s.dq[:, i])) - LIMITS.dq_max[i]) for i in range(2)]
    np.testing.assert_allclose(touched, 0.0, atol=1e-12)
    small = FourierSeries(0.5, series.offset, frozen(series.sine * 1e-3),
                          frozen(series.cosine * 1e-3))
    np.testing.assert_array_equal(small.within(LIMITS, t).sine, small.sine)  # never up


def _condition(samples: Samples) -> float:
    """Return cond of a stand-in regressor, [q1, dq2, ddq1, sin q2] per sample."""
    W = np.stack([samples.q[:, 0], samples.dq[:, 1], samples.ddq[:, 0],
                  np.sin(samples.q[:, 1])], axis=-1)
    return float(np.linalg.cond(W))


def test_the_optimizer_lowers_the_condition_number_within_the_limits():
    offset = np.array([0.0, 0.5])
    rng = np.random.default_rng(4)
    t = np.arange(40) / (40 * 0.5)
    start = FourierSeries(0.5, frozen(offset), frozen(rng.uniform(-0.3, 0.3, (2, 2))),
                          frozen(rng.uniform(-0.3, 0.3, (2, 2)))).within(LIMITS, t)
    series, cond = optimize_fourier(_condition, offset, LIMITS, harmonics=2,
                                    base_frequency=0.5, samples=40, starts=1, iterations=15,
                                    rng=np.random.default_rng(4))
    assert not LIMITS.violations(series.sample(t))
    assert np.isclose(cond, _condition(series.sample(t)), rtol=1e-9)
    assert cond < _condition(start.sample(t))
