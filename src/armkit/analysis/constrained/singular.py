r"""Where a constrained model breaks down, and whether that happens on :math:`h(q) = 0`.

Two loss-of-rank sets matter: where :math:`A(q)` drops rank (all m x m minors vanish)
and where :math:`\det [A; D] = 0`. Each is found symbolically when SymPy can solve it
(families such as :math:`q_2 = 0`), else it is surveyed numerically. A family is then
substituted into :math:`h` and checked for points *on* the constraint manifold:

* at the spec's parameter values, by solving the remaining equations numerically;
* over a parameter region given by inequalities (``l1 < k < l1 + l2``): equations left
  in the parameters alone (``l2 - l1 - k = 0``) are solved for one parameter and the
  others sampled; otherwise parameters are sampled inside the region.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np
import sympy as sp

from armkit.analysis.constrained.choice import normalized_det
from armkit.analysis.constrained.constraints import as_expr
from armkit.symbolic.budgets import (
    CONSTRAINED_SINGULAR_SOLVE,
    CONSTRAINED_TIDY,
    REGION_CONDITION_SOLVE,
    SolveBudget,
)
from armkit.symbolic.latex import latex
from armkit.symbolic.solve import bounded_solve
from armkit.symbolic.tidy import tidy

RESIDUAL_TOL = 1e-9
"""Largest |h| accepted as on the manifold."""

Inequality = tuple[sp.Expr, str, sp.Expr]
Compiled = Callable[[Sequence[float], Sequence[float]], np.ndarray]
"""``f(free joint values, parameter values) -> residuals``."""
SolvedCondition = list[tuple[sp.Symbol, list[tuple[sp.Expr, Callable]]]]


@dataclass(frozen=True)
class Family:
    """Configurations where some joints take given values (the rest free)."""

    values: Mapping[sp.Symbol, sp.Expr]

    def text(self) -> str:
        """``q1 = 0, q2 = π``."""
        return ", ".join(f"{s} = {sp.sstr(v)}" for s, v in self.values.items())

    def tex(self) -> str:
        r"""``$q_{1} = 0$, $q_{2} = \pi$`` (Markdown with TeX math, for the report)."""
        return ", ".join(f"${latex(s)} = {latex(v)}$" for s, v in self.values.items())


@dataclass(frozen=True)
class Reachability:
    """Whether a family meets :math:`h(q) = 0`.

    ``conditions`` are the equations left in the parameters alone; ``witness_q`` and
    ``witness_params`` give one point on the manifold when found.
    """

    family: Family
    conditions: tuple[sp.Expr, ...]
    at_params: bool | None
    witness_q: tuple[float, ...] | None = None
    in_region: bool | None = None
    region_witness: Mapping[str, float] = field(default_factory=dict)
    region_share: float | None = None
    region_condition: tuple[str, ...] = ()
    witnesses: tuple[tuple[float, ...], ...] = ()
    region_condition_tex: tuple[str, ...] = ()


def _solve(equations: Sequence[sp.Expr], variables: Sequence[sp.Symbol],
           budget: SolveBudget) -> list[dict[sp.Symbol, sp.Expr]] | None:
    """Solutions of :func:`armkit.symbolic.solve.bounded_solve` within ``budget``, or ``None``.

    ``None`` when the equations are over budget, SymPy failed or did not finish in time:
    the set is then surveyed numerically.

    >>> x = sp.Symbol("x")
    >>> _solve([sp.sin(x)], [x], CONSTRAINED_SINGULAR_SOLVE)
    [{x: 0}, {x: pi}]
    """
    return bounded_solve(equations, variables, max_ops=budget.max_ops,
                         max_unknowns=budget.max_unknowns, timeout=budget.timeout).solutions


def _principal(value: sp.Expr) -> sp.Expr:
    """Bring a multiple of π into (-π, π]; anything else unchanged."""
    ratio = sp.nsimplify(value / sp.pi) if value.is_number else None
    if ratio is not None and ratio.is_Rational:
        wrapped = ratio - 2 * sp.floor((ratio + 1) / 2)
        if wrapped == -1:
            wrapped = sp.Integer(1)
        return wrapped * sp.pi
    return value


def _families_from_solutions(solutions: list | dict, variables: Sequence[sp.Symbol]
                             ) -> list[Family]:
    out: list[Family] = []
    if isinstance(solutions, dict):
        solutions = [solutions]
    for sol in solutions:
        if isinstance(sol, dict):
            found = {v: sol[v] for v in variables if v in sol}
        else:
            found = dict(zip(variables, sol, strict=False))
        values = {s: _principal(as_expr(v)) for s, v in found.items()}
        if values and all(values != f.values for f in out):
            out.append(Family(values))
    return out


def zero_set(expr: sp.Expr, q: Sequence[sp.Symbol]) -> tuple[list[Family], list[sp.Expr]]:
    """Return the zero set of one expression.

    That is the families solved per factor, and the factors SymPy could not solve (within
    :data:`armkit.symbolic.budgets.CONSTRAINED_SINGULAR_SOLVE`).

    >>> q1, q2, l = sp.symbols("q1 q2 l")
    >>> families, unsolved = zero_set(l * sp.sin(q2), (q1, q2))
    >>> [f.text() for f in families], unsolved
    (['q2 = 0', 'q2 = pi'], [])
    """
    families: list[Family] = []
    unsolved: list[sp.Expr] = []
    for factor, _ in sp.factor_list(sp.factor(expr))[1]:
        variables = [s for s in q if s in factor.free_symbols]
        if not variables:
            continue
        solutions = _solve([factor], [variables[-1]], CONSTRAINED_SINGULAR_SOLVE)
        if solutions is None:
            unsolved.append(factor)
            continue
        families.extend(_families_from_solutions(solutions, [variables[-1]]))
    return families, unsolved


def zero_families(expr: sp.Expr, q: Sequence[sp.Symbol]) -> list[Family] | None:
    """Return the families of :func:`zero_set`, or ``None`` when a factor was not solved."""
    families, unsolved = zero_set(expr, q)
    return None if unsolved else families


def rank_drop_families(A: sp.MatrixBase, q: Sequence[sp.Symbol]) -> tuple[list[sp.Expr],
                                                                         list[Family] | None]:
    """Return the m x m minors of ``A`` and the families where they all vanish.

    The families are ``None`` when not solved symbolically.
    """
    A = sp.Matrix(A)
    m, n = A.shape
    minors = []
    for cols in itertools.combinations(range(n), m):
        d = tidy(A[:, list(cols)].det(method="berkowitz"), CONSTRAINED_TIDY)
        if d != 0 and d not in minors and -d not in minors:
            minors.append(d)
    if any(not (d.free_symbols & set(q)) for d in minors):
        return minors, []  # a constant nonzero minor: full rank everywhere
    equations = [sp.Mul(*[f for f, _ in sp.factor_list(d)[1] if f.free_symbols & set(q)])
                 for d in minors]
    variables = [s for s in q if any(s in e.free_symbols for e in equations)]
    solutions = _solve(equations, variables, CONSTRAINED_SINGULAR_SOLVE)
    if solutions is None:
        return minors, None
    return minors, _families_from_solutions(solutions, variables)


def _restricted(h: sp.MatrixBase, family: Family, q: Sequence[sp.Symbol]
                ) -> tuple[list[sp.Expr], tuple[sp.Expr, ...], list[sp.Expr], list[sp.Symbol]]:
    """``(h on the family, conditions on parameters alone, the rest, the free joints)``."""
    reduced = [sp.expand(e) for e in sp.Matrix(h).subs(dict(family.values))]
    free_q = [s for s in q if s not in family.values]
    conditions = tuple(e for e in reduced if not (e.free_symbols & set(free_q)) and e != 0)
    remaining = [e for e in reduced if e.free_symbols & set(free_q)]
    return reduced, conditions, remaining, free_q


def _compile(exprs: Sequence[sp.Expr], free_q: Sequence[sp.Symbol],
             symbols: Sequence[sp.Symbol]) -> Compiled | None:
    if not exprs:
        return None
    f = sp.lambdify([list(free_q), list(symbols)], list(exprs), modules="numpy")
    return lambda x, p: np.array(f(list(x), list(p)), dtype=float).reshape(-1)


def _solve_numeric(f: Compiled | None, n_free: int, p: Sequence[float],
                   rng: np.random.Generator, starts: int = 8) -> np.ndarray | None:
    if f is None:
        return np.zeros(n_free)
    from scipy.optimize import least_squares  # SciPy's optimizer: 0.4 s to import, rarely used

    for _ in range(starts):
        x0 = rng.uniform(-np.pi, np.pi, n_free)
        sol = least_squares(lambda x: f(x, p), x0, xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if np.abs(f(sol.x, p)).max() < RESIDUAL_TOL:
            return sol.x
    return None


def _all_solutions(f: Compiled | None, n_free: int, p: Sequence[float],
                   rng: np.random.Generator, starts: int = 12, limit: int = 4
                   ) -> list[np.ndarray]:
    """Distinct solutions (mod 2π) from several starts."""
    if f is None:
        return [np.zeros(n_free)]
    found: list[np.ndarray] = []
    for _ in range(starts):
        x = _solve_numeric(f, n_free, p, rng, starts=1)
        if x is None:
            continue
        if all(np.abs(np.angle(np.exp(1j * (x - y)))).max() > 1e-6 for y in found):
            found.append(x)
        if len(found) >= limit:
            break
    return found


def _full_q(family: Family, free_q: Sequence[sp.Symbol], x: np.ndarray,
            q: Sequence[sp.Symbol], values: Mapping[sp.Symbol, float]
            ) -> tuple[float, ...] | None:
    """Return the whole configuration, or ``None``.

    The free joints are at ``x`` and the family's joints at their values, which may depend
    on the free joints (``q2 = -2 atan(tan q1)``); ``None`` when a value is not a finite
    real number there (e.g. ``tan`` at π/2).
    """
    free: dict[sp.Symbol, float] = dict(zip(free_q, (float(v) for v in x), strict=False))
    fixed: dict[sp.Symbol, float] = {}
    for s, v in family.values.items():
        value = sp.N(as_expr(v).subs(values).subs(free))
        if not value.is_number:
            return None
        z = complex(value)
        if not (np.isfinite(z.real) and abs(z.imag) <= 1e-9 * max(1.0, abs(z.real))):
            return None
        fixed[s] = z.real
    return tuple(float(fixed.get(s, free.get(s, 0.0))) for s in q)


def satisfies(inequalities: Sequence[Inequality], values: Mapping[sp.Symbol, float],
              margin: float = 1e-9) -> bool:
    """Whether every strict or non-strict inequality holds at ``values``.

    >>> a, b = sp.symbols("a b")
    >>> satisfies([(a, "<", b)], {a: 1.0, b: 2.0}), satisfies([(a, ">=", b)], {a: 1.0, b: 2.0})
    (True, False)
    """
    gaps = [float(sp.N((lhs - rhs).subs(values))) for lhs, _, rhs in inequalities]
    return _holds([op for _, op, _ in inequalities], gaps, margin)


def _holds(ops: Sequence[str], gaps: Sequence[float], margin: float = 1e-9) -> bool:
    for op, d in zip(ops, gaps, strict=False):
        if op == "<" and not d < -margin or op == "<=" and not d <= margin:
            return False
        if op == ">" and not d > margin or op == ">=" and not d >= -margin:
            return False
    return True


def sample_symbol(symbol: sp.Symbol, rng: np.random.Generator) -> float:
    """Draw a random value: (0.1, 3) for positive symbols, (-3, 3) otherwise."""
    return float(rng.uniform(0.1, 3.0) if symbol.is_positive else rng.uniform(-3.0, 3.0))


def _solved_condition(conditions: Sequence[sp.Expr], symbols: Sequence[sp.Symbol],
                      inequalities: Sequence[Inequality] = ()) -> SolvedCondition:
    """Solve the first condition for the symbol that appears in the most inequalities.

    The result is [(symbol, [(solution, compiled solution)])] (at most one entry).
    """
    if not conditions:
        return []
    out: SolvedCondition = []

    def weight(s: sp.Symbol) -> tuple[int, str]:
        return (-sum(s in (a - b).free_symbols for a, _, b in inequalities), s.name)

    for s in sorted(conditions[0].free_symbols, key=weight):
        found = _solve([conditions[0]], [s], REGION_CONDITION_SOLVE)
        sols = [d[s] for d in found or [] if s in d]
        if sols:
            out.append((s, [(sol, sp.lambdify([list(symbols)], sol, modules="numpy"))
                            for sol in sols]))
            break
    return out


def region_condition(inequalities: Sequence[Inequality], symbol: sp.Symbol, value: sp.Expr,
                     tex: bool = False) -> tuple[str, ...]:
    """Return the inequalities after ``symbol = value``, without those that always hold.

    ``tex``: as TeX math in Markdown (``$2 l_{1} - l_{2} < 0$``) for the report.

    >>> l1, l2, k = sp.symbols("l1 l2 k", positive=True)
    >>> region_condition([(l1, "<", k), (k, "<", l1 + l2)], k, l2 - l1)
    ('2*l1 - l2 < 0',)
    """
    out = []
    for lhs, op, rhs in inequalities:
        d = sp.simplify((lhs - rhs).subs(symbol, value))
        flip = op in (">", ">=")
        d = -d if flip else d
        strict = op in ("<", ">")
        if (d.is_negative if strict else d.is_nonpositive):
            continue
        if tex:
            out.append(f"${latex(d)} {'<' if strict else chr(92) + 'le'} 0$")
        else:
            out.append(f"{sp.sstr(d)} {'<' if strict else '<='} 0")
    return tuple(out)


def _at_params(family: Family, f: Compiled | None, cond: Compiled | None,
               free_q: Sequence[sp.Symbol], q: Sequence[sp.Symbol],
               params: Mapping[sp.Symbol, float], region_symbols: Sequence[sp.Symbol],
               rng: np.random.Generator) -> tuple[tuple[float, ...], ...] | None:
    """Find the family's configurations on h(q) = 0 at ``params`` (``None``: values missing)."""
    if not all(s in params for s in region_symbols):
        return None
    p = [params[s] for s in region_symbols]
    ok = cond is None or np.abs(cond((), p)).max() < RESIDUAL_TOL
    xs = _all_solutions(f, len(free_q), p, rng) if ok else []
    return tuple(w for w in (_full_q(family, free_q, x, q, params) for x in xs)
                 if w is not None)


def _impose(values: dict[sp.Symbol, float], solved: SolvedCondition,
            region_symbols: Sequence[sp.Symbol]) -> tuple[sp.Symbol, sp.Expr] | None:
    """Set one parameter in ``values`` so that the solved condition holds.

    Returns the ``(symbol, solution)`` used, or ``None`` when no solution is real (and
    positive for a positive symbol) at the other values.
    """
    for s, sols in solved:
        for expr, sol in sols:
            value = complex(sol([values[r] for r in region_symbols]))
            if abs(value.imag) < 1e-12 and (not s.is_positive or value.real > 0):
                values[s] = value.real
                return s, expr
    return None


@dataclass(frozen=True)
class _RegionSearch:
    hits: int
    tried: int
    witness: Mapping[str, float]
    used: tuple[sp.Symbol, sp.Expr] | None


def _search_region(f: Compiled | None, cond: Compiled | None, conditions: Sequence[sp.Expr],
                   n_free: int, region_symbols: Sequence[sp.Symbol],
                   inequalities: Sequence[Inequality], rng: np.random.Generator,
                   region_samples: int) -> _RegionSearch:
    """Sample parameters in the region and look for the family on h(q) = 0 there."""
    solved = _solved_condition(conditions, region_symbols, inequalities)
    gaps = sp.lambdify([list(region_symbols)], [a - b for a, _, b in inequalities],
                       modules="numpy")
    ops = [op for _, op, _ in inequalities]
    hits, tried = 0, 0
    region_witness: dict[str, float] = {}
    used = None
    for _ in range(region_samples):
        values = {s: sample_symbol(s, rng) for s in region_symbols}
        candidate = _impose(values, solved, region_symbols) if conditions else None
        if conditions and candidate is None:
            continue
        p = [values[s] for s in region_symbols]
        if not _holds(ops, gaps(p)):
            continue
        if cond is not None and np.abs(cond((), p)).max() >= RESIDUAL_TOL:
            continue
        tried += 1
        x = _solve_numeric(f, n_free, p, rng, starts=4)
        if x is not None:
            hits += 1
            if not region_witness:
                region_witness = {s.name: v for s, v in values.items()}
                used = candidate
    return _RegionSearch(hits, tried, region_witness, used)


def reachability(h: sp.MatrixBase, family: Family, q: Sequence[sp.Symbol],
                 params: Mapping[sp.Symbol, float], inequalities: Sequence[Inequality] = (),
                 rng: np.random.Generator | None = None, region_samples: int = 60
                 ) -> Reachability:
    """Whether the family meets :math:`h(q) = 0` at ``params`` and inside the region."""
    rng = rng or np.random.default_rng(0)
    reduced, conditions, remaining, free_q = _restricted(h, family, q)
    symbols = sorted(set().union(*[e.free_symbols for e in reduced]) - set(q),
                     key=lambda s: s.name)
    region_symbols = sorted(set(symbols) | set().union(
        *[(a - b).free_symbols for a, _, b in inequalities]), key=lambda s: s.name)
    f = _compile(remaining, free_q, region_symbols)
    cond = _compile(conditions, (), region_symbols)
    found = _at_params(family, f, cond, free_q, q, params, region_symbols, rng)
    witnesses = found or ()
    at_params = None if found is None else bool(found)
    witness = witnesses[0] if witnesses else None
    if not inequalities:
        return Reachability(family, conditions, at_params, witness, witnesses=witnesses)
    region = _search_region(f, cond, conditions, len(free_q), region_symbols, inequalities,
                            rng, region_samples)
    share = region.hits / region.tried if region.tried else None
    condition = region_condition(inequalities, *region.used) if region.used else ()
    tex = region_condition(inequalities, *region.used, tex=True) if region.used else ()
    return Reachability(family, conditions, at_params, witness, region.hits > 0,
                        region.witness, share, condition, witnesses, tex)


@dataclass(frozen=True)
class Survey:
    """Numeric survey over configurations sampled on :math:`h(q) = 0`."""

    samples: int
    min_rank_measure: float
    min_rank_q: tuple[float, ...]
    min_det_measure: float
    min_det_q: tuple[float, ...]


def manifold_samples(project: Callable[[np.ndarray], np.ndarray], n: int,
                     rng: np.random.Generator, count: int = 300) -> np.ndarray:
    """Sample configurations on the manifold.

    Random guesses in [-π, π]^n projected by ``project`` (not wrapped: a constraint such
    as q1 + q2 + q3 = π/2 is not 2π-periodic).
    """
    out = []
    for _ in range(count):
        try:
            q = project(rng.uniform(-np.pi, np.pi, n))
        except ArithmeticError:
            continue
        out.append(q)
    return np.array(out).reshape(-1, n)


def survey(samples: np.ndarray, A: Callable[[np.ndarray], np.ndarray],
           D: Callable[[np.ndarray], np.ndarray] | None = None) -> Survey:
    """Smallest conditioning of A (σ_min / σ_max) and of [A; D] over ``samples``."""
    As = A(samples)
    sv = np.linalg.svd(As, compute_uv=False)
    rank_measure = sv[:, -1] / np.maximum(sv[:, 0], 1e-300)
    i = int(rank_measure.argmin())
    det_min, j = float("nan"), 0
    if D is not None:
        square = np.concatenate([As, D(samples)], axis=1)
        measure = normalized_det(square)
        j = int(measure.argmin())
        det_min = float(measure[j])
    return Survey(len(samples), float(rank_measure[i]), tuple(samples[i]), det_min,
                  tuple(samples[j]))
