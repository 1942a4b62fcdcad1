"""Comparisons of what ``[reference]`` states with what the kind computed.

The stated answers are read by :func:`armkit.kinds.interaction_matrix.inputs.read`; here
each is compared with :mod:`armkit.kinds.compare` (stated null motions are checked against
J like the candidates are).
"""

from __future__ import annotations

import re

import numpy as np
import sympy as sp

from armkit.kinds.compare import compare_claim, compare_expression, compare_numeric
from armkit.kinds.interaction_matrix.analysis import Analysis, check_motion
from armkit.kinds.interaction_matrix.inputs import InteractionProblem
from armkit.results import Reference
from armkit.symbolic.latex import latex

REFERENCE_SEED = 7
"""Seed of the random points at which stated expressions are compared."""


def _null_motions(problem: InteractionProblem, analysis: Analysis, rows: sp.Matrix,
                  rng: np.random.Generator) -> Reference:
    """Check each stated null motion (a row of ``rows``) against J.

    The computed value is :math:`(J x_k)^T` for each stated motion :math:`x_k`, one row
    per motion: zero rows are motions in the null space.
    """
    parts, ok, residuals = [], True, []
    for k in range(rows.rows):
        c = check_motion(f"motion {k + 1}", rows[k, :].T, problem, analysis.J,
                         analysis.J_value, rng)
        residuals.append(list(c.symbolic_residual))
        ok &= c.in_null_space_symbolic
        x = f"x_{{{k + 1}}}"
        if c.in_null_space_symbolic:
            parts.append(f"motion {k + 1} is in the null space (${J_NAME} {x} = 0$ identically)")
        else:
            parts.append(f"motion {k + 1} is not: ${J_NAME} {x} = "
                         f"{latex(sp.Matrix(c.symbolic_residual))}$, "
                         f"$\\lVert {J_NAME} {x} \\rVert = {c.residual:.4g}$ at the evaluation "
                         f"point (relative {c.relative_residual:.3g})"
                         + (f"; {_math_names(c.fix)}" if c.fix else ""))
    detail = ("computed: each stated motion times the interaction matrix, one row per motion; "
              + "; ".join(parts) + ".")
    return Reference("null_motions", ok, detail, rows, sp.Matrix(residuals))


J_NAME = "J"
"""The interaction matrix's name in reference details."""


def _math_names(text: str) -> str:
    r"""Typeset the velocity names (``V_y`` -> ``$V_y$``, ``Omega_x`` -> ``$\Omega_x$``)."""
    return re.sub(r"\b(V|Omega)_([xyz])\b", r"$\\\1_\2$", text).replace(r"$\V_", "$V_")


def compare_references(problem: InteractionProblem, analysis: Analysis) -> list[Reference]:
    """Return one comparison per answer stated in ``[reference]``, in the keys' order."""
    stated = problem.stated
    rng = np.random.default_rng(REFERENCE_SEED)
    refs: list[Reference] = []
    if stated.J is not None:
        refs.append(compare_expression("J", stated.J, analysis.J, rng=rng,
                                       what="the interaction matrix"))
    if stated.J_value is not None:
        refs.append(compare_numeric("J_value", stated.J_value, analysis.J_value,
                                    what="J at the evaluation point"))
    if stated.null_motions is not None:
        refs.append(_null_motions(problem, analysis, stated.null_motions, rng))
    why = f"at the evaluation point (generic rank {analysis.rank_generic})"
    if stated.rank is not None:
        refs.append(compare_claim("rank", stated.rank, analysis.null.rank, why=why))
    if stated.nullity is not None:
        refs.append(compare_claim("nullity", stated.nullity, analysis.null.nullity, why=why))
    if stated.nullity_at_least is not None:
        bound, nullity = stated.nullity_at_least, analysis.null.nullity
        refs.append(Reference("nullity_at_least", nullity >= bound,
                              f"stated nullity ≥ {bound}, computed {nullity}", bound, nullity))
    return refs


__all__ = ["REFERENCE_SEED", "compare_references"]
