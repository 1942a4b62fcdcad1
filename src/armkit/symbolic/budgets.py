"""Named budgets: every bound on symbolic effort, in one table.

SymPy's ``simplify``, ``factor``, ``trigsimp`` and ``solve`` can run for minutes on
expressions that print on one screen, so armkit tries them only below a size. A size is
SymPy's operation count (:func:`sympy.count_ops`; ``sin(q1) + l1*cos(q2)`` has 4). Each
use has its own named budget here, saying what it bounds and why it has that size, so a
limit is changed in one place and read in one place. The algorithms that take these
budgets are in :mod:`armkit.symbolic.tidy` (simplification) and
:mod:`armkit.symbolic.solve` (equations); ``docs/performance.md`` shows what the limits
cost and save.

A budget only ever decides *whether* an exact step is attempted, never what its result
is: a value over budget is kept in a longer but equal form (or checked numerically, as
said where that happens).

Examples
--------
>>> PLANAR_BODIES_TIDY.strategy, PLANAR_BODIES_TIDY.max_ops
('trigsimp', 250)
>>> PLANAR_BODIES_TIDY.allows(250), PLANAR_BODIES_TIDY.allows(251)
(True, False)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import sympy as sp

from armkit.symbolic.printed import remembered_text

_OPERATIONS: dict = {}
_OPERATIONS_MAX = 4096


def operation_count(value: Any) -> int:
    """Return :func:`sympy.count_ops` of an expression, or the sum over a matrix's entries.

    Remembered per (immutable) value, so a large result measured against several budgets
    (export, report, printing) is counted once.
    """
    try:
        key = (type(value), value)
        found = _OPERATIONS.get(key)
    except TypeError:  # a mutable matrix: not hashable
        key, found = None, None
    if found is not None:
        return found
    if isinstance(value, sp.MatrixBase):
        count = remembered_text("count_ops", value, lambda: int(sum(_count(e) for e in value)))
    else:
        count = _count(value)
    if key is not None:
        if len(_OPERATIONS) >= _OPERATIONS_MAX:
            _OPERATIONS.clear()
        _OPERATIONS[key] = count
    return count

def _count(expr: Any) -> int:
    """``sympy.count_ops`` of one expression, kept on disk when it is large."""
    return remembered_text("count_ops", expr, lambda: int(sp.count_ops(expr)))


TidyStrategy = Literal["trigsimp", "joint-sums", "product-to-sum", "factor", "expand",
                       "spatial-chain"]
"""The simplification algorithms of :func:`armkit.symbolic.tidy.tidy`.

``"trigsimp"``
    Collect by ``sin``/``cos`` atoms and factor the coefficients; small inputs also go
    through ``trigsimp``. Used for the generic dynamics route.
``"joint-sums"``
    Collect after writing even powers of ``cos`` by ``sin``, factor small candidates and
    prefer sines and cosines of joint *sums* (``s12``) over differences (``cos(q1 - q3)``).
    Used for constrained dynamics, whose numerators come from determinants.
``"product-to-sum"``
    No ``trigsimp``: both directions of :math:`\\sin^2 + \\cos^2 = 1` and, for small
    inputs, products of sines and cosines turned into sums (``s1 c12 - s12 c1 = -s2``).
    Used for the Cartesian inertia, whose entries are adjugate products.
``"factor"``
    ``factor(together(e))``: one fraction, factored. Used for interaction-matrix entries
    and residuals, which are rational in the image coordinates and depths.
``"expand"``
    ``expand(e)``: a sum of simple terms. Used for the chain-rule entries of composed
    image features.
``"spatial-chain"``
    Expand, write even powers of ``cos`` by ``sin`` and, separately, of ``sin`` by
    ``cos`` (identically-zero entries become 0, :math:`s^2 + c^2` folds), keep the
    shorter, collect by trigonometric monomials and take the rational content out
    (``l2**2*m2*cos(q2)**2/4``, not a sum of quarter terms). Used for DH chains with
    symbolic parameters.
"""


@dataclass(frozen=True)
class Budget:
    """A named limit on the size of what an exact symbolic step is given.

    Attributes
    ----------
    name : str
        A short name for messages and documentation.
    max_ops : int
        Largest operation count (:func:`sympy.count_ops`) the step is attempted on.
    doc : str
        What it bounds and why it has that size.
    """

    name: str
    max_ops: int
    doc: str

    def allows(self, ops: int) -> bool:
        """Whether an operation count is within the budget (``ops <= max_ops``)."""
        return ops <= self.max_ops


@dataclass(frozen=True)
class TidyBudget(Budget):
    """A budget that also names the simplification algorithm it is for.

    Attributes
    ----------
    strategy : TidyStrategy
        The algorithm :func:`armkit.symbolic.tidy.tidy` runs within ``max_ops``.
    """

    strategy: TidyStrategy


@dataclass(frozen=True)
class SolveBudget(Budget):
    """The limits of one use of :func:`armkit.symbolic.solve.bounded_solve`.

    Attributes
    ----------
    max_unknowns : int or None
        Most unknowns handed to ``sympy.solve`` (``None``: no limit).
    timeout : float
        Seconds [s] after which the solver process is stopped.
    """

    max_unknowns: int | None
    timeout: float


@dataclass(frozen=True)
class ShapeBudget:
    """Limits on the shape of a parsed expression *after* SymPy's automatic rewriting.

    Applied by :func:`armkit.symbolic.parser.check_shape` to every expression a user
    writes (through ``check`` as well as ``solve``): the parser's own limits (length,
    nesting of parentheses, exponents as written) see the text, these see what armkit will
    differentiate, expand and simplify.

    Attributes
    ----------
    max_function_nesting : int
        Deepest nesting of functions of a variable (``sin(cos(q1))`` is 2).
    max_function_degree : int
        Largest polynomial degree in function terms (``cos(q1)^2*sin(q2)`` is 3).
    max_distinct_functions : int
        Most different function terms in one expression (``sin(q1)``, ``sin(2*q1)``...).
    max_exponent : int
        Largest integer exponent of a variable base after folding (``(x^64)^64``).
    """

    max_function_nesting: int
    max_function_degree: int
    max_distinct_functions: int
    max_exponent: int


EXPRESSION_SHAPE = ShapeBudget(max_function_nesting=8, max_function_degree=12,
                               max_distinct_functions=48, max_exponent=64)
"""The shape budget of user expressions. A kinematic or inertial expression of a real
robot is a sum of products of a few sines and cosines of joint sums (degree <= 4, nesting
<= 2); these limits are three times beyond that and far below what hangs (a degree of 40,
nesting of 58, 329 different sines: minutes to hours in the derivation)."""


# -- simplification strategies (armkit.symbolic.tidy.tidy) --------------------------------
PLANAR_BODIES_TIDY = TidyBudget(
    "planar-bodies tidy", 250,
    "Entries of M, C_k, S, c and g of planar rigid bodies ([[robot.bodies]]): `trigsimp` "
    "is tried only on an expanded entry of at most this size, as it is the slow step and "
    "its time grows steeply with the size; larger entries keep the collected form.",
    strategy="trigsimp")
CONSTRAINED_TIDY = TidyBudget(
    "constrained tidy", 600,
    "Entries of A, D, det [A; D], its adjugate and the reduced-dynamics numerators: an "
    "expanded entry above this size is only expanded with sin**2 written for cos**2 (no "
    "collecting, no factoring), and an unexpanded input above four times this size is "
    "kept as it is (expanding the product of two such determinants could explode).",
    strategy="joint-sums")
CARTESIAN_TIDY = TidyBudget(
    "Cartesian tidy", 1500,
    "Entries of J, det J, adj J, adj(J)^T M adj(J) and G = J adj(M) J^T: an input above "
    "this size is kept as it is (expanding it could explode), and one whose expansion "
    "exceeds it is only expanded: collecting and the pythagoras rewrites grow with the "
    "number of terms and are the cost of this strategy.",
    strategy="product-to-sum")

SPATIAL_CHAIN_TIDY = TidyBudget(
    "spatial-chain tidy", 2500,
    "Entries of M, C_k, S, c and g of DH chains with symbolic parameters: an entry whose "
    "expansion exceeds this size is left expanded (collecting and the two pythagoras "
    "rewrites grow with the number of terms), and an unexpanded input above four times "
    "this size is kept as it is.",
    strategy="spatial-chain")
CARTESIAN_SYMBOLIC_INVERSION = Budget(
    "Cartesian symbolic inversion", 600,
    "A spatial arm's M_p = (J M^-1 J^T)^-1 is inverted symbolically only with at most 3 "
    "joints and a task Jacobian of at most this size; beyond, M(q) + B_m is summed in "
    "numbers at the evaluation point and M_p follows by a linear solve (the Puma 560's "
    "symbolic M alone has tens of thousands of operations, its adjugate takes minutes).")

# -- steps inside the strategies ------------------------------------------------------------
CONSTRAINED_FACTOR = Budget(
    "constrained factor", 50,
    "A joint-sums candidate of at most this size is also tried factored (`sympy.factor`): "
    "small entries such as det [A; D] = -l1 l2 s2 print best as products, while factoring "
    "large sums of trigonometric terms rarely shortens them and costs the most.")
CONSTRAINED_TRIG_EXPAND = Budget(
    "constrained expand_trig", 60,
    "The shortest joint-sums candidate of at most this size is also rewritten with "
    "`expand_trig` (sines of sums into products), which can reveal a common factor; "
    "`expand_trig` multiplies the size of anything larger.")
CONSTRAINED_TRIG_EXPAND_FACTOR = Budget(
    "constrained expand_trig factor", 120,
    "That `expand_trig` form is factored only when it has at most this many operations "
    "(twice the input bound above: the rewrite may double a small entry).")
CONSTRAINED_CANCEL = Budget(
    "constrained cancel", 200,
    "Per entry: common factors of the F^T M F numerators and det^2 are cancelled (a "
    "polynomial gcd over every entry) only when the numerators average at most this "
    "size; four times the factoring budget of one candidate.")
CARTESIAN_PRODUCT_TO_SUM = Budget(
    "Cartesian product-to-sum", 200,
    "An expanded Cartesian entry of at most this size that multiplies sines and cosines "
    "of different angles is also tried in product-to-sum form (`fu.TR8`, then `fu.TR11` "
    "back). TR8 multiplies out products of sums; bounding it (with the input bound of "
    "the strategy) made the spatial 3R about ten times faster.")
CARTESIAN_COLLECT_FACTOR = Budget(
    "Cartesian coefficient factor", 40,
    "A coefficient of one sin/cos monomial of at most this size is factored when that "
    "shortens it; larger ones only have their numeric content taken out (`factor_terms`).")
CARTESIAN_FACTOR_RESULT = Budget(
    "Cartesian result factor", 30,
    "A collected Cartesian result with sines or cosines of at most this size is also "
    "tried factored as a whole (`c1/(d2 + q2)`-like forms).")
CARTESIAN_FACTOR_TRIG_FREE = Budget(
    "Cartesian trig-free factor", 60,
    "A collected Cartesian result without sines or cosines (a polynomial in lengths, "
    "masses and prismatic joints) of at most this size is tried factored: polynomial "
    "factoring is cheap at this size, trigonometric factoring is not (see the 30 above).")
CARTESIAN_RATIO_FACTOR = Budget(
    "Cartesian ratio factor", 80,
    "An entry of J^-1 (adj J entry over det J) of at most this size is factored so that "
    "common factors and signs cancel (`c1/(d2 + q2)`); larger ratios are kept as they are.")
SINGULAR_FACTOR_TIDY = Budget(
    "singular factor tidy", 200,
    "A factor of det J of at most this size is tidied before it is named and solved "
    "(`2 c2 c3 - 2 s2 s3` becomes `2 c23`); the Cartesian tidy budget is far larger "
    "because it serves whole matrix entries.")
ISOTROPY_AT_POINT = Budget(
    "isotropy at the point", 1200,
    "The isotropy equations with the evaluation configuration substituted are tidied and "
    "factored (conditions on the parameters alone) when together at most this size: four "
    "times the isotropy solve budget, as the substitution removes the joint variables.")

# -- equations (armkit.symbolic.solve.bounded_solve) ------------------------------------------
ISOTROPY_SOLVE = SolveBudget(
    "isotropy solve", 300,
    "The isotropy equations of M_p (off-diagonal entries and differences of diagonal "
    "entries) are handed to `sympy.solve` when together at most this size, in at most "
    "2 joint variables, for at most 8 s; equations up to this size are tidied first. "
    "`sympy.solve` on trigonometric systems in more unknowns or larger rarely finishes.",
    max_unknowns=2, timeout=8.0)
SINGULAR_MINORS_SOLVE = SolveBudget(
    "singular minors solve", 300,
    "The m x m minors of a redundant task Jacobian, solved together for where they all "
    "vanish: same limits as the isotropy equations (both are small systems in 2 joints).",
    max_unknowns=2, timeout=8.0)
SINGULAR_FACTOR_SOLVE = SolveBudget(
    "singular factor solve", 80,
    "One factor of det J (square task Jacobian), solved for its joint variables; a factor "
    "still larger than this after tidying is left unsolved (and said so).",
    max_unknowns=2, timeout=8.0)
CONSTRAINED_SINGULAR_SOLVE = SolveBudget(
    "constrained singular solve", 80,
    "Factors of det [A; D] and the minors of A (where a constrained model loses rank), "
    "solved for the joint variables within 5 s; whatever is larger or slower is surveyed "
    "numerically on h(q) = 0 instead, so a small budget costs nothing but the closed form.",
    max_unknowns=None, timeout=5.0)
REGION_CONDITION_SOLVE = SolveBudget(
    "region condition solve", 80,
    "A condition left on the parameters alone (`l2 - l1 - k = 0`), solved for one "
    "parameter to sample the region given by inequalities; as the singular solves above.",
    max_unknowns=None, timeout=5.0)

# -- printing and checks ----------------------------------------------------------------------
LATEX_EXPORT = Budget(
    "LaTeX export", 6000,
    "A symbolic result of at most this size is exported with its textbook LaTeX in "
    "results.json; larger ones get a placeholder (the sympy form is always exported): "
    "pages of LaTeX help no reader and slow the report down.")
SYMBOLIC_SKEW_CHECK = Budget(
    "symbolic skew check", 4000,
    "M_dot - 2S is checked skew-symmetric by expanding N + N^T when it has at most this "
    "many operations, else numerically at 20 seeded random states.")
COEFFICIENT_GROUPING = Budget(
    "coefficient grouping", 20000,
    "Models whose M and g have at most this many operations are grouped into dynamic "
    "coefficients and a regressor; the grouping expands every entry, so its cost grows "
    "with the size, and a larger grouping would be too long to read.")

# -- used by the kinds and by vision ----------------------------------------------------------
DYNAMICS_STEP_PRINT = Budget(
    "dynamics step print", 400,
    "A matrix of the dynamics kind is printed in full in a derivation step when each of "
    "its entries has at most this many operations (larger ones are named, not printed).")
CONSTRAINED_STEP_PRINT = Budget(
    "constrained step print", 500,
    "A value of the constrained-dynamics kind is printed in full in a step when all its "
    "entries together have at most this many operations.")
CARTESIAN_REFERENCE_SIMPLIFY = Budget(
    "Cartesian reference simplify", 400,
    "A difference between a computed and a stated Cartesian-inertia expression that is "
    "not zero after expansion and pythagoras is given to `sympy.simplify` when at most "
    "this size; larger ones are compared at random points.")
TRACKING_SYMBOLIC_CHECK = Budget(
    "tracking symbolic check", 3000,
    "Identities of the tracking comparison (M and S of the model) are checked "
    "symbolically when M and S together have at most this many operations, else at "
    "random states.")
INTERACTION_TIDY = TidyBudget(
    "interaction-matrix tidy", 300,
    "An interaction-matrix entry or residual of at most this size is combined and "
    "factored (`factor(together(e))`) for display, and tested zero by cancellation; "
    "larger ones are kept and tested at random points.",
    strategy="factor")
INTERACTION_SYMBOLIC_NULL = Budget(
    "interaction-matrix symbolic null space", 2000,
    "Without an evaluation point, the free-variable null-space basis of J is solved "
    "symbolically (LU on the pivot block, then cancel and factor) only when J has at most "
    "this many operations; else only the generic rank is given.")
REDUNDANCY_SYMBOLIC = Budget(
    "redundancy symbolic", 300,
    "Exact redundancy-resolution forms (minimum norm, damped, weighted, two-task "
    "priority) are derived only for Jacobians (and weights) whose entries together have "
    "at most this many operations, and each result entry is cancelled into one fraction; "
    "the Gram inverse multiplies the size by about the row count cubed.")
FEATURE_EXPAND = TidyBudget(
    "feature expand", 400,
    "A chain-rule entry of a composed image feature of at most this size is expanded "
    "into simple terms; a larger one is kept as the chain rule gave it.",
    strategy="expand")

__all__ = [
    "Budget", "CARTESIAN_COLLECT_FACTOR", "CARTESIAN_FACTOR_RESULT",
    "CARTESIAN_FACTOR_TRIG_FREE", "CARTESIAN_PRODUCT_TO_SUM", "CARTESIAN_RATIO_FACTOR",
    "CARTESIAN_REFERENCE_SIMPLIFY", "CARTESIAN_SYMBOLIC_INVERSION", "CARTESIAN_TIDY",
    "COEFFICIENT_GROUPING",
    "CONSTRAINED_CANCEL", "CONSTRAINED_FACTOR", "CONSTRAINED_SINGULAR_SOLVE",
    "CONSTRAINED_STEP_PRINT", "CONSTRAINED_TIDY", "CONSTRAINED_TRIG_EXPAND",
    "CONSTRAINED_TRIG_EXPAND_FACTOR", "DYNAMICS_STEP_PRINT", "FEATURE_EXPAND",
    "INTERACTION_SYMBOLIC_NULL", "INTERACTION_TIDY", "ISOTROPY_AT_POINT", "ISOTROPY_SOLVE",
    "LATEX_EXPORT",
    "PLANAR_BODIES_TIDY", "REDUNDANCY_SYMBOLIC", "REGION_CONDITION_SOLVE", "SINGULAR_FACTOR_SOLVE",
    "SINGULAR_FACTOR_TIDY", "SINGULAR_MINORS_SOLVE", "SPATIAL_CHAIN_TIDY", "SYMBOLIC_SKEW_CHECK",
    "SolveBudget",
    "TRACKING_SYMBOLIC_CHECK", "TidyBudget", "TidyStrategy"
]
