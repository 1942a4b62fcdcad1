"""The ``constrained-dynamics`` kind: reduced dynamics under holonomic constraints.

The robot moves under holonomic constraints h(q) = 0 (docs/constrained-dynamics.md).
:func:`solve` derives the study, evaluates it at ``[evaluate]``, runs ``[simulate]`` and
compares ``[reference]``; then records the results and findings and presents the steps
and figures. The sections are read by :mod:`armkit.kinds.constrained_dynamics.inputs`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from armkit.analysis.constrained.constraints import Constraints, holonomic_constraints
from armkit.analysis.constrained.numeric import ConstrainedModel, NumericConstraints
from armkit.analysis.constrained.study import Study, study
from armkit.errors import MissingValueError, ModelError, SingularConfigurationError
from armkit.kinds.animations import arm_animation
from armkit.kinds.base import SolveContext
from armkit.kinds.constrained_dynamics.inputs import ConstrainedInputs, Evaluation
from armkit.kinds.constrained_dynamics.references import compare_references
from armkit.kinds.constrained_dynamics.simulation import (
    Runs,
    simulate,
    simulation_findings,
    simulation_results,
)
from armkit.kinds.constrained_dynamics.steps import det_summary
from armkit.kinds.constrained_dynamics.steps import steps as derivation_steps
from armkit.model.dynamics import derive_dynamics
from armkit.results import Animation, ProblemResult, Reference
from armkit.symbolic.latex import latex

NAME = "constrained-dynamics"
ON_MANIFOLD = 1e-9
"""Largest |h(q)| at which the ``[evaluate]`` configuration counts as on h(q) = 0."""
MAP_SAMPLES = 10
"""Fewest configurations sampled on h(q) = 0 for the map of det [A; D] to be drawn."""


@dataclass(frozen=True)
class Evaluated:
    """The study evaluated at ``[evaluate]``: the ``at_q`` entry and what it says."""

    at_q: Mapping[str, Any]
    findings: tuple[str, ...] = ()


def derive(inputs: ConstrainedInputs) -> Study:
    """Run :func:`~armkit.analysis.constrained.study.study` on the inputs.

    Raises
    ------
    SpecError
        Located at ``[constraints]`` when h has a constant row, [A; D] is singular
        everywhere, or armkit finds no completion D.
    """
    spec = inputs.spec
    try:
        cons = holonomic_constraints(inputs.h, inputs.q)
    except ModelError as exc:
        raise spec.error(("constraints", "h"), f"[constraints] h: {exc}") from None
    try:
        return study(cons, inputs.robot, D=inputs.D, inertia=inputs.inertia,
                     params=inputs.params, inequalities=inputs.inequalities)
    except SingularConfigurationError as exc:
        raise spec.error(("constraints", "D"), f"[constraints] D: {exc}") from None
    except ModelError as exc:
        raise spec.error(("constraints",), f"[constraints] {exc}: give D") from None


def evaluate(inputs: ConstrainedInputs, point: Evaluation, st: Study) -> Evaluated:
    """Evaluate h, A, D, the blocks and (with a robot model) the dynamics at ``[evaluate]``."""
    qv = point.q
    numc = NumericConstraints.from_completion(st.completion, st.values)
    residual = float(np.linalg.norm(numc.h(qv)))
    at: dict[str, Any] = {"h": numc.h(qv), "A": numc.A(qv), "D": numc.completion(qv),
                          "on_manifold": residual < ON_MANIFOLD}
    try:
        E, F, det = numc.blocks(qv)
    except SingularConfigurationError as exc:
        return Evaluated(at, (f"At [evaluate] q: {exc}.",))
    at.update(det_AD=det, E=E, F=F)
    findings: tuple[str, ...] = ()
    if residual >= ON_MANIFOLD:
        findings = (f"[evaluate] q is not on h(q) = 0 (|h| = {residual:.3g}); the values "
                    "there are those of the formulas, not of a reachable configuration.",)
    if st.model is not None and inputs.robot is not None:
        model = ConstrainedModel.build(st.completion, derive_dynamics(inputs.robot), st.values)
        at["reduced_inertia_model"] = F.T @ model.M(qv) @ F
        if point.u is not None:
            v = point.v if point.v is not None else np.zeros(F.shape[1])
            dv, lam = model.reduced_acceleration(qv, v, point.u)
            at.update(v=v, u=point.u, dv=dv, constraint_force=lam)
    return Evaluated(at, findings)


def _references(inputs: ConstrainedInputs, st: Study) -> tuple[Reference, ...]:
    try:
        return compare_references(inputs.references, st, inputs.robot)
    except SingularConfigurationError as exc:
        raise inputs.spec.error(("reference", "D"), f"[reference] D: {exc}") from None


def _singular_results(st: Study) -> dict[str, Any]:
    """Return where A drops rank and det [A; D] vanishes, and whether that is on h(q) = 0."""
    out: dict[str, Any] = {
        "rank_drop": (None if st.rank_families is None
                      else [f.tex() for f in st.rank_families]),
        "det_zero": [f.tex() for f in st.det_families]}
    if st.det_unsolved:
        out["det_zero_unsolved"] = list(st.det_unsolved)
    for name, reaches in (("rank_drop_on_manifold", st.rank_reach),
                          ("det_zero_on_manifold", st.det_reach)):
        out[name] = {x.family.tex(): {"at_params": x.at_params, "in_region": x.in_region,
                                       "witness_q": x.witness_q, "region_witness":
                                       dict(x.region_witness), "conditions": list(x.conditions)}
                     for x in reaches}
    return out


def study_results(cons: Constraints, st: Study, inertia: str) -> dict[str, Any]:
    """Return the entries of ``results.json`` that the symbolic study gives."""
    comp, red = st.completion, st.primary
    out: dict[str, Any] = dict(
        h=cons.h, A=cons.A, constraint_count=cons.m, rank_A=cons.m, D=comp.D,
        D_choice=f"{st.d_reason}; {det_summary(st)}", det_AD=comp.det,
        inverse=comp.adjugate / comp.det, E=comp.E, F=comp.F,
        pseudo_velocity=red.pseudo_velocity, pseudo_velocity_meaning="; ".join(st.meanings),
        reduced_inertia=red.reduced_inertia, inertia=inertia)
    out.update(_singular_results(st))
    if st.model is not None and st.generic is not None:
        out["reduced_inertia_model"] = st.model.reduced_inertia
    out["reduced_dynamics"] = {"inertia": red.reduced_inertia,
                               "velocity_terms": red.velocity_terms,
                               "gravity_terms": red.gravity_terms, "input": red.input_terms,
                               "form": "F^T M F dv + F^T(M Fdot v + c(q, F v)) + F^T g = F^T u"}
    out["constraint_force"] = {"lambda": red.constraint_force,
                               "formula": "lambda = E^T (M (F dv + Fdot v) + c + g - u), "
                                          "with M ddq + c + g = u + A^T lambda"}
    if st.nullspace_D is not None:
        out["D_nullspace"] = st.nullspace_D
    out["identities"] = dict(st.identities)
    out["reduced_inertia_positive_definite"] = dict(st.positive_definite)
    return out


def study_findings(st: Study) -> list[str]:
    """Say what D means, which values were trial values, and how the identities held."""
    out = [f"D(q): {'; '.join(st.meanings)}. {det_summary(st)}."]
    if st.trial:
        out.append("Numeric checks used trial values for "
                   + ", ".join(s.name for s in st.trial) + " (not in [params]).")
    out.append("Identities on sampled configurations of h(q) = 0: " + ", ".join(
        f"|{k}| ≤ {v:.1e}" for k, v in st.identities.items()) + "; reduced inertia "
        "positive definite: " + ", ".join(f"{k} {v}" for k, v in st.positive_definite.items())
        + ".")
    return out


def reference_findings(references: tuple[Reference, ...]) -> list[str]:
    """Return one sentence per comparison with a stated answer."""
    return [("Agrees: " if ref.agrees else "Disagrees: ") + ref.detail for ref in references]


def summary(cons: Constraints, st: Study, references: tuple[Reference, ...]) -> str:
    """Return the one-line summary of the problem."""
    agree = sum(x.agrees for x in references)
    return (f"{cons.m} constraints, $\\det \\begin{{pmatrix}}A \\\\ D\\end{{pmatrix}} = "
            f"{latex(st.completion.det)}$"
            + (f", references {agree}/{len(references)} agree" if references else ""))


def solve(inputs: ConstrainedInputs, context: SolveContext) -> ProblemResult:
    """Derive the reduced dynamics, check it, simulate when asked, compare references."""
    from armkit.kinds.constrained_dynamics.figures import manifold_figure, simulation_figures

    st = derive(inputs)
    evaluated = evaluate(inputs, inputs.evaluate, st) if inputs.evaluate is not None else None
    runs = simulate(inputs, st, context) if inputs.simulate is not None else None
    references = _references(inputs, st)

    results = study_results(st.constraints, st, inputs.inertia)
    findings = study_findings(st)
    if evaluated is not None:
        results["at_q"] = dict(evaluated.at_q)
        findings.extend(evaluated.findings)
    if runs is not None:
        results.update(simulation_results(runs))
        findings.extend(simulation_findings(runs))
    findings.extend(reference_findings(references))

    figures = [manifold_figure(st, context)] if len(st.samples) >= MAP_SAMPLES else []
    if runs is not None:
        figures.extend(simulation_figures(runs, context))
    animations = _animations(inputs, st, runs)
    spec = inputs.spec
    return ProblemResult(id=context.problem_id, kind=NAME, title=spec.title, spec=spec.source,
                         statement=spec.statement, results=results, findings=findings,
                         references=list(references), steps=derivation_steps(st),
                         figures=figures, summary=summary(st.constraints, st, references),
                         animations=animations)


def _animations(inputs: ConstrainedInputs, st: Study, runs: Runs | None) -> tuple[Animation, ...]:
    """Return the constrained motion of the arm (reduced and multiplier routes) to animate."""
    if runs is None or inputs.robot is None:
        return ()
    histories = {"reduced dynamics": runs.reduced.q}
    if runs.multipliers.q.shape == runs.reduced.q.shape:
        histories["Lagrange multipliers"] = runs.multipliers.q
    try:
        return (arm_animation(inputs.robot, "constrained motion", runs.reduced.t, histories,
                              params=st.values),)
    except MissingValueError:  # no numbers for the lengths: the arm cannot be drawn
        return ()
