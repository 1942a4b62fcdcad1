r"""Interval enclosures of SymPy expressions over many boxes at once (NumPy arrays).

:func:`interval_function` turns expressions of some variables into a function of boxes:
given lower and upper bounds of the variables (arrays with leading batch axes), it returns
lower and upper bounds that enclose every value the expressions take on each box (natural
interval extension, Moore 1966; Neumaier, *Interval methods for systems of equations*,
1990). Supported: numbers, symbols, ``+``, ``*``, integer powers, ``sin``, ``cos``,
``sqrt``, ``Abs``, ``exp``. Floating-point rounding is covered by widening every result by
:data:`WIDEN` times its magnitude (a few units in the last place; no directed rounding), which
is far below the margins the root and bound certificates of :mod:`armkit.numeric.roots` need.

Examples
--------
>>> import sympy as sp
>>> x = sp.Symbol("x")
>>> f = interval_function([sp.sin(x) + x**2], [x])
>>> lo, hi = f(np.array([[0.0]]), np.array([[np.pi / 2]]))
>>> bool(lo[0, 0] <= 0.0) and bool(hi[0, 0] >= 1 + (np.pi / 2) ** 2)
True
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

import numpy as np
import sympy as sp

from armkit.errors import ModelError
from armkit.model.symbols import as_expr

Bounds = tuple[np.ndarray, np.ndarray]
WIDEN = 8 * np.finfo(float).eps
"""Relative widening of every operation's result (covers rounding of a few operations)."""
TINY = 1e-300


def _widen(lo: np.ndarray, hi: np.ndarray) -> Bounds:
    pad = WIDEN * np.maximum(np.abs(lo), np.abs(hi)) + TINY
    return lo - pad, hi + pad


def _add(a: Bounds, b: Bounds) -> Bounds:
    return _widen(a[0] + b[0], a[1] + b[1])


def _mul(a: Bounds, b: Bounds) -> Bounds:
    products = np.stack([a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1]])
    return _widen(products.min(axis=0), products.max(axis=0))


def _power(a: Bounds, k: int) -> Bounds:
    lo, hi = a
    if k == 0:
        return np.ones_like(lo), np.ones_like(hi)
    if k < 0:
        if np.any((lo <= 0) & (hi >= 0)):
            raise ZeroDivisionError("interval division by an interval holding 0")
        inv = (1.0 / hi, 1.0 / lo)
        return _power(_widen(*inv), -k)
    plo, phi = lo**k, hi**k
    if k % 2:
        return _widen(plo, phi)
    low = np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(plo, phi))
    return _widen(low, np.maximum(plo, phi))


def _cos(a: Bounds) -> Bounds:
    lo, hi = a
    clo, chi = np.cos(lo), np.cos(hi)
    low, high = np.minimum(clo, chi), np.maximum(clo, chi)
    # a maximum (2k pi) or a minimum ((2k+1) pi) inside [lo, hi]
    has_max = np.floor(hi / (2 * np.pi)) >= np.ceil(lo / (2 * np.pi))
    has_min = np.floor((hi - np.pi) / (2 * np.pi)) >= np.ceil((lo - np.pi) / (2 * np.pi))
    wide = (hi - lo) >= 2 * np.pi
    high = np.where(has_max | wide, 1.0, high)
    low = np.where(has_min | wide, -1.0, low)
    low, high = _widen(low, high)
    return np.maximum(low, -1.0), np.minimum(high, 1.0)


def _sin(a: Bounds) -> Bounds:
    return _cos((a[0] - np.pi / 2, a[1] - np.pi / 2))


def _sqrt(a: Bounds) -> Bounds:
    if np.any(a[0] < 0):
        raise ValueError("interval sqrt of an interval reaching below 0")
    return _widen(np.sqrt(a[0]), np.sqrt(a[1]))


def _abs(a: Bounds) -> Bounds:
    lo, hi = a
    low = np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))
    return low, np.maximum(np.abs(lo), np.abs(hi))


_UNARY: dict[Any, Callable[[Bounds], Bounds]] = {
    sp.cos: _cos, sp.sin: _sin, sp.Abs: _abs,
    sp.exp: lambda a: _widen(np.exp(a[0]), np.exp(a[1])),
}


class _Evaluator:
    """Evaluate an expression tree on interval arrays, each subexpression once."""

    def __init__(self, values: dict[sp.Basic, Bounds], shape: tuple[int, ...]):
        self.memo = dict(values)
        self.shape = shape

    def __call__(self, expr: sp.Basic) -> Bounds:
        found = self.memo.get(expr)
        if found is not None:
            return found
        result = self._evaluate(expr)
        self.memo[expr] = result
        return result

    def _evaluate(self, expr: sp.Basic) -> Bounds:
        if expr.is_Number:
            value = float(expr)
            return _widen(np.full(self.shape, value), np.full(self.shape, value))
        if expr.is_NumberSymbol:
            value = float(expr)
            return _widen(np.full(self.shape, value), np.full(self.shape, value))
        if isinstance(expr, sp.Add):
            args = [self(a) for a in expr.args]
            total = args[0]
            for item in args[1:]:
                total = _add(total, item)
            return total
        if isinstance(expr, sp.Mul):
            args = [self(a) for a in expr.args]
            total = args[0]
            for item in args[1:]:
                total = _mul(total, item)
            return total
        if isinstance(expr, sp.Pow):
            base, exponent = expr.args
            if exponent.is_Integer:
                return _power(self(base), int(exponent))
            if exponent == sp.Rational(1, 2):
                return _sqrt(self(base))
            if exponent == -sp.Rational(1, 2):
                return _power(_sqrt(self(base)), -1)
        for function, rule in _UNARY.items():
            if isinstance(expr, function):
                return rule(self(expr.args[0]))  # type: ignore[attr-defined]
        raise ModelError(f"no interval extension for {expr!s:.60} (supported: numbers, "
                         "+, *, integer powers, sin, cos, sqrt, Abs, exp)")


def interval_function(expressions: Sequence[sp.Expr], variables: Sequence[sp.Symbol]
                      ) -> Callable[[np.ndarray, np.ndarray], Bounds]:
    """Return ``f(lower, upper) -> (lower, upper)`` enclosing ``expressions`` over boxes.

    Parameters
    ----------
    expressions : sequence of sympy.Expr
        Functions of ``variables`` only (numbers for every parameter).
    variables : sequence of sympy.Symbol

    Returns
    -------
    callable
        ``lower, upper``: arrays of shape ``batch + (len(variables),)``; the result has shape
        ``batch + (len(expressions),)``.

    Raises
    ------
    ModelError
        When an expression holds another symbol or a function without interval extension.
    """
    variables = tuple(variables)
    exprs = [as_expr(e) for e in expressions]
    extra = set().union(*(e.free_symbols for e in exprs)) - set(variables)
    if extra:
        raise ModelError("interval enclosure needs numbers for "
                         + ", ".join(sorted(map(str, extra))))
    replacements, reduced = sp.cse(exprs)

    def enclose(lower: np.ndarray, upper: np.ndarray) -> Bounds:
        lower = np.asarray(lower, dtype=float)
        upper = np.asarray(upper, dtype=float)
        shape = lower.shape[:-1]
        values = {v: (lower[..., i], upper[..., i]) for i, v in enumerate(variables)}
        evaluator = _Evaluator(values, shape)
        for symbol, expr in replacements:
            evaluator.memo[symbol] = evaluator(expr)
        parts = [evaluator(e) for e in reduced]
        lo = np.stack([np.broadcast_to(p[0], shape) for p in parts], axis=-1)
        hi = np.stack([np.broadcast_to(p[1], shape) for p in parts], axis=-1)
        return lo, hi

    return enclose


__all__ = ["Bounds", "WIDEN", "interval_function"]
