"""The derivation of a constrained-dynamics study as a solution sheet shows it.

The study is a :class:`~armkit.analysis.constrained.study.Study`; the derivation is made
of :class:`~armkit.results.Step` records with textbook LaTeX.
"""

from __future__ import annotations

import re

import sympy as sp

from armkit.analysis.constrained.constraints import vector_symbols
from armkit.analysis.constrained.reduced import ReducedDynamics
from armkit.analysis.constrained.singular import Reachability
from armkit.analysis.constrained.study import Study
from armkit.results import Step
from armkit.symbolic.budgets import CONSTRAINED_STEP_PRINT
from armkit.symbolic.latex import latex
from armkit.symbolic.types import IM

GENERIC_C = re.compile(r"^c(\d+)$")


def lx(value: sp.Basic | sp.MatrixBase) -> str:
    r"""Return textbook LaTeX with ``dv`` as v-dot and ``lambda_i`` as λ_i.

    The generic velocity terms ``c_i`` print as :math:`c_i(q, \dot q)` (``c_2`` alone
    would read as cos q2).
    """
    names = {}
    for s in getattr(value, "free_symbols", set()):
        match = GENERIC_C.match(s.name)
        if match:
            names[s] = rf"c_{{{match.group(1)}}}(q,\dot q)"
        elif s.name.startswith("dv"):
            names[s] = r"\dot{v}" + (f"_{{{s.name[2:]}}}" if s.name[2:] else "")
        elif s.name.startswith("lambda"):
            names[s] = rf"\lambda_{{{s.name[6:]}}}"
    return latex(value, symbol_names=names)


def printable(value: sp.Basic | sp.MatrixBase) -> bool:
    """Whether a value is small enough to print."""
    entries = value if isinstance(value, sp.MatrixBase) else [value]
    return CONSTRAINED_STEP_PRINT.allows(sum(sp.count_ops(e) for e in entries))


def scaled(det: sp.Expr, matrix: sp.MatrixBase) -> str:
    r"""``\frac{1}{det} (matrix)`` (or just the matrix when det = 1)."""
    if det == 1:
        return lx(matrix)
    if det == -1:
        return "-" + lx(matrix)
    return rf"\frac{{1}}{{{lx(det)}}} {lx(matrix)}"


def reach_text(reach: Reachability, regioned: bool) -> str:
    """One sentence on whether a singular family lies on h(q) = 0."""
    parts = [f"${lx(sp.Eq(s, v))}$" for s, v in reach.family.values.items()]
    head = ", ".join(parts)
    cond = (" (there $h(q) = 0$ requires " + ", ".join(f"${lx(c)} = 0$" for c in reach.conditions)
            + ")") if reach.conditions else ""
    if reach.at_params is True:
        row = ", ".join(f"{x:.4g}" for x in reach.witness_q or ())
        at = (" is **on** $h(q) = 0$ at the given parameter values, e.g. "
              f"$q = ({row})$")
    elif reach.at_params is False:
        at = " is not on $h(q) = 0$ at the given parameter values"
    else:
        at = ""
    region = ""
    if regioned and reach.in_region is not None:
        if reach.in_region:
            w = ", ".join(f"${lx(sp.Symbol(str(k)))} = {v:.3g}$"
                          for k, v in reach.region_witness.items())
            region = f"; inside the parameter region it is reachable (e.g. {w})"
        else:
            region = "; it is not reachable anywhere in the parameter region"
    return head + cond + at + region + "."


def det_summary(study: Study) -> str:
    """One sentence: where det [A; D] vanishes and whether that is on h(q) = 0."""
    det = r"$\det \begin{pmatrix}A \\ D\end{pmatrix} = " + lx(study.completion.det) + "$"
    unsolved = "; ".join(f"${lx(f)} = 0$" for f in study.det_unsolved)
    if not study.det_families:
        return (f"{det}; its zeros ({unsolved}) were not solved symbolically "
                "(see the numeric survey)" if unsolved else f"{det} never vanishes")
    zeros = "; ".join(f.tex() for f in study.det_families)
    if unsolved:
        zeros += f"; and where {unsolved} (not solved symbolically)"
    on = [r for r in study.det_reach if r.at_params]
    if on:
        where = "; ".join(f"{r.family.tex()} ({len(r.witnesses)} configuration"
                          f"{'s' if len(r.witnesses) != 1 else ''} found)" for r in on)
        tail = f"on $h(q) = 0$ at the spec's values: {where}"
    elif any(r.at_params is False for r in study.det_reach):
        tail = "none of them is on $h(q) = 0$ at the spec's values"
    else:
        tail = "not checked on $h(q) = 0$ (parameters without values)"
    return f"{det} vanishes where {zeros}; {tail}"


def _reduced_steps(red: ReducedDynamics, label: str, full: bool = True) -> list[Step]:
    comp = red.completion
    det = comp.det
    steps = []
    eqs = []
    if red.inertia == "generic":
        eqs.append(f"M(q) = {lx(red.M)}")
        if printable(red.MF_numerator):
            eqs.append(f"M F = {scaled(det, red.MF_numerator)}")
    num, den = red.reduced_inertia_fraction
    if printable(num):
        eqs.append(f"F^T M F = {scaled(den, num)}")
    steps.append(Step(f"Reduced inertia ({label})", "With the inertia "
                      + ("kept as the generic symmetric $m_{ij}$" if red.inertia == "generic"
                         else "of the robot model") + ":", tuple(eqs)))
    dyn = [r"F^T M F\,\dot v + F^T\left(M\dot F v + c(q, F v)\right) + F^T g = F^T u,"
           r"\qquad \dot q = F v"]
    if not full:
        if printable(red.gravity_terms):
            dyn.append(f"F^T g = {lx(red.gravity_terms)}")
        steps.append(Step(f"Reduced dynamics ({label})", "The same form as above with the "
                          "model's M, c, g (the velocity terms are evaluated numerically):",
                          tuple(dyn)))
        return steps
    if printable(comp.F_dot_numerator):
        dyn.append(rf"\dot F = {scaled(det ** 3, comp.F_dot_numerator)}")
    if printable(red.velocity_inertial_numerator):
        dyn.append(rf"F^T M \dot F v = {scaled(det ** 4, red.velocity_inertial_numerator)}")
    if printable(red.velocity_c_numerator):
        dyn.append(rf"F^T c(q, F v) = "
                   f"{scaled(det ** red.velocity_c_power, red.velocity_c_numerator)}")
    if printable(red.gravity_terms):
        dyn.append(f"F^T g = {lx(red.gravity_terms)}")
    generic_c = ("; $c$ and $g$ stand for the generic velocity and gravity terms "
                 r"$c_i(q,\dot q)$, $g_i(q)$" if red.inertia == "generic" else "")
    steps.append(Step(f"Reduced dynamics ({label})", "Premultiplying "
                      r"$M\ddot q + c + g = u + A^T\lambda$ by $F^T$ (since $F^T A^T = 0$) "
                      r"with $\ddot q = F\dot v + \dot F v$" + generic_c + ":", tuple(dyn)))
    lam = sp.Matrix(vector_symbols("lambda", comp.constraints.m))
    force = [rf"{lx(lam)} = E^T\left(M(F\dot v + \dot F v) + c + g - u\right) = "
             r"E^T\left(I - M F (F^T M F)^{-1} F^T\right)\left(M\dot F v + c + g - u\right)"]
    if printable(red.constraint_force_numerator):
        force.append(f"{lx(lam)} = {scaled(det ** 4, red.constraint_force_numerator)}")
    steps.append(Step(f"Constraint force ({label})", "Premultiplying by $E^T$ "
                      r"($E^T A^T = I$); $A^T\lambda$ is the generalized force the "
                      r"constraint exerts on the robot, and $\dot v$ is the one of the reduced "
                      "dynamics:", tuple(force)))
    return steps


def _rank_step(study: Study, regioned: bool) -> Step:
    m = study.constraints.m
    minors = ", ".join(f"${lx(d)}$" for d in study.minors)
    if study.rank_families is None:
        text = (f"The {m}x{m} minors of A are {minors}; SymPy could not solve for where "
                "they all vanish, so the rank was surveyed numerically on h(q) = 0.")
    elif not study.rank_families:
        text = f"A has full rank {m} everywhere (minors {minors})."
    else:
        text = (f"A has rank {m} except where all its {m}x{m} minors ({minors}) vanish: "
                + " ".join(reach_text(r, regioned) for r in study.rank_reach))
    if study.survey is not None:
        text += (f" Over {study.survey.samples} configurations sampled on h(q) = 0, the "
                 f"smallest σ_min(A)/σ_max(A) is {study.survey.min_rank_measure:.3g}.")
    return Step("Rank of A", text)


def _completion_step(study: Study, regioned: bool) -> Step:
    comp = study.completion
    meaning = "; ".join(study.meanings)
    det_text = (f"D(q) {'is given' if study.d_given else 'is chosen by armkit'}: its rows "
                f"are {meaning} ({study.d_reason}).")
    if study.det_families:
        det_text += " det [A; D] vanishes at: " + " ".join(reach_text(r, regioned)
                                                           for r in study.det_reach)
    if study.det_unsolved:
        det_text += (" SymPy could not solve " + ", ".join(f"${lx(f)} = 0$"
                                                         for f in study.det_unsolved)
                     + " within its time bound; the numeric survey covers it.")
    if study.survey is not None:
        det_text += (f" Smallest |det [A; D]| / row norms on the {study.survey.samples} "
                     f"samples: {study.survey.min_det_measure:.3g}.")
    return Step("Completion D(q)", det_text,
                (f"D(q) = {lx(comp.D)}", rf"\begin{{pmatrix}} A \\ D \end{{pmatrix}} = "
                 f"{lx(comp.square)}", rf"\det\begin{{pmatrix}} A \\ D \end{{pmatrix}} = "
                 f"{lx(comp.det)}"))


def _inverse_step(study: Study) -> Step:
    comp = study.completion
    n, m = study.constraints.n, study.constraints.m
    inv = [rf"\begin{{pmatrix}} A \\ D \end{{pmatrix}}^{{-1}} = {scaled(comp.det, comp.adjugate)}"
           ] if printable(comp.adjugate) else []
    inv += [f"E(q) = {scaled(comp.det, comp.E_adjugate)}",
            f"F(q) = {scaled(comp.det, comp.F_adjugate)}"]
    return Step("Inverse blocks E and F", f"The first M = {m} columns of the inverse "
                f"form E, the last N - M = {n - m} form F (A E = I, A F = 0, D E = 0, "
                "D F = I):", tuple(inv))


def _pseudo_velocity_step(study: Study) -> Step:
    comp, red = study.completion, study.primary
    meaning = "; ".join(study.meanings)
    return Step("Pseudo-velocity", f"v = D(q) q̇ is {meaning}; on the constraint "
                "A q̇ = 0, so q̇ = F(q) v.",
                (f"{lx(sp.Matrix(red.v))} = D(q)\\dot q = {lx(red.pseudo_velocity)}",
                 rf"\dot q = F(q)\, {lx(sp.Matrix(red.v))} = "
                 f"{lx(sp.Matrix(comp.F) * sp.Matrix(red.v))}"))


def _nullspace_step(N: IM) -> Step:
    return Step("A completion without singularities on the manifold",
                "A pseudo-velocity that is the rate of a coordinate (as D above) must "
                "vanish somewhere on a closed constraint curve. The cofactor row N of "
                "A (A Nᵀ = 0) gives det [A; N] = |N|², nonzero wherever A has full "
                "rank, at the price of a v with no direct physical reading:",
                (f"N(q) = {lx(N)}",))


def steps(study: Study) -> list[Step]:
    """Return the derivation steps of a study."""
    cons = study.constraints
    regioned = any(r.in_region is not None for r in study.rank_reach + study.det_reach)
    out = [Step("Constraints", f"N = {cons.n} joints and M = {cons.m} scalar constraints "
                "h(q) = 0, with Jacobian A(q) = ∂h/∂q:",
                (f"h(q) = {lx(cons.h)} = 0", f"A(q) = {lx(cons.A)}")),
           _rank_step(study, regioned), _completion_step(study, regioned),
           _inverse_step(study), _pseudo_velocity_step(study)]
    for r in (study.generic, study.model):
        if r is not None:
            out.extend(_reduced_steps(r, "generic inertia" if r.inertia == "generic"
                                      else "robot model", full=r is study.primary))
    if study.nullspace_D is not None:
        out.append(_nullspace_step(study.nullspace_D))
    return out
