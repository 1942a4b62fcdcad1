"""Compare answers stated elsewhere (a ``[reference]`` table) with the computed ones.

Every comparison is *compute, then compare*: symbolic answers by
``sympy.simplify(computed - stated) == 0`` on small expressions (numerically at seeded
random points for large ones), numbers within the precision they were printed with.
When an answer disagrees, the detail looks for the reason among the other stated
answers (a stated number that does not follow from the stated formula, a stated
result that follows from a wrong stated intermediate value) and says it with numbers.
Numbers agree by the one tolerance test of :func:`armkit.kinds.compare.compare_numeric`
(with the tolerances of a 4-digit printout); the explanations are this kind's own.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np
import sympy as sp

from armkit.kinds.cartesian_inertia.computed import Computed
from armkit.kinds.cartesian_inertia.inputs import ELEMENT, StatedAnswer
from armkit.kinds.compare import compare_numeric as numbers_within
from armkit.results import Reference
from armkit.symbolic.budgets import CARTESIAN_REFERENCE_SIMPLIFY, CARTESIAN_TIDY
from armkit.symbolic.latex import equation, latex, number_tex, numbers_tex
from armkit.symbolic.tidy import tidy
from armkit.symbolic.trig import pythagoras

RTOL, ATOL = 2e-3, 5e-4
"""Stated numbers are compared within the precision of a 4-digit printout."""


def fmt(value: Any) -> str:
    """Numbers and arrays as inline math (4 significant digits; a vector as a row)."""
    if value is None:
        return "undefined"
    array = np.asarray(value, dtype=float)
    if array.ndim == 1 and array.size > 1:
        return "$\\left(" + ", ".join(number_tex(v) for v in array) + "\\right)$"
    return f"${numbers_tex(array)}$"


def _evaluate(expr, subs) -> np.ndarray:
    if not isinstance(expr, sp.MatrixBase):
        return np.array(float(sp.N(expr.subs(dict(subs)))))
    return np.array(sp.Matrix(expr).subs(dict(subs)).evalf(), dtype=float)


def _probe(expr: sp.Expr, points: int = 3) -> float:
    """Largest |expr| at seeded random values of its symbols."""
    rng = np.random.default_rng(0)
    symbols = sorted(expr.free_symbols, key=sp.default_sort_key)
    f = sp.lambdify(symbols, expr, modules="numpy")
    return max(abs(complex(f(*rng.uniform(0.3, 1.7, len(symbols))))) for _ in range(points))


def symbolic_difference(computed: sp.Expr, stated: sp.Expr, free: Sequence[sp.Symbol] = ()
                        ) -> tuple[bool, sp.Expr | None, str]:
    r"""Return ``(equal, difference in compact form, method)``.

    Zero after expansion, or after clearing denominators and using
    :math:`\\sin^2 + \\cos^2 = 1`, or by ``sympy.simplify`` (small expressions): equal.
    A clearly nonzero value at a random point: different. Otherwise equal numerically at
    random points (said so in ``method``).
    """
    difference = sp.expand(computed - stated)
    if difference == 0:
        return True, sp.Integer(0), "symbolic"
    if difference.free_symbols and _probe(difference) > 1e-8:
        numerator, denominator = sp.fraction(sp.together(difference))
        return (False, tidy(numerator, CARTESIAN_TIDY) / tidy(denominator, CARTESIAN_TIDY),
                "symbolic")
    numerator = sp.fraction(sp.together(difference))[0]
    if pythagoras(sp.expand(numerator)) == 0:
        return True, sp.Integer(0), "symbolic"
    if (CARTESIAN_REFERENCE_SIMPLIFY.allows(sp.count_ops(difference))
            and sp.simplify(difference) == 0):
        return True, sp.Integer(0), "symbolic"
    if not difference.free_symbols:
        return abs(complex(difference.evalf())) <= 1e-12, difference, "numeric"
    return _probe(difference, 8) <= 1e-9, None, "numeric (8 random points)"


def _numbers_agree(stated: np.ndarray, computed: np.ndarray) -> bool:
    """Equal shapes, and equal within :data:`RTOL` and :data:`ATOL` times the scale."""
    scale = max(1.0, float(np.abs(computed).max(initial=0.0)))
    return stated.shape == computed.shape and numbers_within(
        "", stated, computed, rtol=RTOL, atol=ATOL * scale).agrees


def _term_breakdown(expr: sp.Expr, subs) -> str:
    terms = sp.Add.make_args(sp.expand(expr))
    if len(terms) > 8:
        return ""
    values = [float(sp.N(t.subs(dict(subs)))) for t in terms]
    return "$" + " = ".join([" + ".join(latex(t) for t in terms),
                             " + ".join(number_tex(v) for v in values),
                             number_tex(sum(values))]) + "$"


def _missing_term(expr: sp.Expr, stated: float, subs) -> str:
    """Name the one term of ``expr`` whose omission gives ``stated`` (empty if none)."""
    terms = sp.Add.make_args(sp.expand(expr))
    if len(terms) > 12:
        return ""
    values = [float(sp.N(t.subs(dict(subs)))) for t in terms]
    total = sum(values)
    found = [f"the term ${latex(t)} = {number_tex(v)}$" for t, v in zip(terms, values, strict=True)
             if v != 0 and abs(total - v - stated) <= ATOL * max(1.0, abs(stated))]
    return found[0] if len(found) == 1 else ""


def compare_symbolic(name: str, stated, c: Computed) -> Reference:
    """Compare a stated formula (matrix or scalar) with the computed one."""
    computed = c.symbolic.get(name)
    if computed is None:
        return Reference(name, False, f"armkit did not compute {name} symbolically "
                         "(too large or not defined for this robot), so it cannot be checked",
                         stated, None)
    if isinstance(stated, sp.MatrixBase) != isinstance(computed, sp.MatrixBase) or (
            isinstance(stated, sp.MatrixBase) and stated.shape != computed.shape):
        return Reference(name, False, f"stated {name} has the wrong shape", stated, computed)
    pairs = (list(zip(sp.Matrix(computed), sp.Matrix(stated), strict=True))
             if isinstance(stated, sp.MatrixBase) else [(computed, stated)])
    bad, method = [], "symbolic"
    for k, (a, b) in enumerate(pairs):
        equal, difference, method = symbolic_difference(a, b, c.q)
        if not equal:
            bad.append((k, a, b, difference))
    if not bad:
        return Reference(name, True, f"the stated {name} equals the one derived from first "
                         f"principles (the difference simplifies to 0, {method})", stated,
                         computed)
    k, a, b, difference = bad[0]
    where = ""
    if isinstance(stated, sp.MatrixBase):
        cols = stated.cols
        where = f" entry ({k // cols + 1},{k % cols + 1})"
    detail = f"{name}{where} differs from the one derived from first principles"
    if difference is not None:
        detail += (rf": $\text{{computed}} - \text{{stated}} = {latex(difference)}$")
    if not (a - b).free_symbols - set(c.subs):
        detail += (f" (at the evaluation point: computed {fmt(_evaluate(a, c.subs))}, "
                   f"stated {fmt(_evaluate(b, c.subs))})")
    return Reference(name, False, detail + ".", stated, computed)


def compare_numeric(name: str, stated: np.ndarray, c: Computed, stated_all: Mapping[str, Any]
                    ) -> Reference:
    """Compare a stated number or matrix at the evaluation point, explaining a mismatch.

    ``stated_all`` (every stated answer by name) is searched for the reason of a mismatch:
    a stated formula that gives the computed number, a stated intermediate value that gives
    the stated one.
    """
    computed = c.numeric.get(name)
    if computed is None and c.no_numbers:
        return Reference(name, False, f"armkit computed no numbers ({c.no_numbers}), "
                         f"so the stated {fmt(stated)} cannot be checked", stated, None)
    if computed is None:
        return Reference(name, False, f"{name} is not defined at the evaluation point "
                         f"(computed: undefined), but {fmt(stated)} was stated", stated, None)
    computed = np.asarray(computed, dtype=float)
    stated = np.asarray(stated, dtype=float).reshape(computed.shape) if np.size(
        stated) == computed.size else np.asarray(stated, dtype=float)
    if _numbers_agree(stated, computed):
        return Reference(name, True, f"stated {fmt(stated)} agrees with the computed "
                         f"{fmt(computed)}", stated, computed)
    detail = f"stated {fmt(stated)}, computed {fmt(computed)}"
    detail += _formula_reason(name, stated, computed, c, stated_all)
    if name == "M_value":
        detail += _entry_reason(stated, computed, c)
    if name == "Mp_value":
        detail += _chain_reason(stated, stated_all) + _elements_reason(c, stated_all)
    return Reference(name, False, detail + ".", stated, computed)


def _at_point(expr: Any, subs: Mapping[sp.Symbol, float]) -> np.ndarray | None:
    """Return the value of a stated formula at q* (``None`` when a symbol has no value)."""
    if not isinstance(expr, (sp.MatrixBase, sp.Expr)) or expr.free_symbols - set(subs):
        return None
    return _evaluate(expr, subs)


def _formula_reason(name: str, stated: np.ndarray, computed: np.ndarray, c: Computed,
                    stated_all: Mapping[str, Any]) -> str:
    """Whether the stated formula gives the computed number, not the stated one."""
    base = name.removesuffix("_value")
    own = _at_point(stated_all.get(base), c.subs)
    if own is None or stated.shape != computed.shape:
        return ""
    own = own.reshape(computed.shape)
    if _numbers_agree(own, computed) and not _numbers_agree(own, stated):
        return (f"; the stated formula for {base} itself gives {fmt(own)} here, so the "
                "stated number does not follow from the stated formula")
    return ""


def _entry_reason(stated: np.ndarray, computed: np.ndarray, c: Computed) -> str:
    """Explain the first wrong entry of ``M(q*)`` term by term (and a term it lacks)."""
    symbolic = c.symbolic.get("M")
    if not isinstance(symbolic, sp.MatrixBase) or stated.shape != computed.shape:
        return ""
    wrong = np.argwhere(~np.isclose(stated, computed, rtol=RTOL, atol=ATOL))
    if not len(wrong):
        return ""
    i, j = (int(k) for k in wrong[0])
    text = ""
    breakdown = _term_breakdown(symbolic[i, j], c.subs)
    if breakdown:
        text += f"; entry ({i + 1},{j + 1}) is {breakdown}"
    missing = _missing_term(symbolic[i, j], float(stated[i, j]), c.subs)
    if missing:
        text += f"; the stated value is what this sum gives without {missing}"
    return text


def _chain_reason(stated: np.ndarray, stated_all: Mapping[str, Any]) -> str:
    """Whether the stated ``M_p(q*)`` follows from the stated ``M(q*)`` and ``J^-1(q*)``."""
    if not {"M_value", "Jinv_value"} <= set(stated_all):
        return ""
    Ms = np.asarray(stated_all["M_value"], float)
    Js = np.asarray(stated_all["Jinv_value"], float)
    if not Ms.shape == Js.shape == stated.shape:
        return ""
    chained = Js.T @ Ms @ Js
    if _numbers_agree(stated, chained):
        return (f"; $J^{{-T}} M J^{{-1}}$ with the stated $M(q^*)$ and $J^{{-1}}(q^*)$ gives "
                f"{fmt(chained)}, so the stated value inherits the stated $M(q^*)$")
    return ""


def _elements_reason(c: Computed, stated_all: Mapping[str, Any]) -> str:
    """Say what the stated element formulas ``Mp11``, ... give at q*."""
    own = [f"$M_{{p,{k[2:]}}}$ → {fmt(_at_point(v, c.subs))}" for k, v in stated_all.items()
           if ELEMENT.match(k)]
    return "; the stated element formulas give " + ", ".join(own) + " here" if own else ""


def _yes(value: Any) -> str:
    return "yes" if value else "no"


def compare_boolean(name: str, stated: bool, c: Computed) -> Reference:
    """Compare ``isotropic`` (M_p proportional to I at q*) or ``parallel``.

    ``parallel``: the acceleration is along every force, which is the same property.
    """
    computed = c.isotropic
    if computed is None and c.no_numbers:
        return Reference(name, False, f"armkit computed no numbers ({c.no_numbers}), "
                         "so this cannot be checked", stated, None)
    if computed is None:
        return Reference(name, False, "undefined at the evaluation point (singular)", stated,
                         None)
    eig = c.eigenvalues
    what = ("$M_p(q^*)$ is a multiple of $I$" if name == "isotropic" else
            "the tip acceleration has the direction of every force")
    if bool(stated) == bool(computed):
        return Reference(name, True, f"stated and computed: {what} is {_yes(computed)} "
                         f"(eigenvalues of $M_p$: {fmt(eig)} kg)", stated, computed)
    detail = (f"stated {_yes(stated)}, computed {_yes(computed)}: the eigenvalues of "
              f"$M_p(q^*)$ are {fmt(eig)} kg")
    if name == "parallel" and c.counterexample:
        detail += f"; {c.counterexample}"
    if c.isotropy_where:
        detail += f"; $M_p$ is isotropic where {c.isotropy_where}"
    if c.isotropy_at_point:
        detail += f"; at $q^*$ it would need {c.isotropy_at_point}"
    return Reference(name, False, detail + ".", stated, computed)


def compare_gain(name: str, stated: float, c: Computed) -> Reference:
    """Compare ``accel_gain``, the stated ``k`` in ``p'' = k F`` for every force."""
    mobility = c.numeric.get("mobility_value")
    if mobility is None:
        return Reference(name, False, "armkit computed no numbers, so this cannot be checked",
                         stated, None)
    G = np.asarray(mobility, float)
    expected = stated * np.eye(G.shape[0])
    mu = np.linalg.eigvalsh(G)
    if _numbers_agree(expected, G):
        return Reference(name, True, f"$M_p^{{-1}}(q^*)$ = {fmt(G)} = ${stated:g} I$, so "
                         f"$\\ddot p = {stated:g} F$ for every $F$", stated, G)
    return Reference(name, False, f"$\\ddot p = {stated:g} F$ for every $F$ needs "
                     f"$M_p^{{-1}}(q^*) = {stated:g} I$, but $M_p^{{-1}}(q^*) = J M^{{-1}} J^T$ = "
                     f"{fmt(G)} (eigenvalues {fmt(mu)}): the gain is between {mu.min():.4g} "
                     f"and {mu.max():.4g} depending on the direction of $F$.", stated, G)


def compare_singular(name: str, stated: list[sp.Expr], c: Computed) -> Reference:
    """Compare stated singular conditions ``f(q) = 0`` with the computed factors of det J."""
    factors = list(c.singular_factors)

    def same(a: sp.Expr, b: sp.Expr) -> bool:
        r = sp.simplify(a / b)
        return not (r.free_symbols & set(c.q))

    missing = [equation(f) for f in factors if not any(same(f, s) for s in stated)]
    extra = [equation(s) for s in stated if not any(same(f, s) for f in factors)]
    if not missing and not extra:
        return Reference(name, True, "the stated singular set is the computed one: "
                         + ", ".join(equation(f) for f in factors), stated, factors)
    return Reference(name, False, "computed singular conditions "
                     + (", ".join(equation(f) for f in factors) or "none")
                     + f"; not stated: {', '.join(missing) or 'none'}; stated but not "
                     f"singular: {', '.join(extra) or 'none'}.", stated, factors)


def compare_one(answer: StatedAnswer, c: Computed, stated_all: Mapping[str, Any]) -> Reference:
    """Compare one stated answer in the way its kind asks."""
    name, value = answer.name, answer.value
    if answer.kind in ("matrix", "expr"):
        return compare_symbolic(name, value, c)
    if answer.kind == "numeric":
        return compare_numeric(name, np.asarray(value, float), c, stated_all)
    if answer.kind == "boolean":
        return compare_boolean(name, value, c)
    if answer.kind == "number":
        return compare_gain(name, float(value), c)
    return compare_singular(name, list(value), c)


def compare_all(stated: Sequence[StatedAnswer], c: Computed) -> tuple[Reference, ...]:
    """Compare every stated answer, in the order given."""
    stated_all = {answer.name: answer.value for answer in stated}
    return tuple(compare_one(answer, c, stated_all) for answer in stated)


def reference_findings(references: Sequence[Reference]) -> tuple[str, ...]:
    """One finding per comparison: ``"Reference M: agrees - ..."``."""
    return tuple(f"Reference {r.name}: {'agrees' if r.agrees else 'DISAGREES'} - {r.detail}"
                 for r in references)
