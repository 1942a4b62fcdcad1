"""Bounded simplification to textbook-compact forms (never ``simplify`` on big input).

One entry point, :func:`tidy` (and :func:`tidy_matrix` for every entry of a matrix),
runs the algorithm a :class:`~armkit.symbolic.budgets.TidyBudget` names within its
limits. The algorithms are kept apart on purpose: each gives the forms its derivation
prints best, and changing one would change printed results.

``"trigsimp"`` (:data:`~armkit.symbolic.budgets.PLANAR_BODIES_TIDY`)
    Collect by trigonometric atoms and factor each coefficient; for small expressions
    also try ``trigsimp``; the shorter wins.
``"joint-sums"`` (:data:`~armkit.symbolic.budgets.CONSTRAINED_TIDY`)
    Collect after writing even powers of ``cos`` by ``sin``, try small candidates
    factored, and prefer sines and cosines of joint sums (``s12``) over differences.
``"spatial-chain"`` (:data:`~armkit.symbolic.budgets.SPATIAL_CHAIN_TIDY`)
    Both pythagoras rewrites of the expansion, the shorter collected by trigonometric
    monomials with its rational content taken out: DH chains with symbolic parameters.
``"product-to-sum"`` (:data:`~armkit.symbolic.budgets.CARTESIAN_TIDY`)
    No ``trigsimp``: the shortest of the expansion, its two pythagoras forms and (small
    inputs) its product-to-sum forms, collected by monomials; small results factored.

Planar chains get their compact form by construction (:mod:`armkit.model.phasor`), so
their dynamics need none of these.
"""

from __future__ import annotations

from typing import Callable

import sympy as sp

from armkit.symbolic.budgets import (
    CARTESIAN_FACTOR_RESULT,
    CARTESIAN_FACTOR_TRIG_FREE,
    CARTESIAN_PRODUCT_TO_SUM,
    CARTESIAN_RATIO_FACTOR,
    CONSTRAINED_FACTOR,
    CONSTRAINED_TRIG_EXPAND,
    CONSTRAINED_TRIG_EXPAND_FACTOR,
    TidyBudget,
    TidyStrategy,
)
from armkit.symbolic.factor import proper_factor
from armkit.symbolic.trig import collect_terms, collect_trig, pythagoras
from armkit.symbolic.types import IM


def tidy(expr: sp.Expr, budget: TidyBudget) -> sp.Expr:
    """Return a compact equivalent of ``expr`` with the algorithm and limits of ``budget``.

    Parameters
    ----------
    expr : sympy.Expr
        Any expression (the ``"joint-sums"`` strategy also takes a Python number).
    budget : TidyBudget
        Names the strategy (see the module docstring) and its operation-count limit;
        over the limit the expression is returned expanded or as it is.

    Examples
    --------
    >>> from armkit.symbolic.budgets import CARTESIAN_TIDY, CONSTRAINED_TIDY
    >>> q1, q2, q3, a, b = sp.symbols("q1 q2 q3 a b")
    >>> tidy(a * sp.cos(q1)**2 + (a + b) * sp.sin(q1)**2, CARTESIAN_TIDY)
    a + b*sin(q1)**2
    >>> tidy(sp.sin(q1) * sp.cos(q1 + q2) - sp.sin(q1 + q2) * sp.cos(q1), CARTESIAN_TIDY)
    -sin(q2)
    >>> tidy((sp.cos(q1 - q3) - sp.cos(q1 + q3)) / 2, CONSTRAINED_TIDY)
    sin(q1)*sin(q3)
    """
    return _STRATEGIES[budget.strategy](expr, budget.max_ops)


def tidy_matrix(matrix: sp.MatrixBase, budget: TidyBudget) -> IM:
    """Apply :func:`tidy` to every entry (equal entries, e.g. symmetric ones, once).

    Examples
    --------
    >>> from armkit.symbolic.budgets import CONSTRAINED_TIDY
    >>> x = sp.Symbol("x")
    >>> tidy_matrix(sp.Matrix([[sp.sin(x)**2 + sp.cos(x)**2, 2*x]]), CONSTRAINED_TIDY)
    Matrix([[1, 2*x]])
    """
    simplify = _STRATEGIES[budget.strategy]
    cache: dict[sp.Expr, sp.Expr] = {}
    out = []
    for entry in matrix:
        if entry not in cache:
            cache[entry] = simplify(entry, budget.max_ops)
        out.append(cache[entry])
    return IM(matrix.rows, matrix.cols, out)


def ratio(numerator: sp.Expr, denominator: sp.Expr) -> sp.Expr:
    """``numerator / denominator``, factored when small (so signs cancel: ``c1/(d2 + q2)``).

    Small: at most :data:`armkit.symbolic.budgets.CARTESIAN_RATIO_FACTOR` operations.

    Examples
    --------
    >>> a, b = sp.symbols("a b")
    >>> ratio(-a - b, -2*a - 2*b)
    1/2
    """
    value = numerator / denominator
    return sp.factor(value) if CARTESIAN_RATIO_FACTOR.allows(sp.count_ops(value)) else value


# -- "trigsimp" ----------------------------------------------------------------------------
def _trigsimp_form(expr: sp.Expr, max_ops: int) -> sp.Expr:
    """Return the shorter of the collected form and (up to ``max_ops``) its ``trigsimp``."""
    expanded = sp.expand(expr)
    candidates = [collect_trig(expanded)]
    if sp.count_ops(expanded) <= max_ops:
        simplified = sp.trigsimp(expanded)
        candidates.append(collect_trig(simplified))
    return min(candidates, key=sp.count_ops)


# -- "joint-sums" --------------------------------------------------------------------------
def _sympy_number(value: sp.Expr | int | float) -> sp.Expr:
    """Return a SymPy number for a Python number (``float`` as ``Float``), SymPy unchanged."""
    if isinstance(value, sp.Basic):
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"expected a SymPy expression or a number, got {type(value).__name__}")
    return sp.Integer(value) if isinstance(value, int) else sp.Float(value)


def _ugliness(expr: sp.Expr) -> int:
    """Operation count, plus a penalty for sines/cosines of anything but joint sums."""
    bad = 0
    for atom in expr.atoms(sp.sin, sp.cos):
        if not all(isinstance(term, sp.Symbol) for term in sp.Add.make_args(atom.args[0])):
            bad += 1
    return int(sp.count_ops(expr)) + 8 * bad


def _joint_sum_form(expr: sp.Expr, max_ops: int, depth: int = 0) -> sp.Expr:
    """Run the ``"joint-sums"`` strategy.

    Candidates are the collected form after :func:`~armkit.symbolic.trig.pythagoras`,
    its factorization (small candidates) and, for small inputs, the factorization of
    the trig-expanded form; the shortest wins, with sines and cosines of joint sums
    preferred over those of differences. The factors of a winning product are tidied
    once more on their own.
    """
    expr = _sympy_number(expr)
    ops = sp.count_ops(expr)
    if expr.is_number or ops > 4 * max_ops:
        return expr
    expanded = sp.expand(expr)
    if sp.count_ops(expanded) > max_ops:
        return pythagoras(expanded)
    candidates = [collect_trig(pythagoras(expanded))]
    for candidate in list(candidates):
        if CONSTRAINED_FACTOR.allows(sp.count_ops(candidate)):
            candidates.append(sp.factor(candidate))
    small = min(candidates, key=sp.count_ops)
    if CONSTRAINED_TRIG_EXPAND.allows(sp.count_ops(small)):
        trig = pythagoras(sp.expand(sp.expand_trig(small)))
        if CONSTRAINED_TRIG_EXPAND_FACTOR.allows(sp.count_ops(trig)):
            candidates.append(sp.factor(trig))
    best = min(candidates, key=_ugliness)
    if isinstance(best, sp.Mul) and len(best.args) > 1 and depth == 0:
        refined = sp.Mul(*[_joint_sum_form(f, max_ops, depth=1) for f in best.args])
        best = min([best, refined], key=_ugliness)
    return best


# -- "product-to-sum" ----------------------------------------------------------------------
def _mixes_angles(expr: sp.Expr) -> bool:
    """Whether some term multiplies sines/cosines of different angles (``s1 c12``)."""
    for term in sp.Add.make_args(expr):
        angles = {f.args[0] for f in term.atoms(sp.sin, sp.cos)}
        if len(angles) > 1:
            return True
    return False


def _multiple_angle(expr: sp.Expr) -> bool:
    """Whether some sine/cosine has an argument with a numeric factor (``cos(2 q1)``)."""
    return any(any(t.is_Mul and any(a.is_Number and a != 1 for a in t.args)
                   for t in sp.Add.make_args(f.args[0])) for f in expr.atoms(sp.sin, sp.cos))


def _product_to_sum_form(expr: sp.Expr, max_ops: int) -> sp.Expr:
    """Run the ``"product-to-sum"`` strategy.

    The candidates are the expansion collected by trigonometric monomials, the same after
    writing even powers of cos by sin or of sin by cos, and after turning products of
    sines and cosines into sums (``fu.TR8``: reduces ``s1 c12 - s12 c1`` to ``-s2``); the
    shortest wins, and small ones are also tried factored.
    """
    from sympy.simplify.fu import TR8, TR11

    if sp.count_ops(expr) > max_ops:
        return expr                             # expanding it could explode: keep as is
    expanded = sp.expand(expr)
    size = sp.count_ops(expanded)
    if size > max_ops:
        return expanded
    if not expanded.has(sp.sin, sp.cos):
        result = collect_terms(expanded)
    else:
        candidates = [expanded] + [pythagoras(expanded, keep) for keep in (sp.sin, sp.cos)]
        if CARTESIAN_PRODUCT_TO_SUM.allows(size) and _mixes_angles(expanded):
            summed = sp.expand(TR8(expanded))          # products of sums -> sums
            back = sp.expand(TR11(summed))             # double angles -> products
            candidates += [summed] + [pythagoras(back, keep) for keep in (sp.sin, sp.cos)]
        # multiple angles (cos(2 q1)) only when clearly shorter: textbook forms keep s1 c1
        best = min(candidates, key=lambda e: sp.count_ops(e) * (1.25 if _multiple_angle(e)
                                                                 else 1.0))
        # only the shortest expansion is collected (collecting every candidate costs 4x)
        result = collect_terms(best)
    ops = sp.count_ops(result)
    if CARTESIAN_FACTOR_RESULT.allows(ops) or (CARTESIAN_FACTOR_TRIG_FREE.allows(ops)
                                               and not result.has(sp.sin, sp.cos)):
        factored = proper_factor(result)
        if sp.count_ops(factored) < ops:
            result = factored
    return result


def _factor_form(expr: sp.Expr, max_ops: int) -> sp.Expr:
    """Run the ``"factor"`` strategy: one fraction, factored (kept as it is over budget)."""
    if sp.count_ops(expr) > max_ops:
        return expr
    return sp.factor(sp.together(expr))


def _expand_form(expr: sp.Expr, max_ops: int) -> sp.Expr:
    """Run the ``"expand"`` strategy: a sum of simple terms (kept as it is over budget)."""
    if sp.count_ops(expr) > max_ops:
        return expr
    return sp.expand(expr)


def _spatial_chain_form(expr: sp.Expr, max_ops: int) -> sp.Expr:
    """Run the ``"spatial-chain"`` strategy (see the module docstring).

    Examples
    --------
    >>> q1, q2, l2, m2 = sp.symbols("q1 q2 l2 m2")
    >>> s1, c1, c2 = sp.sin(q1), sp.cos(q1), sp.cos(q2)
    >>> _spatial_chain_form(l2**2*m2*s1**2*c2**2/4 + l2**2*m2*c1**2*c2**2/4, 2500)
    l2**2*m2*cos(q2)**2/4
    >>> a1 = sp.Symbol("a1")
    >>> _spatial_chain_form(a1*s1**4/12 + a1*s1**2*c1**2/6 + a1*c1**4/12, 2500)
    a1/12
    """
    expr = sp.sympify(expr)
    if sp.count_ops(expr) > 4 * max_ops:
        return expr
    expanded = sp.expand(expr)
    if expanded == 0 or sp.count_ops(expanded) > max_ops:
        return expanded
    if not expanded.has(sp.sin, sp.cos):
        return sp.factor_terms(expanded)
    best = None
    for keep in (sp.sin, sp.cos):
        reduced = pythagoras(expanded, keep=keep)
        if reduced == 0:
            return sp.Integer(0)
        collected = sp.factor_terms(collect_terms(reduced))
        if best is None or sp.count_ops(collected) < sp.count_ops(best):
            best = collected
    return best if best is not None else expanded


_STRATEGIES: dict[TidyStrategy, Callable[[sp.Expr, int], sp.Expr]] = {
    "trigsimp": _trigsimp_form,
    "joint-sums": _joint_sum_form,
    "product-to-sum": _product_to_sum_form,
    "factor": _factor_form,
    "expand": _expand_form,
    "spatial-chain": _spatial_chain_form,
}
