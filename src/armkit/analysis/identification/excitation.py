r"""Excitation trajectories: sampled joint motions and the optimized Fourier series.

A finite Fourier series per joint (Swevers, Ganseman, De Schutter, Van Brussel 1997),

.. math::

    q_i(t) = q_{0,i} + \sum_{l=1}^{L} \frac{a_{il}}{\omega_f l}\sin(\omega_f l t)
             - \frac{b_{il}}{\omega_f l}\cos(\omega_f l t), \qquad \omega_f = 2\pi f_0,

is periodic with period :math:`1/f_0`, so the trajectory can be repeated and averaged, and
its velocity and acceleration are exact. :func:`optimize_fourier` chooses
:math:`a_{il}, b_{il}` to minimize the condition number of the stacked regressor
:math:`W` along one period, keeping :math:`q_{\min} \le q(t) \le q_{\max}` and
:math:`|\dot q(t)| \le \dot q_{\max}` at every sample (each joint's harmonics are scaled
down by the factor that makes it touch its tightest limit, so every candidate is feasible).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from armkit.numeric.arrays import frozen


@dataclass(frozen=True)
class Samples:
    """A joint motion sampled in time.

    Attributes
    ----------
    t : ndarray, shape (N,)
        [s]
    q, dq, ddq : ndarray, shape (N, n)
        [rad or m, per s, per s^2]
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray


@dataclass(frozen=True)
class JointLimits:
    """Joint position and velocity limits (read-only arrays of shape (n,)).

    Attributes
    ----------
    q_min, q_max : ndarray
        [rad or m]
    dq_max : ndarray
        [rad/s or m/s], symmetric.
    """

    q_min: np.ndarray
    q_max: np.ndarray
    dq_max: np.ndarray

    def violations(self, samples: Samples, tol: float = 1e-9) -> list[str]:
        """Return one line per joint and limit the motion exceeds (empty: within limits)."""
        found = []
        for i in range(samples.q.shape[1]):
            lo, hi = samples.q[:, i].min(), samples.q[:, i].max()
            speed = np.abs(samples.dq[:, i]).max()
            if lo < self.q_min[i] - tol or hi > self.q_max[i] + tol:
                found.append(f"q{i + 1} spans [{lo:.4g}, {hi:.4g}] outside "
                             f"[{self.q_min[i]:.4g}, {self.q_max[i]:.4g}]")
            if speed > self.dq_max[i] + tol:
                found.append(f"|dq{i + 1}| reaches {speed:.4g} > {self.dq_max[i]:.4g}")
        return found


@dataclass(frozen=True)
class FourierSeries:
    r"""A finite Fourier series per joint (see the module).

    Attributes
    ----------
    base_frequency : float
        :math:`f_0` [Hz].
    offset : ndarray, shape (n,)
        :math:`q_0` [rad or m].
    sine, cosine : ndarray, shape (n, L)
        :math:`a_{il}`, :math:`b_{il}` [rad/s or m/s].
    """

    base_frequency: float
    offset: np.ndarray
    sine: np.ndarray
    cosine: np.ndarray

    @property
    def period(self) -> float:
        """:math:`1/f_0` [s]."""
        return 1.0 / self.base_frequency

    @property
    def harmonics(self) -> int:
        """L."""
        return int(self.sine.shape[1])

    def sample(self, t: np.ndarray) -> Samples:
        """Return q, dq, ddq at the times ``t`` (shape (N,))."""
        t = np.asarray(t, dtype=float)
        return _evaluate(_basis(self.base_frequency, self.harmonics, t), self.offset,
                         self.sine, self.cosine)

    def within(self, limits: JointLimits, t: np.ndarray) -> "FourierSeries":
        """Scale each joint's harmonics down (never up) until it is within ``limits`` at ``t``."""
        scale = _scale(self.sample(t), self.offset, limits)
        return replace(self, sine=frozen(self.sine * scale[:, None]),
                       cosine=frozen(self.cosine * scale[:, None]))


@dataclass(frozen=True)
class _Basis:
    """``sin``/``cos`` of every harmonic at every sample, and the harmonic rates."""

    t: np.ndarray
    sin: np.ndarray
    cos: np.ndarray
    rate: np.ndarray


def _basis(base_frequency: float, harmonics: int, t: np.ndarray) -> _Basis:
    rate = 2.0 * np.pi * base_frequency * np.arange(1, harmonics + 1)
    phase = t[:, None] * rate[None, :]
    return _Basis(t, np.sin(phase), np.cos(phase), rate)


def _evaluate(basis: _Basis, offset: np.ndarray, a: np.ndarray, b: np.ndarray) -> Samples:
    s, c, w = basis.sin, basis.cos, basis.rate
    q = offset + s @ (a / w).T - c @ (b / w).T
    dq = c @ a.T + s @ b.T
    ddq = -(s @ (a * w).T) + c @ (b * w).T
    return Samples(basis.t, q, dq, ddq)


def _scale(samples: Samples, offset: np.ndarray, limits: JointLimits) -> np.ndarray:
    """Per-joint factor in [0, 1] that brings the motion within ``limits``."""
    dev = samples.q - offset
    up, down = dev.max(axis=0), dev.min(axis=0)
    speed = np.abs(samples.dq).max(axis=0)
    tiny = 1e-300
    ratios = np.stack([np.where(up > 0, (limits.q_max - offset) / np.maximum(up, tiny), np.inf),
                       np.where(down < 0, (limits.q_min - offset) / np.minimum(down, -tiny),
                                np.inf),
                       np.where(speed > 0, limits.dq_max / np.maximum(speed, tiny), np.inf)])
    return np.clip(ratios.min(axis=0), 0.0, 1.0)


def _series(x: np.ndarray, base: FourierSeries) -> FourierSeries:
    n, L = base.sine.shape
    return replace(base, sine=frozen(x[: n * L].reshape(n, L)),
                   cosine=frozen(x[n * L:].reshape(n, L)))


def optimize_fourier(condition: Callable[[Samples], float], offset: np.ndarray,
                     limits: JointLimits, *, harmonics: int, base_frequency: float,
                     samples: int = 100, starts: int = 3, iterations: int = 60,
                     rng: np.random.Generator) -> tuple[FourierSeries, float]:
    """Minimize ``condition(samples)`` over the Fourier coefficients within ``limits``.

    Parameters
    ----------
    condition : callable
        The condition number of the stacked regressor along a sampled motion.
    offset : ndarray, shape (n,)
        :math:`q_0`, inside the limits.
    limits : JointLimits
    harmonics, base_frequency : int, float
        L and :math:`f_0` [Hz].
    samples : int
        Samples per period at which the regressor and the limits are evaluated.
    starts : int
        Random starting points (the best result is kept).
    iterations : int
        Iterations of L-BFGS-B per start (finite-difference gradients).
    rng : numpy.random.Generator

    Returns
    -------
    (FourierSeries, float)
        The best series (within the limits at the samples) and its condition number.
    """
    from scipy.optimize import minimize

    n = len(offset)
    t = np.arange(samples) / (samples * base_frequency)
    empty = np.zeros((n, harmonics))
    base = FourierSeries(base_frequency, frozen(offset), frozen(empty), frozen(empty))

    basis = _basis(base_frequency, harmonics, t)

    def objective(x: np.ndarray) -> float:
        a, b = x[: n * harmonics].reshape(n, harmonics), x[n * harmonics:].reshape(n, harmonics)
        raw = _evaluate(basis, offset, a, b)
        k = _scale(raw, offset, limits)
        motion = Samples(t, offset + (raw.q - offset) * k, raw.dq * k, raw.ddq * k)
        value = condition(motion)
        return float(np.log(value)) if np.isfinite(value) and value > 0 else 1e3

    scale = np.tile(np.repeat(limits.dq_max, harmonics), 2) / harmonics
    best = (np.inf, np.zeros(2 * n * harmonics))
    for _ in range(max(starts, 1)):
        x0 = rng.uniform(-1.0, 1.0, 2 * n * harmonics) * scale
        result = minimize(objective, x0, method="L-BFGS-B",
                          options={"maxiter": iterations, "eps": 1e-6})
        if result.fun < best[0]:
            best = (float(result.fun), np.asarray(result.x))
    series = _series(best[1], base).within(limits, t)
    return series, float(np.exp(best[0]))
