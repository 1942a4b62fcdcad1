r"""Planar vectors as sums of phasors, for compact closed forms without ``simplify``.

A planar vector is written :math:`\sum_k w_k e^{i\theta_k}` with complex weights
:math:`w_k = \alpha_k + i\beta_k` (real SymPy expressions) and angles :math:`\theta_k`
that are sums of joint variables and constants. Dot products then come out directly as
:math:`\sum (\ldots)\cos(\theta_a-\theta_b) + (\ldots)\sin(\theta_a-\theta_b)`: the
textbook form of a planar arm's inertia matrix (``a1 + 2 a2 c2``) with no trigonometric
simplification of large expressions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import sympy as sp

from armkit.model.symbols import as_expr


@dataclass(frozen=True)
class Phasors:
    r"""An immutable planar vector :math:`\sum_k (\alpha_k + i \beta_k) e^{i\theta_k}`.

    ``terms`` maps each angle to its weight ``(alpha, beta)``.

    Examples
    --------
    >>> q1, l1 = sp.symbols("q1 l1")
    >>> p = Phasors.polar(l1, q1)
    >>> p.vector()
    Matrix([
    [l1*cos(q1)],
    [l1*sin(q1)]])
    >>> p.diff(q1).dot(p.diff(q1))
    l1**2
    """

    terms: Mapping[sp.Expr, tuple[sp.Expr, sp.Expr]]

    @staticmethod
    def zero() -> "Phasors":
        """Return the zero vector."""
        return Phasors({})

    @staticmethod
    def polar(length: sp.Expr, angle: sp.Expr) -> "Phasors":
        """``length * (cos angle, sin angle)``."""
        return Phasors({as_expr(angle): (as_expr(length), sp.Integer(0))})

    @staticmethod
    def constant(x: sp.Expr, y: sp.Expr) -> "Phasors":
        """Return the constant vector ``(x, y)`` (angle zero)."""
        return Phasors({sp.Integer(0): (as_expr(x), as_expr(y))})

    def __add__(self, other: "Phasors") -> "Phasors":
        terms = dict(self.terms)
        for angle, (a, b) in other.terms.items():
            a0, b0 = terms.get(angle, (sp.Integer(0), sp.Integer(0)))
            terms[angle] = (a0 + a, b0 + b)
        return Phasors(_prune(terms))

    def scale(self, factor: sp.Expr) -> "Phasors":
        """Multiply by a real factor."""
        return Phasors(_prune({k: (a * factor, b * factor) for k, (a, b) in self.terms.items()}))

    def diff(self, symbol: sp.Symbol) -> "Phasors":
        r"""Return the partial derivative with respect to ``symbol``.

        :math:`\partial_x (w e^{i\theta}) = (\partial_x w + i w\,\partial_x\theta) e^{i\theta}`.
        """
        terms = {}
        for angle, (a, b) in self.terms.items():
            rate = sp.diff(angle, symbol)
            da, db = sp.diff(a, symbol), sp.diff(b, symbol)
            terms[angle] = (da - b * rate, db + a * rate)
        return Phasors(_prune(terms))

    def vector(self) -> sp.Matrix:
        """Return the Cartesian ``(x, y)`` as a 2x1 matrix."""
        x = sp.Integer(0)
        y = sp.Integer(0)
        for angle, (a, b) in self.terms.items():
            c, s = sp.cos(angle), sp.sin(angle)
            x += a * c - b * s
            y += a * s + b * c
        return sp.Matrix([x, y])

    def dot(self, other: "Phasors") -> sp.Expr:
        r"""Return the dot product, collected by angle differences.

        :math:`\mathrm{Re}(w_a \bar w_b e^{i(\theta_a-\theta_b)})` summed over term pairs.
        """
        total = sp.Integer(0)
        for angle_a, (a1, b1) in self.terms.items():
            for angle_b, (a2, b2) in other.terms.items():
                re = a1 * a2 + b1 * b2  # Re(w_a conj(w_b))
                im = b1 * a2 - a1 * b2  # Im(w_a conj(w_b))
                delta = angle_a - angle_b
                total += sp.expand(re) * sp.cos(delta) - sp.expand(im) * sp.sin(delta)
        return sp.expand(total)

    def project(self, x: sp.Expr, y: sp.Expr) -> sp.Expr:
        """Return the dot product with a constant vector ``(x, y)``."""
        return self.dot(Phasors.constant(x, y))


def _prune(terms: dict) -> dict:
    return {k: (a, b) for k, (a, b) in terms.items() if not (a == 0 and b == 0)}


Zero = sp.Integer(0)


def canonical_angle(angle: sp.Expr) -> tuple[sp.Expr, int]:
    """Return ``(angle', sign)`` with ``angle = sign * angle'``.

    ``angle'`` has SymPy's canonical sign (so that ``cos``/``sin`` of it print without a
    leading minus).
    """
    if angle.could_extract_minus_sign():
        return -angle, -1
    return angle, 1


@dataclass(frozen=True)
class TrigSeries:
    r"""An immutable trigonometric sum :math:`\sum_k C_k \cos\theta_k + S_k \sin\theta_k`.

    ``terms`` maps each canonical angle :math:`\theta_k` (a linear combination of joint
    variables and constants) to ``(C_k, S_k)``; the coefficients may depend on the
    parameters and on prismatic joint variables. Planar dynamics is computed in this form
    (dot products of phasors, their derivatives, Christoffel symbols) so that no
    collection of large expressions is ever needed.

    Examples
    --------
    >>> q1, q2, l = sp.symbols("q1 q2 l")
    >>> a, b = Phasors.polar(l, q1), Phasors.polar(1, q1 + q2)
    >>> s = TrigSeries.dot(a, b)
    >>> s.expr()
    l*cos(q2)
    >>> s.diff(q2).expr()
    -l*sin(q2)
    """

    terms: Mapping[sp.Expr, tuple[sp.Expr, sp.Expr]]

    @staticmethod
    def dot(first: Phasors, second: Phasors) -> "TrigSeries":
        """Return the dot product of two phasor sums."""
        acc: dict = {}
        for angle_a, (a1, b1) in first.terms.items():
            for angle_b, (a2, b2) in second.terms.items():
                re = a1 * a2 + b1 * b2
                im = b1 * a2 - a1 * b2
                angle, sign = canonical_angle(angle_a - angle_b)
                c0, s0 = acc.get(angle, (Zero, Zero))
                acc[angle] = (c0 + re, s0 - sign * im)
        return TrigSeries(acc)

    @staticmethod
    def constant(value: sp.Expr) -> "TrigSeries":
        """Return a series with only a constant term."""
        return TrigSeries({Zero: (sp.S(value), Zero)})

    def __add__(self, other: "TrigSeries") -> "TrigSeries":
        terms = dict(self.terms)
        for angle, (c, s) in other.terms.items():
            c0, s0 = terms.get(angle, (Zero, Zero))
            terms[angle] = (c0 + c, s0 + s)
        return TrigSeries(terms)

    def __sub__(self, other: "TrigSeries") -> "TrigSeries":
        return self + other.scale(-1)

    def scale(self, factor: sp.Expr) -> "TrigSeries":
        """Multiply by a factor free of the angles."""
        return TrigSeries({k: (c * factor, s * factor) for k, (c, s) in self.terms.items()})

    def diff(self, symbol: sp.Symbol) -> "TrigSeries":
        r"""Return the partial derivative with respect to ``symbol``.

        :math:`\partial_x (C\cos\theta + S\sin\theta) = (\partial_x C + S\theta_x)\cos\theta
        + (\partial_x S - C\theta_x)\sin\theta`.
        """
        terms = {}
        for angle, (c, s) in self.terms.items():
            rate = sp.diff(angle, symbol)
            terms[angle] = (sp.diff(c, symbol) + s * rate, sp.diff(s, symbol) - c * rate)
        return TrigSeries(terms)

    def collected(self) -> dict[sp.Expr, sp.Expr]:
        """``{trig atom or 1: expanded coefficient}``, zero coefficients dropped.

        Angles with constants (``q1 + pi/2``) are mapped onto SymPy's evaluated form
        (``-sin(q1)``), so equal atoms are merged.
        """
        out: dict = {}
        for angle, (c, s) in self.terms.items():
            for wave, weight in ((sp.cos(angle), c), (sp.sin(angle), s)):
                if wave == 0 or weight == 0:
                    continue
                for atom, number in wave.as_coefficients_dict().items():
                    out[atom] = out.get(atom, Zero) + number * weight
        expanded = ((k, sp.expand(v)) for k, v in out.items())
        return {k: v for k, v in expanded if v != 0}

    def expr(self) -> sp.Expr:
        """Return the SymPy expression, coefficients expanded (not factored)."""
        return sp.Add(*(v * k for k, v in self.collected().items()))
