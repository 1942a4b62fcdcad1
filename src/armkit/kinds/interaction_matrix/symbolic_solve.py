r"""Solve a symbolic-only ``interaction-matrix`` problem (no ``[evaluate]``).

J of the feature with every :math:`u_i, v_i, Z_i` and the focal length kept symbolic; its
generic rank, the numeric rank at seeded random admissible values (image coordinates
within :math:`\pm\lambda/2`, depths in [0.5, 2] and the symbols without a value in
[0.5, 2]; the largest rank over :data:`RANK_DRAWS` draws); the free-variable null-space
basis when :data:`armkit.symbolic.budgets.INTERACTION_SYMBOLIC_NULL` allows, checked at
another random point; and the stated symbolic answers. No numbers, figures or servo.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import sympy as sp

from armkit.kinds.base import SolveContext
from armkit.kinds.compare import compare_expression
from armkit.kinds.interaction_matrix.analysis import SYMBOLIC_NULL_MAX_RANK, readable
from armkit.kinds.interaction_matrix.printing import ordered_matrix_latex, textbook_latex
from armkit.kinds.interaction_matrix.steps import chain_rule_step, point_feature_step
from armkit.kinds.interaction_matrix.symbolic_inputs import SymbolicProblem
from armkit.results import ProblemResult, Reference, Step
from armkit.symbolic.budgets import INTERACTION_SYMBOLIC_NULL, INTERACTION_TIDY
from armkit.symbolic.latex import latex
from armkit.vision.features import VELOCITY_NAMES
from armkit.vision.nullspace import numeric_rank, select_pivots, symbolic_null_basis

NAME = "interaction-matrix"
SEED = 20200911
RANK_DRAWS = 3
"""Random admissible points at which the generic rank is taken (the largest rank wins)."""
MAX_TRIES = 20
"""Random points tried for each draw before giving up (J not real or not finite there)."""
ZERO_RTOL = 1e-9


def _draw(problem: SymbolicProblem, symbols: set[sp.Symbol], rng: np.random.Generator
          ) -> dict[sp.Symbol, float]:
    """Return one random admissible point of every symbol of J."""
    sym = problem.symbols
    values = {s: float(rng.uniform(0.5, 2.0)) for s in symbols}
    values.update(problem.values)
    lam = float(values.get(sym.focal, sym.focal) if isinstance(sym.focal, sp.Symbol)
                else sym.focal)
    for s in (*sym.u, *sym.v):
        values[s] = float(lam * rng.uniform(-0.5, 0.5))
    return values


def _value(matrix: sp.Matrix, values: dict[sp.Symbol, float]) -> np.ndarray | None:
    """Return ``matrix`` at ``values`` as floats, or ``None`` when not real and finite."""
    try:
        array = np.array(matrix.subs(values).evalf(), dtype=float)
    except (TypeError, ValueError):
        return None
    return array if np.all(np.isfinite(array)) else None


def _points(problem: SymbolicProblem, J: sp.Matrix, count: int, rng: np.random.Generator
            ) -> list[tuple[dict[sp.Symbol, float], np.ndarray]]:
    """Return up to ``count`` admissible random points with J there."""
    found = []
    for _ in range(count * MAX_TRIES):
        values = _draw(problem, J.free_symbols, rng)
        value = _value(J, values)
        if value is not None:
            found.append((values, value))
            if len(found) == count:
                break
    return found


def _null_basis(J: sp.Matrix, first: np.ndarray, check: tuple[dict, np.ndarray] | None
                ) -> tuple[int, tuple[sp.Matrix, ...] | None, str]:
    """Return the rank at ``first``, the symbolic basis (or ``None``) and a note."""
    rows, pivots = select_pivots(first)
    rank = len(pivots)
    if rank == 6:
        return rank, (), "J has full column rank: the null space is {0}"
    if rank > SYMBOLIC_NULL_MAX_RANK:
        return rank, None, (f"symbolic basis not attempted (generic rank {rank} > "
                            f"{SYMBOLIC_NULL_MAX_RANK})")
    ops = int(sp.count_ops(J))
    if not INTERACTION_SYMBOLIC_NULL.allows(ops):
        return rank, None, (f"symbolic basis not attempted (J has {ops} operations, over the "
                            f"{INTERACTION_SYMBOLIC_NULL.name} budget of "
                            f"{INTERACTION_SYMBOLIC_NULL.max_ops})")
    basis = tuple(b.applyfunc(readable) for b in symbolic_null_basis(J, rows, pivots))
    if check is not None:
        values, J_check = check
        for b in basis:
            x = _value(b, values)
            if x is None or np.abs(J_check @ x.reshape(6)).max() > ZERO_RTOL * max(
                    1.0, float(np.abs(J_check).max()) * float(np.abs(x).max())):
                return rank, None, "symbolic basis failed its check at a random point"
    free = [VELOCITY_NAMES[j] for j in range(6) if j not in pivots]
    return rank, basis, ("free-variable basis in " + ", ".join(free)
                         + f" (pivots {', '.join(VELOCITY_NAMES[j] for j in pivots)}), "
                         "valid where its denominators do not vanish, checked at a further "
                         "random point")


def _is_zero(expr: sp.Expr, points: list[tuple[dict, np.ndarray]]) -> bool:
    """``expr == 0`` identically: by cancellation within budget, else at the random points."""
    if expr == 0:
        return True
    if (INTERACTION_TIDY.allows(sp.count_ops(expr))
            and sp.expand(sp.numer(sp.together(expr))) == 0):
        return True
    if not points:
        return False
    for values, _ in points:
        value = complex(expr.subs(values).evalf())
        if abs(value) > ZERO_RTOL * max(1.0, max(abs(v) for v in values.values())):
            return False
    return True


def _references(problem: SymbolicProblem, J: sp.Matrix, points: list) -> list[Reference]:
    refs = []
    rng = np.random.default_rng(7)
    if problem.stated_J is not None:
        refs.append(compare_expression("J", problem.stated_J, J, rng=rng,
                                       what="the interaction matrix"))
    rows = problem.stated_null_motions
    if rows is not None:
        residuals = [(J * rows[k, :].T).applyfunc(readable) for k in range(rows.rows)]
        zero = [all(_is_zero(e, points) for e in r) for r in residuals]
        parts = [f"motion {k + 1} is {'in' if z else 'not in'} the null space "
                 f"($J x_{{{k + 1}}} = {latex(r.T)}$)" for k, (z, r) in
                 enumerate(zip(zero, residuals, strict=True))]
        refs.append(Reference("null_motions", all(zero), "computed: each stated motion times "
                              "the interaction matrix; " + "; ".join(parts) + ".", rows,
                              sp.Matrix([list(r) for r in residuals])))
    return refs


def _steps(problem: SymbolicProblem, J: sp.Matrix, rank: int | None, method: str,
           basis: tuple[sp.Matrix, ...] | None, note: str) -> list[Step]:
    steps = [point_feature_step(problem), chain_rule_step(problem),
             Step("Interaction matrix", "Symbolic: every u_i, v_i, Z_i and the focal length "
                  "kept (no [evaluate], so no numbers).", ("J = " + textbook_latex(J),))]
    text = (f"Generic rank {rank} ({method}); generic nullity {6 - rank}. Null-space basis: "
            f"{note}." if rank is not None else f"Generic rank not determined: {method}.")
    equations = tuple(rf"n_{{{k + 1}}} = " + ordered_matrix_latex(b.T)
                      for k, b in enumerate(basis or ()))
    steps.append(Step("Rank and null space", text, equations))
    return steps


def solve_symbolic(problem: SymbolicProblem, context: SolveContext) -> ProblemResult:
    """Derive J symbolically, its generic rank and null space, and compare the references."""
    rng = np.random.default_rng(SEED)
    J = problem.feature.interaction_matrix()
    points = _points(problem, J, RANK_DRAWS + 1, rng)
    rank: int | None = None
    basis, note = None, "not attempted"
    method = (f"numeric rank at {RANK_DRAWS} seeded random admissible points, the largest "
              "taken")
    if len(points) < 2:
        method = f"J is not real and finite at {MAX_TRIES * (RANK_DRAWS + 1)} random points"
    else:
        draws = points[:RANK_DRAWS] if len(points) > RANK_DRAWS else points[:-1]
        best = max(draws, key=lambda p: numeric_rank(p[1]))
        rank, basis, note = _null_basis(J, best[1], points[-1])
        if len(points) <= RANK_DRAWS:
            method = f"numeric rank at {len(draws)} seeded random admissible points"
    references = _references(problem, J, points)
    results: dict[str, Any] = {
        "feature": sp.Matrix(problem.feature.expressions), "J": J, "rank_generic": rank,
        "rank_generic_method": method,
        "nullity_generic": None if rank is None else 6 - rank,
        "null_basis_symbolic": list(basis) if basis is not None else None,
        "null_basis_note": note, "velocity_order": list(VELOCITY_NAMES), "evaluated": False}
    findings = [f"J is {J.rows}x6, symbolic (no [evaluate]); generic rank {rank} ({method})."]
    findings += [f"reference {r.name}: {'agrees' if r.agrees else 'disagrees'} — {r.detail}"
                 for r in references]
    spec = problem.spec
    return ProblemResult(id=context.problem_id, kind=NAME, title=spec.title, spec=spec.source,
                         results=results, findings=findings, references=references,
                         steps=_steps(problem, J, rank, method, basis, note), figures=[],
                         statement=spec.statement,
                         summary=f"symbolic J ({J.rows}x6), generic rank {rank}")


__all__ = ["RANK_DRAWS", "SEED", "solve_symbolic"]
