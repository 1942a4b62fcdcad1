"""The derivation steps of the ``interaction-matrix`` kind, as the report shows them.

Point feature → feature and chain rule → J (symbolic and at the evaluation point) → rank
and null space → each candidate motion → the image vs 3-D barycenter. The IBVS step is
:func:`armkit.kinds.interaction_matrix.servo.servo_step`. Conventions: ``docs/vision.md``.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from armkit.kinds.interaction_matrix.analysis import Analysis, MotionCheck
from armkit.kinds.interaction_matrix.inputs import InteractionProblem
from armkit.kinds.interaction_matrix.printing import (
    barycenter_sum_latex,
    ordered_matrix_latex,
    row_latex,
    textbook_latex,
)
from armkit.kinds.interaction_matrix.symbolic_inputs import SymbolicProblem
from armkit.results import Step
from armkit.symbolic.latex import latex
from armkit.vision.features import point_interaction_matrix


def _numbers(values: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.4g}" for x in values) + ")"


def point_feature_step(problem: InteractionProblem | SymbolicProblem) -> Step:
    """Return the step stating the point interaction matrix ``J_{p_i}``."""
    ui, vi = sp.Symbol("u_i", real=True), sp.Symbol("v_i", real=True)
    Zi = sp.Symbol("Z_i", positive=True)
    J_point = point_interaction_matrix(ui, vi, Zi, problem.symbols.focal)
    return Step("Point feature",
                "A point P_i = (X_i, Y_i, Z_i) in the camera frame is seen at u_i = λ X_i/Z_i, "
                "v_i = λ Y_i/Z_i. With the camera velocity (V, Ω) in the camera frame its "
                "image moves with the interaction matrix (the seed's form):",
                (r"\dot{\mathbf f}_{p_i} = J_{p_i}\begin{pmatrix}V\\ \Omega\end{pmatrix},\quad "
                 "J_{p_i} = " + latex(J_point),))


def chain_rule_step(problem: InteractionProblem | SymbolicProblem) -> Step:
    """Return the step deriving J of the feature from the stacked point matrices."""
    sym, feature = problem.symbols, problem.feature
    chain = [rf"\mathbf f = {ordered_matrix_latex(sp.Matrix(feature.expressions))}",
             r"J_{\mathbf f} = \frac{\partial \mathbf f}{\partial \mathbf s}\, J_{\mathbf s},"
             r"\quad \mathbf s = (u_1, v_1, \dots, u_N, v_N),\ "
             r"J_{\mathbf s} = \begin{pmatrix} J_{p_1} \\ \vdots \\ J_{p_N}\end{pmatrix}",
             r"\frac{\partial \mathbf f}{\partial \mathbf s} = "
             + latex(feature.image_jacobian())]
    if feature.name == "barycenter":
        chain.append(rf"J_b = \frac{{1}}{{{sym.n}}}\sum_{{i=1}}^{{{sym.n}}} J_{{p_i}}"
                     r"(u_i, v_i, Z_i)")
    return Step("Feature and chain rule",
                f"The feature ({feature.name}, {feature.size} components) is a function "
                f"of the {sym.n} image points only, so its interaction matrix follows "
                "from the stacked point matrices by the chain rule.", tuple(chain))


def interaction_matrix_step(problem: InteractionProblem, analysis: Analysis) -> Step:
    """Return the step giving J symbolically and at the evaluation point."""
    equations = ["J = " + textbook_latex(analysis.J)]
    if problem.feature.name == "barycenter":
        equations.append(barycenter_sum_latex(problem.symbols.n, problem.symbols.focal))
    equations.append(r"J\big|_{\text{eval}} = " + latex(sp.Matrix(analysis.J_value).evalf(4)))
    return Step("Interaction matrix",
                "Symbolic (every u_i, v_i, Z_i and the focal length kept), then at the "
                f"evaluation point u = {_numbers(problem.u)}, v = {_numbers(problem.v)}, "
                f"Z = {_numbers(problem.Z)}, λ = {problem.focal_value:g}.", tuple(equations))


def null_space_step(analysis: Analysis) -> Step:
    """Return the step giving the rank, the nullity and the null-space bases."""
    null = analysis.null
    text = (f"Generic rank {analysis.rank_generic}; at the evaluation point rank {null.rank} "
            f"and nullity {null.nullity}. Null-space basis: {analysis.null_basis_note}.")
    equations = []
    if analysis.null_basis_symbolic:
        equations += [rf"n_{{{k + 1}}} = " + ordered_matrix_latex(b.T) for k, b in
                      enumerate(analysis.null_basis_symbolic)]
    equations += [rf"n_{{{k + 1}}}\big|_{{\text{{eval}}}} = " + row_latex(b)
                  for k, b in enumerate(null.basis)]
    if analysis.motions:
        text += " The basis motions: " + "; ".join(analysis.motions) + "."
    return Step("Rank and null space", text, tuple(equations))


def candidate_step(check: MotionCheck) -> Step:
    """Return the step checking one candidate motion against the null space."""
    verdict = ("in the null space" if check.in_null_space_symbolic else
               "NOT in the null space" + (f" ({check.fix})" if check.fix else ""))
    return Step(f"Candidate motion: {check.name}",
                f"A {check.description}; it is {verdict}. At the evaluation point "
                f"|J x| = {check.residual:.4g} (relative {check.relative_residual:.3g}).",
                (r"x = " + ordered_matrix_latex(check.motion.T),
                 r"J x = " + ordered_matrix_latex(check.symbolic_residual.T)))


def barycenter_step(comparison: dict) -> Step:
    """Return the step comparing J of the image barycenter with that of the 3-D one."""
    ev, eq = comparison["at_evaluation_point"], comparison["equal_depths"]
    return Step(
        "Image barycenter vs 3-D barycenter",
        "The barycenter P_b of the 3-D points is seen at the depth-weighted mean "
        "(Σ u_i Z_i / Σ Z_i, Σ v_i Z_i / Σ Z_i) at depth mean(Z_i). Its point interaction "
        f"matrix differs from J_b by |ΔJ| = {ev['difference_norm']:.4g} at the evaluation "
        f"point (columns {', '.join(ev['differing_columns']) or 'none'} differ). With all "
        f"depths equal the columns {', '.join(eq['agreeing_columns']) or 'none'} agree and "
        "the rest differ by the image (co)variances over λ (below, Z_i = Z); the two agree "
        "entirely only when every point projects to the same image point at one depth.",
        (r"J_b - J_{p}(P_b)\big|_{Z_i = Z} = "
         + ordered_matrix_latex(comparison["difference_equal_depths_symbolic"]),))


def derivation_steps(problem: InteractionProblem, analysis: Analysis) -> list[Step]:
    """Return every derivation step, in the order the report shows them."""
    steps = [point_feature_step(problem), chain_rule_step(problem),
             interaction_matrix_step(problem, analysis), null_space_step(analysis)]
    steps += [candidate_step(c) for c in analysis.candidates]
    if analysis.barycenter is not None:
        steps.append(barycenter_step(analysis.barycenter))
    return steps


__all__ = ["barycenter_step", "candidate_step", "chain_rule_step", "derivation_steps",
           "interaction_matrix_step", "null_space_step", "point_feature_step"]
