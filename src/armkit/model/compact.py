r"""Compact dynamics of spatial chains with numeric parameters, in Fourier form.

With numbers for every parameter, each kinematic quantity of a serial chain is a finite
sum of terms :math:`q_P^{p}\,(a\cos(k\cdot q) + b\sin(k\cdot q))`, with integer
frequency vectors :math:`k` over the revolute joints (e.g. :math:`\cos(2q_2 + 2q_3)`) and
integer powers :math:`p` of the prismatic joint variables. :class:`Fourier` holds such sums
as NumPy arrays, so products, sums and derivatives are exact array operations
(``cos^2 + sin^2 = 1`` cancels by construction, no ``trigsimp``). The inertia matrix is
built body by body with the link Jacobians expressed in the body's own frame (Siciliano
et al., Sec. 7.2; the base rotation about the first joint drops out), from the chain
description ``Robot.chain`` (:mod:`armkit.model.chain`: DH and URDF chains alike); the
Christoffel symbols come from term-wise derivatives, and the result is printed collected by
joint-angle sums.

Precision: coefficients are computed and kept in full double precision, and printed with
17 significant digits (the float64 value exactly). A term is dropped only when it is
round-off of an exact cancellation: every term carries the sum of the absolute values of
the contributions that formed it, and a coefficient below :data:`ROUNDOFF` times that sum
is zero to double precision.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import sympy as sp

ROUNDOFF = 1024 * float(np.finfo(float).eps)
"""A coefficient whose size is below this fraction of the summed size of its contributions
is round-off of an exact cancellation (about 2.3e-13)."""

@dataclass(frozen=True, eq=False)
class Fourier:
    """An immutable sum of ``q_P^p (a cos(k.q) + b sin(k.q))`` over ``n`` joint variables.

    Attributes
    ----------
    k : ndarray of int, shape (m, n)
        Frequency vectors, canonical (first nonzero entry positive).
    a, b : ndarray, shape (m,)
        Cosine and sine coefficients (``b`` is zero where ``k`` is zero).
    p : ndarray of int, shape (m, n), optional
        Powers of the joint variables (prismatic joints; zero for revolute ones).
    size : ndarray, shape (m,), optional
        Summed size of the contributions that formed each term (round-off bound).

    Examples
    --------
    >>> x = Fourier.wave(2, 0)            # cos(q1)
    >>> y = Fourier.wave(2, 0, sine=True)  # sin(q1)
    >>> (x * x + y * y).to_sympy(sp.symbols("q1 q2"))
    1.0000000000000000
    """

    k: np.ndarray
    a: np.ndarray
    b: np.ndarray
    p: np.ndarray
    size: np.ndarray

    @staticmethod
    def of(k: np.ndarray, a: np.ndarray, b: np.ndarray, p: np.ndarray | None = None,
           size: np.ndarray | None = None) -> "Fourier":
        """Build a sum; ``p`` defaults to zero powers, ``size`` to ``max(|a|, |b|)``."""
        return Fourier(k, a, b, np.zeros_like(k) if p is None else p,
                       np.maximum(np.abs(a), np.abs(b)) if size is None else size)

    @staticmethod
    def empty(n: int) -> "Fourier":
        """Return the zero sum."""
        return Fourier.of(np.zeros((0, n), dtype=np.int64), np.zeros(0), np.zeros(0))

    @staticmethod
    def constant(n: int, value: float) -> "Fourier":
        """Return the constant ``value``."""
        if value == 0:
            return Fourier.empty(n)
        return Fourier.of(np.zeros((1, n), dtype=np.int64), np.array([float(value)]),
                       np.zeros(1))

    @staticmethod
    def wave(n: int, joint: int, *, sine: bool = False, offset: float = 0.0) -> "Fourier":
        """``cos(q_joint + offset)`` (or ``sin``)."""
        k = np.zeros((1, n), dtype=np.int64)
        k[0, joint] = 1
        c, s = np.cos(offset), np.sin(offset)
        a, b = (s, c) if sine else (c, -s)
        return Fourier.of(k, np.array([a]), np.array([b]), size=np.ones(1))._combine()

    @staticmethod
    def power(n: int, joint: int, exponent: int = 1) -> "Fourier":
        """``q_joint ** exponent`` (a prismatic joint variable)."""
        p = np.zeros((1, n), dtype=np.int64)
        p[0, joint] = exponent
        return Fourier.of(np.zeros((1, n), dtype=np.int64), np.ones(1), np.zeros(1), p)

    @property
    def n(self) -> int:
        """Number of joint variables."""
        return self.k.shape[1]

    def __len__(self) -> int:
        return len(self.a)

    def _combine(self) -> "Fourier":
        k, p, a, b, size = self.k, self.p, self.a, self.b, self.size
        if len(a) == 0:
            return self
        nonzero = k != 0
        first = np.argmax(nonzero, axis=1)
        sign = np.sign(k[np.arange(len(k)), first])
        sign[sign == 0] = 1
        k = k * sign[:, None]
        b = b * sign
        key = np.ascontiguousarray(np.concatenate([k, p], axis=1))
        rows = key.view(np.dtype((np.void, key.dtype.itemsize * key.shape[1]))).ravel()
        _, first_index, inverse = np.unique(rows, return_index=True, return_inverse=True)
        inverse = inverse.ravel()
        count = len(first_index)
        a = np.bincount(inverse, weights=a, minlength=count)
        b = np.bincount(inverse, weights=b, minlength=count)
        size = np.bincount(inverse, weights=size, minlength=count)
        k, p = k[first_index], p[first_index]
        b[~k.any(axis=1)] = 0.0
        limit = ROUNDOFF * size
        a = np.where(np.abs(a) > limit, a, 0.0)
        b = np.where(np.abs(b) > limit, b, 0.0)
        keep = (a != 0) | (b != 0)
        return Fourier.of(k[keep], a[keep], b[keep], p[keep], size[keep])

    def __add__(self, other: "Fourier") -> "Fourier":
        if len(other) == 0:
            return self
        if len(self) == 0:
            return other
        return Fourier.of(np.vstack([self.k, other.k]), np.concatenate([self.a, other.a]),
                       np.concatenate([self.b, other.b]), np.vstack([self.p, other.p]),
                       np.concatenate([self.size, other.size]))._combine()

    def __sub__(self, other: "Fourier") -> "Fourier":
        return self + other.scale(-1.0)

    def scale(self, factor: float) -> "Fourier":
        """Multiply by a number."""
        if factor == 0:
            return Fourier.empty(self.n)
        return Fourier.of(self.k, self.a * factor, self.b * factor, self.p,
                       self.size * abs(factor))

    def __mul__(self, other: "Fourier") -> "Fourier":
        if len(self.a) == 0 or len(other.a) == 0:
            return Fourier.empty(self.n)
        k1, k2 = self.k[:, None, :], other.k[None, :, :]
        a1, b1 = self.a[:, None], self.b[:, None]
        a2, b2 = other.a[None, :], other.b[None, :]
        n = self.n
        plus_k = (k1 + k2).reshape(-1, n)
        minus_k = (k1 - k2).reshape(-1, n)
        powers = (self.p[:, None, :] + other.p[None, :, :]).reshape(-1, n)
        size = (0.5 * self.size[:, None] * other.size[None, :]).ravel()
        plus_a = (0.5 * (a1 * a2 - b1 * b2)).ravel()
        plus_b = (0.5 * (a1 * b2 + b1 * a2)).ravel()
        minus_a = (0.5 * (a1 * a2 + b1 * b2)).ravel()
        minus_b = (0.5 * (b1 * a2 - a1 * b2)).ravel()
        return Fourier.of(np.vstack([plus_k, minus_k]), np.concatenate([plus_a, minus_a]),
                       np.concatenate([plus_b, minus_b]), np.vstack([powers, powers]),
                       np.concatenate([size, size]))._combine()

    def diff(self, joint: int) -> "Fourier":
        """Partial derivative with respect to ``q_joint``."""
        rate = self.k[:, joint].astype(float)
        trig = Fourier.of(self.k, rate * self.b, -rate * self.a, self.p, self.size * np.abs(rate))
        exponent = self.p[:, joint]
        if not exponent.any():
            return trig._combine()
        lowered = self.p.copy()
        lowered[:, joint] = np.maximum(exponent - 1, 0)
        factor = exponent.astype(float)
        poly = Fourier.of(self.k, factor * self.a, factor * self.b, lowered, self.size * factor)
        return (trig._combine() + poly._combine()) if len(trig) else poly._combine()

    def __call__(self, q: np.ndarray) -> np.ndarray:
        """Evaluate at joint variables ``q`` of shape ``batch + (n,)``."""
        q = np.asarray(q, dtype=float)
        phase = q @ self.k.T
        value = np.cos(phase) * self.a + np.sin(phase) * self.b
        if self.p.any():
            value = value * np.prod(q[..., None, :] ** self.p, axis=-1)
        return value.sum(axis=-1)

    def to_sympy(self, q) -> sp.Expr:
        """Return the SymPy expression ``sum q^p (a cos(k.q) + b sin(k.q))``.

        The coefficients are the float64 values exactly (17 significant digits).
        """
        terms = []
        for k, a, b, p in zip(self.k, self.a, self.b, self.p, strict=True):
            angle = sp.Add(*(int(ki) * qi for ki, qi in zip(k, q, strict=True) if ki))
            poly = sp.Mul(*(qi ** int(pi) for pi, qi in zip(p, q, strict=True) if pi))
            if a:
                terms.append(exact_float(a) * poly * (sp.cos(angle) if angle != 0 else 1))
            if b:
                terms.append(exact_float(b) * poly * sp.sin(angle))
        return sp.Add(*terms)


@lru_cache(maxsize=65536)
def _exact_float(value: float) -> sp.Float:
    return sp.Float(value, 17)


def exact_float(value: float) -> sp.Float:
    """Return ``value`` as a SymPy Float that prints (and converts back) exactly."""
    return _exact_float(float(value))


def from_sympy(expr: sp.Expr, q) -> Fourier:
    """Convert a trigonometric polynomial with numeric coefficients into a :class:`Fourier` sum.

    The polynomial is in ``cos``/``sin`` of integer combinations of ``q``, powers of ``q``
    (prismatic joint variables) and constants.

    Raises
    ------
    ValueError
        When ``expr`` has other symbols or functions.
    """
    n = len(q)
    index = {s: i for i, s in enumerate(q)}
    memo: dict = {}

    def convert(e: sp.Expr) -> Fourier:
        if e in memo:
            return memo[e]
        if e.is_Number or (not e.free_symbols and e.is_real):
            out = Fourier.constant(n, float(e))
        elif e in index:
            out = Fourier.power(n, index[e])
        elif e.is_Add:
            out = Fourier.empty(n)
            for arg in e.args:
                out = out + convert(arg)
        elif e.is_Mul:
            out = Fourier.constant(n, 1.0)
            for arg in e.args:
                out = out * convert(arg)
        elif e.is_Pow and e.exp.is_Integer and e.exp >= 0:
            out = Fourier.constant(n, 1.0)
            for _ in range(int(e.exp)):
                out = out * convert(e.base)
        elif isinstance(e, (sp.cos, sp.sin)):
            out = _wave_of(e, index, n)
        else:
            raise ValueError(f"not a trigonometric polynomial of the joint angles: {e}")
        memo[e] = out
        return out

    return convert(expr)


def _wave_of(e: sp.Expr, index: dict, n: int) -> Fourier:
    arg = sp.expand(e.args[0])
    k = np.zeros((1, n), dtype=np.int64)
    offset = 0.0
    for term in sp.Add.make_args(arg):
        coeff, rest = term.as_coeff_Mul()
        if rest in index and coeff.is_Integer:
            k[0, index[rest]] += int(coeff)
        elif not term.free_symbols:
            offset += float(term)
        else:
            raise ValueError(f"angle {arg} is not an integer combination of joint variables")
    c, s = np.cos(offset), np.sin(offset)
    a, b = (s, c) if isinstance(e, sp.sin) else (c, -s)
    return Fourier.of(k, np.array([a]), np.array([b]), size=np.ones(1))._combine()


__all__ = ["ROUNDOFF", "Fourier", "exact_float", "from_sympy"]
