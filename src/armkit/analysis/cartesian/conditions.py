r"""Where :math:`M_p` breaks down and where it is isotropic, found symbolically.

* **Singular set**: square :math:`J`: the factors of :math:`\det J` that depend on
  :math:`q`, each named as an equation (``d2 + q2 = 0``) and solved for the joint
  variables when SymPy can (``q2 = -d2``). Redundant :math:`J`: all :math:`m \times m`
  minors vanish together.
* **Isotropy** (:math:`M_p \propto I`): the off-diagonal entries vanish and the diagonal
  entries are equal. Both are stated on the numerator of :math:`M_p` (square case) or on
  :math:`G \propto M_p^{-1}` (redundant case), where no division occurs; the equations are
  solved for :math:`q` (with the parameters kept symbolic), and, at a given
  configuration, reduced to conditions on the parameters alone.

``sympy.solve`` can run for a very long time on trigonometric systems, so it is called
only on small inputs and in a child process stopped after a timeout
(:data:`armkit.symbolic.budgets.ISOTROPY_SOLVE` and the singular-set budgets beside it).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import sympy as sp

from armkit.analysis.cartesian.inertia import CartesianInertia
from armkit.analysis.cartesian.spatial import harmonic_solution
from armkit.symbolic.budgets import (
    CARTESIAN_TIDY,
    ISOTROPY_AT_POINT,
    ISOTROPY_SOLVE,
    SINGULAR_FACTOR_SOLVE,
    SINGULAR_FACTOR_TIDY,
    SINGULAR_MINORS_SOLVE,
)
from armkit.symbolic.latex import equation, inline, latex, number_tex
from armkit.symbolic.solve import bounded_solve
from armkit.symbolic.tidy import tidy


def describe_solution(solution: Mapping[sp.Symbol, sp.Expr], unknowns: Sequence[sp.Symbol],
                      tex: bool = False) -> str:
    """``"q2 = -d2 (any q1)"`` for a solution dict (``tex``: as TeX math in Markdown)."""
    items = sorted(solution.items(), key=lambda kv: sp.default_sort_key(kv[0]))
    if tex:
        parts = [equation(k, v) for k, v in items]
        free = [inline(u) for u in unknowns if u not in solution]
    else:
        parts = [f"{sp.sstr(k)} = {sp.sstr(v)}" for k, v in items]
        free = [sp.sstr(u) for u in unknowns if u not in solution]
    text = ", ".join(parts) if parts else "every configuration"
    if parts and free:
        text += f" (any {', '.join(free)})"
    return text


@dataclass(frozen=True)
class Singularity:
    """One family of singular configurations.

    Attributes
    ----------
    condition : str
        The equation, e.g. ``"d2 + q2 = 0"``.
    expr : sympy.Expr
        Its left-hand side.
    solutions : tuple of str
        Solved for the joint variables (``"q2 = -d2 (any q1)"``), empty when not solved.
    note : str
        Why it was not solved (empty when it was).
    name : str
        What the singularity is, for spatial arms decoupled at the wrist (``"wrist
        singularity (...)"``, ``"elbow ..."``, ``"shoulder ..."``); empty otherwise.
    """

    condition: str
    expr: sp.Expr
    solutions: tuple[str, ...] = ()
    note: str = ""
    solutions_tex: tuple[str, ...] = ()
    """The solutions as Markdown with TeX math, for the report."""

    @property
    def condition_tex(self) -> str:
        """The condition as TeX math (``$d_{2} + q_{2} = 0$``)."""
        if self.condition.startswith("all "):
            return self.condition
        return equation(self.expr)
    name: str = ""


def singular_set(ci: CartesianInertia) -> tuple[Singularity, ...]:
    """Find the singular configurations of the task Jacobian of ``ci``.

    Examples
    --------
    >>> from armkit.model import planar_chain, PlanarLink
    >>> from armkit.analysis.cartesian.inertia import cartesian_inertia
    >>> arm = planar_chain([PlanarLink("R", 1, 1, 1), PlanarLink("R", 1, 1, 1)])
    >>> [s.condition for s in singular_set(cartesian_inertia(arm))]
    ['sin(q2) = 0']
    """
    q = ci.robot.q
    if ci.numeric_route:
        return _decoupled_set(ci)
    if ci.square:
        _, factors = sp.factor_list(ci.detJ)
        found = []
        for factor, _ in factors:
            unknowns = [s for s in q if factor.has(s)]
            if not unknowns:
                continue
            if SINGULAR_FACTOR_TIDY.allows(sp.count_ops(factor)):
                factor = tidy(factor, CARTESIAN_TIDY)   # e.g. 2 c2 c3 - 2 s2 s3 -> 2 c23
            budget = SINGULAR_FACTOR_SOLVE
            outcome = bounded_solve([factor], unknowns, max_ops=budget.max_ops,
                                    max_unknowns=budget.max_unknowns, timeout=budget.timeout)
            described = tuple(describe_solution(s, q) for s in outcome.solutions or [])
            tex = tuple(describe_solution(s, q, tex=True) for s in outcome.solutions or [])
            found.append(Singularity(f"{sp.sstr(factor)} = 0", factor, described,
                                     outcome.note, tex))
        return tuple(found)
    J = sp.Matrix(ci.J)
    minors = []
    for columns in itertools.combinations(range(J.cols), J.rows):
        minor = tidy(J[:, list(columns)].det(method="berkowitz"), CARTESIAN_TIDY)
        if minor != 0 and minor not in minors:
            minors.append(minor)
    unknowns = [s for s in q if any(m.has(s) for m in minors)]
    budget = SINGULAR_MINORS_SOLVE
    outcome = bounded_solve(minors, unknowns, max_ops=budget.max_ops,
                            max_unknowns=budget.max_unknowns, timeout=budget.timeout)
    described = tuple(describe_solution(s, q) for s in outcome.solutions or [])
    tex = tuple(describe_solution(s, q, tex=True) for s in outcome.solutions or [])
    names = f"all {J.rows}x{J.rows} minors of J vanish"
    return (Singularity(f"{names}: " + ", ".join(f"{sp.sstr(m)} = 0" for m in minors),
                        ci.detJ, described, outcome.note, tex),)


def _solve_factor(factor: sp.Expr, q: Sequence[sp.Symbol], name: str = "") -> Singularity:
    """Solve one factor of a Jacobian determinant within the singular-factor budget."""
    unknowns = [s for s in q if factor.has(s)]
    budget = SINGULAR_FACTOR_SOLVE
    outcome = bounded_solve([factor], unknowns, max_ops=budget.max_ops,
                            max_unknowns=budget.max_unknowns, timeout=budget.timeout)
    described = tuple(describe_solution(s, q) for s in outcome.solutions or [])
    tex = tuple(describe_solution(s, q, tex=True) for s in outcome.solutions or [])
    return Singularity(f"{sp.sstr(factor)} = 0", factor, described, outcome.note, tex,
                       name=name)


def _decoupled_set(ci: CartesianInertia) -> tuple[Singularity, ...]:
    r"""Return the singular set of a spatial arm on the numeric route (wrist decoupling).

    Pose task of a six-joint arm with a spherical wrist: every factor of
    :math:`\det J_{11} \det J_{22}`, named; position task at the wrist centre: the arm's
    factors; otherwise a description (the rank is still evaluated at q*).
    """
    found = ci.decoupling
    q = ci.robot.q
    if found is not None and (ci.square or (ci.m == 3 and found.tip_at_wrist)):
        factors = [f for f in found.factors if ci.square or f.role != "wrist"]
        out = []
        for f in factors:
            closed = harmonic_solution(f.expr, ci.robot)
            out.append(Singularity(f"{sp.sstr(f.expr)} = 0", f.expr, (closed,), "",
                                   name=f.description) if closed else
                       _solve_factor(f.expr, q, f.description))
        return tuple(out)
    why = ("the last three joint axes do not meet in one point" if found is None else
           "the tip is not the wrist centre")
    return (Singularity("rank J < m", sp.nan, (), f"not derived symbolically ({why}; "
                        "numeric route): the rank of J is evaluated at q*"),)


@dataclass(frozen=True)
class IsotropyConditions:
    r"""When :math:`M_p(q) \propto I`.

    Attributes
    ----------
    equations : tuple of sympy.Expr
        Expressions that must all vanish (off-diagonal entries, differences of diagonal
        entries, of the division-free form of :math:`M_p` or :math:`M_p^{-1}`).
    solutions : tuple of str
        Solved for ``q`` (parameters symbolic), e.g. ``"q2 = (I1 + ...)/(2*d2*m2) (any q1)"``.
    solution_values : tuple of str
        The same with the numeric parameters substituted.
    note : str
        Why the equations were not solved (empty when they were).
    at_point : tuple of sympy.Expr
        The equations at the evaluation configuration: conditions on the parameters.
    """

    equations: tuple[sp.Expr, ...]
    solutions: tuple[str, ...]
    solution_values: tuple[str, ...]
    note: str
    at_point: tuple[sp.Expr, ...] = ()
    at_point_parameters: tuple[str, ...] = ()
    solutions_tex: tuple[str, ...] = ()
    solution_values_tex: tuple[str, ...] = ()
    at_point_parameters_tex: tuple[str, ...] = ()


def isotropy_equations(ci: CartesianInertia) -> tuple[sp.Expr, ...]:
    """Return the expressions that vanish exactly where :math:`M_p` is isotropic."""
    N = sp.Matrix(ci.numerator)

    def small(e):
        return tidy(e, CARTESIAN_TIDY) if ISOTROPY_SOLVE.allows(sp.count_ops(e)) else e

    equations = []
    for i in range(N.rows):
        for j in range(i + 1, N.cols):
            equations.append(small(N[i, j]))
    for i in range(1, N.rows):
        equations.append(small(N[i, i] - N[0, 0]))
    return tuple(e for e in equations if e != 0)


def isotropy_conditions(ci: CartesianInertia,
                        q_value: Sequence[float] | np.ndarray | None = None, *,
                        params: Mapping[sp.Symbol, float] | None = None,
                        timeout: float = ISOTROPY_SOLVE.timeout) -> IsotropyConditions:
    """Solve the isotropy equations for ``q`` and reduce them at ``q_value``.

    Parameters
    ----------
    ci : CartesianInertia
    q_value : sequence of float, optional
        The evaluation configuration (exact rationals are used for integers).
    params : mapping, optional
        Numeric parameter values for :attr:`IsotropyConditions.solution_values`.
    """
    params = dict(params if params is not None else ci.robot.params)
    if ci.numerator is None:
        return IsotropyConditions((), (), (), f"not derived symbolically ({ci.robot.n} joints)")
    equations = isotropy_equations(ci)
    q = ci.robot.q
    unknowns = [s for s in q if any(e.has(s) for e in equations)]
    outcome = bounded_solve(equations, unknowns, max_ops=ISOTROPY_SOLVE.max_ops,
                            max_unknowns=ISOTROPY_SOLVE.max_unknowns, timeout=timeout)
    described = tuple(describe_solution(s, q) for s in outcome.solutions or [])
    described_tex = tuple(describe_solution(s, q, tex=True) for s in outcome.solutions or [])
    numeric, numeric_tex = [], []
    for s in outcome.solutions or []:
        values = {k: v.subs(params) for k, v in s.items()}
        shown = {k: sp.Symbol(f"{float(v):.6g}") if v.is_number and v.is_real else v
                 for k, v in values.items()}
        numeric.append(describe_solution(shown, q))
        numeric_tex.append(describe_solution(shown, q, tex=True))
    at_point: tuple[sp.Expr, ...] = ()
    if q_value is not None:
        values = {qi: sp.nsimplify(v, rational=True) for qi, v in zip(q, q_value, strict=True)}
        reduced = [e.subs(values) for e in equations]
        if ISOTROPY_AT_POINT.allows(sum(sp.count_ops(e) for e in reduced)):
            at_point = tuple(e for e in (sp.factor(tidy(e, CARTESIAN_TIDY)) for e in reduced)
                             if e != 0)
    return IsotropyConditions(equations, described, tuple(numeric), outcome.note, at_point,
                              _parameter_values(at_point, params), described_tex,
                              tuple(numeric_tex), _parameter_values(at_point, params, tex=True))


def _parameter_values(at_point: Sequence[sp.Expr], params: Mapping[sp.Symbol, float],
                      tex: bool = False) -> tuple[str, ...]:
    """Return parameter values that would make ``M_p`` isotropic at the point.

    For a single condition linear in a parameter: its value with the others as given, e.g.
    ``"I1 = 0 (given 0.25)"``.
    """
    if len(at_point) != 1:
        return ()
    (equation,) = at_point
    out = []
    for symbol in sorted(equation.free_symbols & set(params), key=sp.default_sort_key):
        if sp.degree(equation, symbol) != 1:
            continue
        root = sp.solve(equation, symbol)
        others = {k: v for k, v in params.items() if k != symbol}
        if len(root) == 1 and not (value := root[0].subs(others)).free_symbols:
            if tex:
                out.append(f"${latex(symbol)} = {number_tex(float(value))}$ (given "
                           f"${number_tex(params[symbol])}$)")
            else:
                out.append(f"{symbol} = {float(value):.4g} (given {params[symbol]:.4g})")
    return tuple(out)
