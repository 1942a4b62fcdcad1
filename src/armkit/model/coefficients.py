r"""Dynamic coefficients, the model rewritten in them, and the regressor.

The coefficients are a minimal set of parameter combinations :math:`a_i` in which
M, c, g are linear; the regressor is :math:`u = Y(q,\dot q, \ddot q)\,a` (De Luca's
Robotics 2 slides, "Dynamic model" and "Identification").

The algorithm reads the entries of M (upper triangle, row by row) and then g; every
entry is split into kinematic functions (trigonometric terms, prismatic joint variables)
times parameter polynomials. Each polynomial, reduced to its primitive part, becomes a
new coefficient unless it is a rational combination of the coefficients found before.
For the planar 2R this yields exactly the slides' :math:`a_1 \ldots a_5`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from armkit.display import RichDisplay
from armkit.model.dynamics import EquationsOfMotion
from armkit.symbolic.budgets import COEFFICIENT_GROUPING
from armkit.symbolic.trig import collect_trig
from armkit.symbolic.types import IM

STATED_COEFFICIENTS = 39
"""How many coefficient names ``a1 .. a39`` a stated answer may use."""


def coefficient_symbol(i: int) -> sp.Symbol:
    """Return the dynamic coefficient ``a_i`` (real), as every model and stated answer names it."""
    return sp.Symbol(f"a{i}", real=True)


def coefficient_names(count: int = STATED_COEFFICIENTS) -> dict[str, sp.Symbol]:
    """Return ``{"a1": a1, ..., "a<count>": ...}``: the names a stated answer may use.

    Examples
    --------
    >>> sorted(coefficient_names(3))
    ['a1', 'a2', 'a3']
    """
    return {f"a{i}": coefficient_symbol(i) for i in range(1, count + 1)}


class CoefficientsUnavailable(ValueError):
    """The model is too large (or has no symbolic parameters) for coefficient grouping."""


@dataclass(frozen=True, eq=False)
class DynamicCoefficients(RichDisplay):
    """The dynamic coefficients of a model.

    Attributes
    ----------
    symbols : tuple of sympy.Symbol
        ``a1 .. ap``.
    definitions : tuple of sympy.Expr
        ``a_i`` in terms of the link parameters (factored).
    M, c, g : ImmutableMatrix
        The model rewritten in the ``a_i``.
    regressor : ImmutableMatrix, shape (n, p)
        ``u = regressor * (a1 .. ap)^T``.
    """

    symbols: tuple[sp.Symbol, ...]
    definitions: tuple[sp.Expr, ...]
    M: IM
    c: IM
    g: IM
    regressor: IM

    def as_dict(self) -> dict[sp.Symbol, sp.Expr]:
        """``{a_i: definition}``."""
        return dict(zip(self.symbols, self.definitions, strict=True))

    def values(self, params) -> dict[sp.Symbol, float]:
        """Numeric values of the ``a_i`` for the given parameter values (those that have one)."""
        out = {}
        for symbol, definition in zip(self.symbols, self.definitions, strict=True):
            value = definition.subs(dict(params))
            if not value.free_symbols:
                out[symbol] = float(value)
        return out


def _split(expr: sp.Expr, kinematic: set[sp.Symbol]) -> dict[sp.Expr, sp.Expr]:
    """``{kinematic function: parameter polynomial}`` of an expanded expression."""
    parts: dict[sp.Expr, sp.Expr] = {}
    for term in sp.Add.make_args(sp.expand(expr)):
        if term == 0:
            continue
        param, kin = sp.Integer(1), sp.Integer(1)
        for factor in sp.Mul.make_args(term):
            if factor.free_symbols & kinematic:
                kin *= factor
            else:
                param *= factor
        parts[kin] = parts.get(kin, sp.Integer(0)) + param
    return parts


def _order(kin: sp.Expr) -> tuple:
    trig = kin.atoms(sp.sin, sp.cos)
    width = max((len(a.args[0].free_symbols) for a in trig), default=0)
    return (kin != 1, width, sp.count_ops(kin), sp.default_sort_key(kin))


class _Basis:
    """Primitive parameter polynomials found so far, with rational decomposition."""

    def __init__(self, parameters: list[sp.Symbol]):
        self.parameters = parameters
        self.polys: list[sp.Poly] = []
        self.exprs: list[sp.Expr] = []

    def decompose(self, poly: sp.Poly) -> list[sp.Rational] | None:
        if not self.polys:
            return None
        monomials = sorted({m for p in self.polys + [poly] for m in p.as_dict()})
        A = sp.Matrix([[p.as_dict().get(m, 0) for p in self.polys] for m in monomials])
        b = sp.Matrix([poly.as_dict().get(m, 0) for m in monomials])
        try:
            solution, params = A.gauss_jordan_solve(b)
        except ValueError:
            return None
        if params.shape[0]:
            solution = solution.subs({p: 0 for p in params})
        return list(solution)

    def express(self, coefficient: sp.Expr, symbols: list[sp.Symbol]) -> sp.Expr:
        if not coefficient.free_symbols:
            return coefficient
        poly = sp.Poly(coefficient, *self.parameters)
        weights = self.decompose(poly)
        if weights is None:
            content, primitive = poly.primitive()
            if primitive.LC() < 0:
                content, primitive = -content, -primitive
            self.polys.append(primitive)
            self.exprs.append(primitive.as_expr())
            symbols.append(coefficient_symbol(len(self.polys)))
            return content * symbols[-1]
        return sum((w * s for w, s in zip(weights, symbols, strict=True)), sp.Integer(0))


def _textbook_scales(M: sp.Matrix, g: sp.Matrix, symbols: list[sp.Symbol]) -> list[sp.Rational]:
    r"""Return, per coefficient, the rational factor that makes its smallest multiple 1.

    A coefficient found as a primitive polynomial may appear in M and g only as
    :math:`a_1/3` or :math:`a_2 c_2/2` (a uniform rod: :math:`I = m l^2/12`); the textbook
    absorbs such factors into the coefficient (:math:`a_1 + 2 a_2 c_2`, not
    :math:`a_1/3 + a_2 c_2`). The factor is the greatest common divisor of the rational
    contents of :math:`\partial m_{ij}/\partial a_k` and :math:`\partial g_i/\partial a_k`.
    """
    scales = []
    entries = [*M, *g]
    for a in symbols:
        numerators, denominators = [], []
        for entry in entries:
            part = sp.expand(sp.diff(entry, a))
            if part == 0:
                continue
            content = abs(sp.Rational(part.as_content_primitive()[0]))
            numerators.append(int(content.p))
            denominators.append(int(content.q))
        if not numerators:
            scales.append(sp.Integer(1))
            continue
        scales.append(sp.Rational(math.gcd(*numerators), math.lcm(*denominators)))
    return scales


@lru_cache(maxsize=32)
def dynamic_coefficients(eom: EquationsOfMotion) -> DynamicCoefficients:
    """Find the dynamic coefficients of ``eom`` and rewrite the model in them.

    Raises
    ------
    CoefficientsUnavailable
        When the model has no symbolic parameters or is too large.

    Examples
    --------
    >>> from armkit.model import planar_chain, PlanarLink, derive_dynamics
    >>> l1, d1, d2, m1, m2, I1, I2, g0 = sp.symbols("l1 d1 d2 m1 m2 I1 I2 g0", positive=True)
    >>> arm = planar_chain([PlanarLink("R", l1, d1, m1, I1), PlanarLink("R", 1, d2, m2, I2)],
    ...                    gravity=(0, -g0))
    >>> k = dynamic_coefficients(derive_dynamics(arm))
    >>> k.M.tolist()
    [[a1 + 2*a2*cos(q2), a2*cos(q2) + a3], [a2*cos(q2) + a3, a3]]
    >>> k.g.T
    Matrix([[a4*cos(q1) + a5*cos(q1 + q2), a5*cos(q1 + q2)]])
    >>> k.definitions[1]
    d2*l1*m2
    """
    robot = eom.robot
    n = robot.n
    kinematic = set(robot.q) | set(robot.dq) | set(robot.ddq)
    parameters = sorted((eom.M.free_symbols | eom.g.free_symbols) - kinematic,
                        key=lambda s: s.name)
    if not parameters:
        raise CoefficientsUnavailable("the model has no symbolic parameters")
    size = sum(sp.count_ops(e) for e in (*eom.M, *eom.g))
    if not COEFFICIENT_GROUPING.allows(size):
        raise CoefficientsUnavailable(f"the model is too large to group ({size} operations)")
    basis = _Basis(parameters)
    symbols: list[sp.Symbol] = []

    def rewrite(expr: sp.Expr) -> sp.Expr:
        parts = _split(expr, kinematic)
        total = sp.Integer(0)
        for kin in sorted(parts, key=_order):
            total += kin * basis.express(sp.expand(parts[kin]), symbols)
        return total

    M = sp.zeros(n, n)
    for i in range(n):
        for j in range(i, n):
            M[i, j] = M[j, i] = rewrite(eom.M[i, j])
    g = sp.Matrix([rewrite(e) for e in eom.g])
    scale = _textbook_scales(M, g, symbols)
    if any(r != 1 for r in scale):  # integer multiples absorbed, as the textbook writes them
        back = {a: a / r for a, r in zip(symbols, scale, strict=True) if r != 1}
        M = M.applyfunc(lambda e: sp.expand(e.xreplace(back)))
        g = g.applyfunc(lambda e: sp.expand(e.xreplace(back)))
        basis.exprs = [sp.expand(r * e) for r, e in zip(scale, basis.exprs, strict=True)]
    c = sp.Matrix([collect_trig(rewrite(e), list(symbols)) for e in eom.c])
    if any(r != 1 for r in scale):
        c = c.applyfunc(lambda e: collect_trig(sp.expand(e.xreplace(back)), list(symbols)))
    u = M * sp.Matrix(robot.ddq) + c + g
    Y = sp.Matrix(n, len(symbols), lambda i, j: sp.expand(sp.diff(u[i], symbols[j])))
    Y = Y.applyfunc(collect_trig)
    definitions = tuple(sp.factor(e) for e in basis.exprs)
    return DynamicCoefficients(symbols=tuple(symbols), definitions=definitions, M=IM(M),
                               c=IM(c), g=IM(g), regressor=IM(Y))
